// Third-party AR.Drone clients that no one here wrote fly the emulator: node-ar-drone (npm ar-drone
// 0.3.3) and pyardrone (PyPI 0.6.1), installed into the workspace by scripts/install_deps.sh (with
// PyAV, whose FFmpeg decodes the emulator's video). Each
// runs its own script (test/third_party/) as a child process: navdata parsed, takeoff, a forward
// command, land; every step is judged by the emulator's ground truth (EmulatedDrone::snapshot).
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace pf_tracker::ardrone;

namespace {

std::string thirdPartyDir() {
  const char* env = std::getenv("PF_THIRD_PARTY_DIR");
  return env != nullptr && *env != '\0' ? std::string(env) : std::string(PF_SOURCE_DIR) + "/.ws/third_party";
}
bool exists(const std::string& path) {
  struct stat st{};
  return ::stat(path.c_str(), &st) == 0;
}

// An address of this process alone: node-ar-drone always uses the real ports 5554/5556, so two
// concurrent runs must differ by address (rostest_isolated's block when set, else one from the pid).
std::string uniqueAddress(int host) {
  const char* net = std::getenv("PF_LOOPBACK_NET");
  if (net != nullptr && *net != '\0') return std::string(net) + "." + std::to_string(host);
  const int pid = static_cast<int>(::getpid());
  return "127." + std::to_string(100 + pid % 100) + "." + std::to_string((pid / 100) % 250) + "." +
         std::to_string(host);
}

std::string field(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\":";
  const auto at = json.find(k);
  if (at == std::string::npos) return "";
  auto start = at + k.size();
  while (start < json.size() && json[start] == ' ') ++start;
  if (start < json.size() && json[start] == '"') {
    const auto end = json.find('"', start + 1);
    return json.substr(start + 1, end - start - 1);
  }
  const auto end = json.find_first_of(",}", start);
  return json.substr(start, end - start);
}

// Runs `command`, checking each JSON line it prints against the emulated drone. Returns the log.
struct Flight {
  bool navdata = false, video = false, hovering = false, forward = false, landed = false;
  double forward_m = 0, sideways_m = 0;
  int exit_code = -1;
  std::string log;
};

Flight fly(const std::string& command, EmulatedDrone& drone) {
  Flight f;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) {
    f.log = "popen failed";
    return f;
  }
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  double yaw0 = 0;
  char line[4096];
  while (std::fgets(line, sizeof line, p) != nullptr) {
    const std::string l(line);
    f.log += l;
    const std::string event = field(l, "event");
    const auto snap = drone.snapshot();
    if (event == "navdata") {
      // What the client parsed matches what the drone sent.
      f.navdata = snap.subscribed && stateHas(snap.drone_state, kStateNavdataDemo) &&
                  snap.control_state == ControlState::kLanded;
    } else if (event == "video") {
      // node-ar-drone's PaVE parser framed it and the payload starts with an H.264 SPS (00 00 00 01 67).
      f.video = field(l, "signature") == "PaVE" && field(l, "nal") == "0000000167" && snap.video_frames_sent > 0;
    } else if (event == "hovering") {
      f.hovering = snap.control_state == ControlState::kHovering && snap.dynamics.position_W.z() > 0.5;
      p0 = snap.dynamics.position_W;
      yaw0 = snap.dynamics.yaw_rad;
    } else if (event == "forward_done") {
      const Eigen::Vector3d d = snap.dynamics.position_W - p0;
      f.forward_m = d.x() * std::cos(yaw0) + d.y() * std::sin(yaw0);
      f.sideways_m = -d.x() * std::sin(yaw0) + d.y() * std::cos(yaw0);
      f.forward = f.hovering;
    } else if (event == "landed") {
      f.landed = snap.control_state == ControlState::kLanded && snap.dynamics.position_W.z() < 0.02;
    }
  }
  const int status = ::pclose(p);
  f.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return f;
}

void expectFlight(const Flight& f, const std::string& who) {
  std::printf("%s: forward %.2f m, sideways %.2f m (ground truth)\n", who.c_str(), f.forward_m, f.sideways_m);
  EXPECT_EQ(f.exit_code, 0) << who << " output:\n" << f.log;
  EXPECT_TRUE(f.navdata) << who << ": navdata not parsed / drone not in demo mode:\n" << f.log;
  EXPECT_TRUE(f.hovering) << who << ": takeoff did not reach HOVERING:\n" << f.log;
  EXPECT_TRUE(f.forward) << who << ": no forward step:\n" << f.log;
  EXPECT_GT(f.forward_m, 0.2) << who << ": forward command moved the drone " << f.forward_m << " m forward";
  EXPECT_LT(std::abs(f.sideways_m), 0.5 * std::abs(f.forward_m)) << who << ": sideways " << f.sideways_m << " m";
  EXPECT_TRUE(f.landed) << who << ": did not land:\n" << f.log;
}

}  // namespace

TEST(ThirdPartyClients, NodeArDroneFliesTheEmulator) {
  const std::string node_modules = thirdPartyDir() + "/node/node_modules";
  ASSERT_TRUE(exists(node_modules + "/ar-drone/package.json"))
      << "node-ar-drone missing in " << node_modules << ": run scripts/install_deps.sh";
  EmulatedDroneConfig c;
  c.name = "node";
  c.ip = uniqueAddress(30);
  c.start_yaw_rad = 0.7;  // forward must follow the drone's heading, not the world x axis
  EmulatedDrone drone(c);
  drone.start();
  const Flight f = fly("NODE_PATH=" + node_modules + " node " PF_SOURCE_DIR "/test/third_party/node_ar_drone_flight.js " +
                           c.ip,
                       drone);
  expectFlight(f, "node-ar-drone");
  EXPECT_TRUE(f.video) << "node-ar-drone's PaVE parser did not yield an H.264 frame:\n" << f.log;
}

TEST(ThirdPartyClients, PyardroneFliesTheEmulator) {
  const std::string python = thirdPartyDir() + "/python";
  ASSERT_TRUE(exists(python + "/pyardrone/__init__.py")) << "pyardrone missing in " << python
                                                          << ": run scripts/install_deps.sh";
  EmulatedDroneConfig c;
  c.name = "pyardrone";
  c.ip = uniqueAddress(31);
  c.start_yaw_rad = -1.2;
  EmulatedDrone drone(c);
  drone.start();
  const Flight f = fly("PYTHONPATH=" + python + " /usr/bin/python3 " PF_SOURCE_DIR "/test/third_party/pyardrone_flight.py " +
                           c.ip + " " + std::to_string(c.at_port) + " " + std::to_string(c.navdata_port),
                       drone);
  expectFlight(f, "pyardrone");
}

TEST(ThirdPartyClients, FfmpegDecodesTheEmulatorsVideoStream) {
  // The synthetic PaVE/H.264 stream must be a real stream: FFmpeg (PyAV) decodes the 16x16 I_PCM
  // frame to the mid-grey (luma 128) the emulator codes.
  const std::string python = thirdPartyDir() + "/python";
  ASSERT_TRUE(exists(python + "/av/__init__.py")) << "PyAV missing in " << python << ": run scripts/install_deps.sh";
  EmulatedDroneConfig c;
  c.name = "video";
  c.ip = uniqueAddress(32);
  EmulatedDrone drone(c);
  drone.start();
  FILE* p = ::popen(("PYTHONPATH=" + python + " /usr/bin/python3 " PF_SOURCE_DIR "/test/third_party/ffmpeg_decode_video.py " +
                     c.ip + " " + std::to_string(c.video_port) + " 2>&1")
                        .c_str(),
                    "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char line[4096];
  while (std::fgets(line, sizeof line, p) != nullptr) out += line;
  const int status = ::pclose(p);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  EXPECT_EQ(field(out, "event"), "decoded") << out;
  EXPECT_EQ(field(out, "width"), "16") << out;
  EXPECT_EQ(field(out, "height"), "16") << out;
  EXPECT_EQ(field(out, "luma"), "128") << out;
  EXPECT_GE(std::atoi(field(out, "frames").c_str()), 2) << out;
}
