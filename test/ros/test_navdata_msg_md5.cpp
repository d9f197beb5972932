// pf_tracker/Navdata must be wire-compatible with ardrone_autonomy/Navdata: the same ROS MD5, computed
// here from ardrone_autonomy's own definition (test/data/ardrone_autonomy/Navdata.msg) with genmsg's
// algorithm, so nodes typed on ardrone_autonomy's message connect to our ardrone/navdata.
#include <gtest/gtest.h>
#include <ros/message_traits.h>
#include <std_msgs/Header.h>

#include <boost/uuid/detail/md5.hpp>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "pf_tracker/Navdata.h"
#include "pf_tracker/NavdataExtra.h"

namespace {

std::string md5Hex(const std::string& text) {
  boost::uuids::detail::md5 h;
  h.process_bytes(text.data(), text.size());
  boost::uuids::detail::md5::digest_type d;
  h.get_digest(d);
  // Boost returns the four 32-bit words in host order; MD5's output is their little-endian bytes.
  const auto* bytes = reinterpret_cast<const unsigned char*>(&d);
  char out[33];
  for (int w = 0; w < 4; ++w) {
    for (int b = 0; b < 4; ++b) {
      std::snprintf(out + (w * 4 + b) * 2, 3, "%02x", bytes[w * 4 + (3 - b)]);
    }
  }
  return std::string(out, 32);
}

// genmsg.compute_md5_text for a message whose only non-builtin field type is Header: comments and
// blank lines dropped, constants first ("type name=value"), then "type name" per field, Header
// replaced by std_msgs/Header's MD5.
std::string rosMd5(const std::string& definition, const std::string& header_md5) {
  static const std::set<std::string> kBuiltin = {"bool", "int8", "uint8", "int16", "uint16", "int32", "uint32",
                                                 "int64", "uint64", "float32", "float64", "string", "time",
                                                 "duration", "byte", "char"};
  std::istringstream in(definition);
  std::vector<std::string> constants, fields;
  for (std::string line; std::getline(in, line);) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    std::istringstream words(line);
    std::string type, name;
    if (!(words >> type >> name)) continue;
    const auto eq = name.find('=');
    if (eq != std::string::npos || line.find('=') != std::string::npos) {
      std::string value = line.substr(line.find('=') + 1);
      while (!value.empty() && value.front() == ' ') value.erase(value.begin());
      while (!value.empty() && (value.back() == ' ' || value.back() == '\r')) value.pop_back();
      constants.push_back(type + " " + name.substr(0, eq) + "=" + value);
      continue;
    }
    const std::string base = type.substr(0, type.find('['));
    if (kBuiltin.count(base)) {
      fields.push_back(type + " " + name);
    } else if (base == "Header" || base == "std_msgs/Header") {
      fields.push_back(header_md5 + " " + name);
    } else {
      ADD_FAILURE() << "unexpected field type " << type;
    }
  }
  std::string text;
  for (const auto& c : constants) text += c + "\n";
  for (const auto& f : fields) text += f + "\n";
  if (!text.empty()) text.pop_back();
  return md5Hex(text);
}

std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST(NavdataMessage, Md5AlgorithmReproducesRosOwnSums) {
  // The algorithm checked against what genmsg produced for messages we build.
  const std::string header_md5 = ros::message_traits::md5sum<std_msgs::Header>();
  EXPECT_EQ(header_md5, "2176decaecbce78abc3b96ef049fabed");
  EXPECT_EQ(rosMd5(readFile(PF_SOURCE_DIR "/msg/NavdataExtra.msg"), header_md5),
            ros::message_traits::md5sum<pf_tracker::NavdataExtra>());
  EXPECT_EQ(md5Hex(""), "d41d8cd98f00b204e9800998ecf8427e");
  EXPECT_EQ(rosMd5("uint32 seq\ntime stamp\nstring frame_id\n", header_md5), header_md5);
}

TEST(NavdataMessage, SameMd5AsArdroneAutonomysNavdata) {
  const std::string reference = readFile(PF_SOURCE_DIR "/test/data/ardrone_autonomy/Navdata.msg");
  ASSERT_FALSE(reference.empty()) << "test/data/ardrone_autonomy/Navdata.msg missing";
  const std::string expected = rosMd5(reference, ros::message_traits::md5sum<std_msgs::Header>());
  EXPECT_EQ(ros::message_traits::md5sum<pf_tracker::Navdata>(), expected)
      << "pf_tracker/Navdata no longer matches ardrone_autonomy/Navdata field for field";
}
