// Thousands of random mutations of the real navdata capture (and of AT datagrams) through the
// parsers. Built with -fsanitize=address,undefined (cmake/ardrone.cmake): any out-of-bounds read,
// overflow or misaligned access aborts the test.
#include "pf_tracker/core/ardrone/at_command.hpp"
#include "pf_tracker/core/ardrone/navdata.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

using namespace pf_tracker::ardrone;

namespace {
const char* kFixture = PF_SOURCE_DIR "/../shared/data/navdata.bin";

void fixChecksum(std::vector<std::uint8_t>& p) {
  if (p.size() < 24) return;
  const std::uint32_t cks = navdataChecksum(p.data(), p.size() - 8);
  std::memcpy(&p[p.size() - 4], &cks, 4);
}
}  // namespace

TEST(FuzzNavdata, RandomMutationsOfTheRealPacketNeverCrash) {
  std::ifstream f(kFixture, std::ios::binary);
  if (!f) GTEST_SKIP() << "real navdata capture not found at " << kFixture << " (../shared/data absent)";
  const std::vector<std::uint8_t> original((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  ASSERT_EQ(original.size(), 2120u);

  std::mt19937 rng(12345);
  int ok = 0, rejected = 0;
  Navdata n;
  for (int iter = 0; iter < 20000; ++iter) {
    std::vector<std::uint8_t> p = original;
    const int kind = iter % 5;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int e = 0; e < edits; ++e) {
      if (p.empty()) break;
      const std::size_t at = rng() % p.size();
      switch (kind) {
        case 0: p[at] = static_cast<std::uint8_t>(rng()); break;                    // byte noise
        case 1: p.resize(rng() % (p.size() + 1)); break;                             // truncation
        case 2: p.insert(p.begin() + static_cast<long>(at), static_cast<std::uint8_t>(rng())); break;
        case 3: {                                                                    // size fields
          const std::size_t off = 16 + (rng() % 28) * 4;
          if (off + 3 < p.size()) { p[off + 2] = static_cast<std::uint8_t>(rng()); p[off + 3] = rng() & 1 ? 0 : 0xFF; }
          break;
        }
        default: p.erase(p.begin() + static_cast<long>(at)); break;
      }
    }
    if (rng() & 1) fixChecksum(p);  // get past the checksum to exercise the option walk
    const auto r = parseNavdata(p, n);
    if (r.ok()) {
      ++ok;
      // Whatever parsed must re-encode into something that parses again.
      std::vector<std::uint8_t> again;
      try {
        encodeNavdata(n, again);
        Navdata n2;
        const auto r2 = parseNavdata(again, n2);
        EXPECT_TRUE(r2.ok()) << r2.message();
        EXPECT_EQ(n2.state, n.state);
      } catch (const std::invalid_argument&) {
        // an option set too large for one packet is reported, not written
      }
    } else {
      ++rejected;
      EXPECT_FALSE(r.message().empty());
    }
  }
  // The mutations must have exercised both outcomes.
  EXPECT_GT(ok, 100);
  EXPECT_GT(rejected, 10000);
}

TEST(FuzzAt, RandomDatagramsNeverCrash) {
  std::mt19937 rng(777);
  AtEncoder enc;
  const std::string seed = enc.ref(true, false) + enc.pcmd(1, 0.1f, -0.2f, 0.3f, 0.f) +
                           enc.config("general:navdata_demo", "TRUE") + enc.ctrl(5) + enc.comwdg();
  const char alphabet[] = "AT*REFPCMD=,\"\r\n-0123456789";
  AtDecoder dec;
  std::vector<AtCommand> out;
  std::uint64_t produced = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string s = seed;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % (s.size() + 1);
      switch (rng() % 4) {
        case 0: if (at < s.size()) s[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
        case 1: s.insert(at, 1, static_cast<char>(rng())); break;
        case 2: if (at < s.size()) s.erase(at, 1 + rng() % 10); break;
        default: s.resize(at); break;
      }
    }
    if (rng() % 50 == 0) s.append(1100, 'A');
    out.clear();
    dec.decode(s, out);
    produced += out.size();
    for (const auto& c : out) {
      if (c.type == AtType::kPcmd) {
        EXPECT_EQ(c.ints.size(), 5u);
      }
      if (c.type == AtType::kConfig) {
        EXPECT_EQ(c.strings.size(), 2u);
      }
    }
    if (rng() % 10 == 0) dec.resetSequence();
  }
  EXPECT_GT(produced, 0u);
  EXPECT_GT(dec.stats().totalRejected(), 1000u);
}
