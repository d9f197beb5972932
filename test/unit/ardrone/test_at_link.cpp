// ArdroneLink (client) and EmulatedDrone (emulator) over real UDP on loopback 127.0.0.6-9, no ROS:
// the handshake, command mapping, invalid/stale command handling, and third-party client forms
// (node-ar-drone's 1-byte subscription, LF terminators, bare REF values, TCP config dump).
#include "../emulator_test_support.hpp"
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cmath>
#include <functional>
#include <future>
#include <memory>
#include <thread>

using namespace pf_tracker::ardrone;

namespace {

using pf_tracker::test_support::waitFor;


// Ports for this process: two concurrent runs of this test on one machine never collide on 127.0.0.6-9.
std::uint16_t portBase() { return pf_tracker::test_support::processPortBase(3); }
std::uint16_t navPort() { return portBase(); }
std::uint16_t atPort() { return static_cast<std::uint16_t>(portBase() + 1); }
std::uint16_t controlPort() { return static_cast<std::uint16_t>(portBase() + 2); }
std::uint16_t ftpPort() { return static_cast<std::uint16_t>(portBase() + 3); }
std::uint16_t ftpAltPort() { return static_cast<std::uint16_t>(portBase() + 4); }  // the drone's 21
std::uint16_t videoPort() { return static_cast<std::uint16_t>(portBase() + 5); }

EmulatedDroneConfig emulatorAt(const std::string& ip) {
  EmulatedDroneConfig c;
  c.name = "unit";
  c.ip = ip;
  c.command_latency_s = 0.02;
  c.navdata_port = navPort();
  c.at_port = atPort();
  c.control_port = controlPort();
  c.ftp_port = ftpPort();
  c.ftp_port_alt = ftpAltPort();
  c.video_port = videoPort();
  return c;
}

ArdroneLinkConfig linkTo(const std::string& ip) {
  ArdroneLinkConfig c;
  c.drone_ip = ip;
  c.navdata_port = navPort();
  c.at_port = atPort();
  c.control_port = controlPort();
  return c;
}

// Receives the next navdata packet on `s` (from the drone's 5554) within timeout_s.
bool nextPacket(UdpSocket& s, Navdata& n, std::size_t* size = nullptr, Endpoint* from = nullptr, double timeout_s = 2.0) {
  std::vector<std::uint8_t> buf(kNavdataMaxSize);
  return waitFor([&] {
    Endpoint f;
    const long len = s.receive(buf.data(), buf.size(), &f);
    if (len <= 0) return false;
    if (size) *size = static_cast<std::size_t>(len);
    if (from) *from = f;
    return parseNavdata(buf.data(), static_cast<std::size_t>(len), n).ok();
  }, timeout_s);
}

}  // namespace

TEST(AtLinkMapping, ArdroneAutonomySigns) {
  VelocityCommand v;
  v.linear_x = 0.5;
  v.linear_y = 0.25;
  v.linear_z = -0.1;
  v.angular_z = 2.0;
  const PcmdArgs p = pcmdFromVelocity(v);
  EXPECT_EQ(p.flag, 1);
  EXPECT_FLOAT_EQ(p.pitch, -0.5f);  // forward = nose down
  EXPECT_FLOAT_EQ(p.roll, -0.25f);  // left = roll left
  EXPECT_FLOAT_EQ(p.gaz, -0.1f);
  EXPECT_FLOAT_EQ(p.yaw, -1.0f);    // CCW, clamped
  EXPECT_EQ(pcmdFromVelocity(VelocityCommand{}).flag, 0) << "all zero is the drone's own hover";
  VelocityCommand tilt_only;
  tilt_only.angular_x = 0.1;
  EXPECT_EQ(pcmdFromVelocity(tilt_only).flag, 1) << "angular.x keeps the progressive flag";
  VelocityCommand bad;
  bad.angular_z = std::nan("");
  try {
    pcmdFromVelocity(bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cmd_vel.angular.z"), std::string::npos) << e.what();
  }
}

TEST(AtLinkConfig, RejectsBadParametersNamingThem) {
  auto expectBad = [](ArdroneLinkConfig c, const char* field) {
    try {
      c.validate();
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  ArdroneLinkConfig c;
  c.drone_ip = "192.168.1.300";
  expectBad(c, "drone_ip");
  c = ArdroneLinkConfig();
  c.command_period_s = 0.05;
  expectBad(c, "command_period_s");
  c = ArdroneLinkConfig();
  c.euler_angle_max_rad = 0.7;
  expectBad(c, "euler_angle_max");
  c = ArdroneLinkConfig();
  c.cmd_vel_timeout_s = -1;
  expectBad(c, "cmd_vel_timeout_s");
  c = ArdroneLinkConfig();
  c.control_vz_max_mmps = std::nan("");
  expectBad(c, "control_vz_max");
}

TEST(AtLinkHealth, EmergencyAndLostAreErrors) {
  LinkStats s;
  s.state = LinkState::kConnected;
  s.have_navdata = true;
  s.navdata_rate_hz = 200;
  EXPECT_EQ(assessLink(s, 200).level, 1) << "connected but the configuration was not read back";
  s.config_verified = true;
  EXPECT_EQ(assessLink(s, 200).level, 0);
  s.config_mismatches = {"control:euler_angle_max: asked 0.3, drone has 0.349"};
  EXPECT_EQ(assessLink(s, 200).level, 1);
  EXPECT_NE(assessLink(s, 200).summary.find("did not apply: control:euler_angle_max"), std::string::npos);
  s.config_mismatches.clear();
  s.drone_state = stateMask(kStateEmergency) | stateMask(kStateVbatLow);
  const LinkHealth h = assessLink(s, 200);
  EXPECT_EQ(h.level, 2);
  EXPECT_NE(h.summary.find("EMERGENCY"), std::string::npos);
  EXPECT_NE(h.summary.find("battery low"), std::string::npos);
  s = LinkStats();
  s.state = LinkState::kLost;
  EXPECT_EQ(assessLink(s, 15).level, 2);
}

TEST(AtLinkEmulator, HandshakeLeavesBootstrapAndPushesTheConfiguration) {
  EmulatedDrone drone(emulatorAt("127.0.0.6"));
  drone.start();
  ArdroneLinkConfig cfg = linkTo("127.0.0.6");
  cfg.euler_angle_max_rad = 0.3;
  cfg.control_vz_max_mmps = 1000;
  std::atomic<int> packets{0};
  std::atomic<bool> saw_full{false};
  ArdroneLink link(cfg, [&](const Navdata& n, const AutonomyNavdata&) {
    ++packets;
    if (n.raw_measures && n.phys_measures && n.pwm && n.magneto) saw_full = true;
  });
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0))
      << "link state " << linkStateName(link.stats().state);
  const auto snap = drone.snapshot();
  EXPECT_FALSE(stateHas(snap.drone_state, kStateNavdataBootstrap));
  EXPECT_FALSE(stateHas(snap.drone_state, kStateCommandAck)) << "every ACK was acknowledged with CTRL 5";
  EXPECT_FALSE(stateHas(snap.drone_state, kStateNavdataDemo));
  EXPECT_GE(snap.configs_applied, 8u);
  const std::string dump = drone.configDump();
  EXPECT_NE(dump.find("control:euler_angle_max = 0.3\n"), std::string::npos) << dump;
  EXPECT_NE(dump.find("control:control_vz_max = 1000\n"), std::string::npos) << dump;
  EXPECT_TRUE(waitFor([&] { return saw_full.load(); }, 2.0)) << "full navdata options expected";
  EXPECT_GT(packets.load(), 0);
  EXPECT_EQ(snap.at_rejected, 0u);
  EXPECT_EQ(link.stats().navdata_rejected, 0u);

  // Takeoff through the link; then an invalid command hovers at once and is counted.
  link.takeoff();
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().control_state == ControlState::kHovering; }, 6.0));
  VelocityCommand fwd;
  fwd.linear_x = 0.4;
  ASSERT_TRUE(link.setCommand(fwd));
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().pcmd_progressive; }, 1.0));
  EXPECT_FLOAT_EQ(drone.snapshot().pcmd_pitch, -0.4f);
  VelocityCommand nan_cmd;
  nan_cmd.linear_y = std::nan("");
  std::string why;
  EXPECT_FALSE(link.setCommand(nan_cmd, &why));
  EXPECT_NE(why.find("cmd_vel.linear.y"), std::string::npos) << why;
  EXPECT_TRUE(waitFor([&] { return !drone.snapshot().pcmd_progressive; }, 0.2)) << "invalid cmd_vel must hover";
  EXPECT_EQ(link.stats().commands_rejected, 1u);
  EXPECT_TRUE(link.stats().command_stale);

  // Stale: a valid command, then silence -> hover flag after cmd_vel_timeout.
  ASSERT_TRUE(link.setCommand(fwd));
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().pcmd_progressive; }, 1.0));
  EXPECT_TRUE(waitFor([&] { return !drone.snapshot().pcmd_progressive; }, 2.0));

  link.land();
  EXPECT_TRUE(waitFor([&] { return drone.snapshot().control_state == ControlState::kLanded; }, 6.0));
}

TEST(AtLinkEmulator, RestartedDriverReconnectsAndKeepsSequenceRule) {
  EmulatedDrone drone(emulatorAt("127.0.0.7"));
  drone.start();
  ArdroneLinkConfig cfg = linkTo("127.0.0.7");
  cfg.navdata_demo = true;
  for (int round = 0; round < 2; ++round) {
    ArdroneLink link(cfg, nullptr);
    link.start();
    ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0)) << "round " << round;
    EXPECT_TRUE(stateHas(drone.snapshot().drone_state, kStateNavdataDemo));
  }
  // The second driver restarted its sequence at 1, which resets the drone's counter: nothing stale.
  EXPECT_EQ(drone.snapshot().at_rejected, 0u);
}

TEST(AtEmulatorThirdParty, NodeArDroneStyleClient) {
  EmulatedDrone drone(emulatorAt("127.0.0.8"));
  drone.start();
  UdpSocket nav, at;
  nav.bind(Endpoint::parse("127.0.0.1", 0));
  at.bind(Endpoint::parse("127.0.0.1", 0));
  const Endpoint nav_ep = Endpoint::parse("127.0.0.8", navPort()), at_ep = Endpoint::parse("127.0.0.8", atPort());
  const std::uint8_t one = 1;  // node-ar-drone subscribes with a single byte
  nav.sendTo(nav_ep, &one, 1);
  Navdata n;
  Endpoint from;
  std::size_t size = 0;
  ASSERT_TRUE(nextPacket(nav, n, &size, &from));
  EXPECT_EQ(from, nav_ep) << "navdata must come from the drone's 5554 socket";
  EXPECT_TRUE(n.bootstrap());
  EXPECT_EQ(size, 24u) << "bootstrap packet: header + checksum";

  auto send = [&](const std::string& s) { at.sendTo(at_ep, s.data(), s.size()); };
  send("AT*CONFIG=1,\"general:navdata_demo\",\"TRUE\"\n");  // LF terminator
  ASSERT_TRUE(waitFor([&] { return nextPacket(nav, n, &size) && !n.bootstrap() && n.has(kStateCommandAck); }, 3.0));
  EXPECT_TRUE(n.has(kStateNavdataDemo));
  EXPECT_EQ(size, 500u) << "demo + vision_detect + checksum, exact firmware sizes";
  ASSERT_TRUE(n.demo.has_value());
  EXPECT_TRUE(n.vision_detect.has_value());
  send("AT*CTRL=2,5,0\r\n");  // CRLF
  ASSERT_TRUE(waitFor([&] { return nextPacket(nav, n) && !n.has(kStateCommandAck); }, 3.0));

  // Bare REF 512 (no trim bits), REF + PCMD in one datagram, sent every 30 ms like node-ar-drone.
  int seq = 3;
  auto tick = [&](std::uint32_t ref) {
    send("AT*REF=" + std::to_string(seq) + "," + std::to_string(ref) + "\rAT*PCMD=" + std::to_string(seq + 1) +
         ",0,0,0,0,0\r");
    seq += 2;
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  };
  ASSERT_TRUE(waitFor([&] { tick(512); return drone.snapshot().control_state == ControlState::kHovering; }, 6.0));
  EXPECT_TRUE(stateHas(drone.snapshot().drone_state, kStateFlying));
  // Bare 256 (SELECT edge) cuts the motors; the drone falls and reports emergency.
  ASSERT_TRUE(waitFor([&] { tick(256); return stateHas(drone.snapshot().drone_state, kStateEmergency); }, 1.0));
  ASSERT_TRUE(waitFor([&] { tick(0); return drone.snapshot().dynamics.position_W.z() < 0.01; }, 2.0));
  // A new 0 -> 1 edge of SELECT clears the emergency.
  tick(0);
  ASSERT_TRUE(waitFor([&] { tick(256); return !stateHas(drone.snapshot().drone_state, kStateEmergency); }, 1.0));
  EXPECT_EQ(drone.snapshot().control_state, ControlState::kLanded);

  // Configuration dump over TCP 5559 after AT*CTRL=..,4,0.
  const int tcp = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(tcp, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(controlPort());
  a.sin_addr.s_addr = Endpoint::parse("127.0.0.8", 0).address;
  ASSERT_EQ(::connect(tcp, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  send("AT*CTRL=" + std::to_string(seq++) + ",4,0\r");
  std::string dump;
  timeval tv{2, 0};
  ::setsockopt(tcp, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char buf[512];
  while (dump.find('\0') == std::string::npos) {
    const ssize_t r = ::recv(tcp, buf, sizeof buf, 0);
    if (r <= 0) break;
    dump.append(buf, static_cast<std::size_t>(r));
  }
  ::close(tcp);
  EXPECT_NE(dump.find("general:num_version_soft = 2.4.8\n"), std::string::npos) << dump;
  EXPECT_NE(dump.find("general:navdata_demo = TRUE\n"), std::string::npos) << dump;
  EXPECT_EQ(dump.back(), '\0');

  // Malformed lines are counted, never crash, never act.
  const auto before = drone.snapshot().at_rejected;
  send("garbage\rAT*REF=abc,512\rAT*PCMD=99999,1,2\r");
  send(std::string(1500, 'A'));
  EXPECT_TRUE(waitFor([&] { return drone.snapshot().at_rejected >= before + 4; }, 1.0));
  EXPECT_EQ(drone.snapshot().control_state, ControlState::kLanded);
}

TEST(AtEmulatorConfig, RejectsBadConfigurationNamingTheField) {
  EmulatedDroneConfig c = emulatorAt("127.0.0.9");
  c.command_latency_s = -0.1;
  try {
    EmulatedDrone d(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("command_latency"), std::string::npos) << e.what();
  }
  c = emulatorAt("not-an-ip");
  EXPECT_THROW(EmulatedDrone d(c), std::invalid_argument);
}

TEST(AtLinkEmulator, SilentNavdataIsLostThenARebootedDroneIsReconfigured) {
  ArdroneLinkConfig cfg = linkTo("127.0.0.9");
  cfg.navdata_demo = true;
  auto drone = std::make_unique<EmulatedDrone>(emulatorAt("127.0.0.9"));
  drone->start();
  ArdroneLink link(cfg, nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0));
  const auto subscriptions = link.stats().subscriptions_sent;
  drone.reset();  // the drone goes away (power cycle)
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kLost; }, 3.0)) << linkStateName(link.stats().state);
  EXPECT_GE(assessLink(link.stats(), 15).level, 2);
  EXPECT_TRUE(waitFor([&] { return link.stats().subscriptions_sent >= subscriptions + 2; }, 3.0))
      << "the driver must keep re-subscribing";
  // A rebooted drone is in bootstrap mode again and counts its sequence from 1.
  drone = std::make_unique<EmulatedDrone>(emulatorAt("127.0.0.9"));
  drone->start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0)) << linkStateName(link.stats().state);
  EXPECT_FALSE(stateHas(drone->snapshot().drone_state, kStateNavdataBootstrap));
  EXPECT_TRUE(stateHas(drone->snapshot().drone_state, kStateNavdataDemo)) << "configuration pushed again";
}

namespace {
// Blocking line-oriented TCP helper for the FTP test.
struct TcpClient {
  int fd = -1;
  std::string buffer;
  bool connectTo(std::uint32_t address, std::uint16_t port) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{2, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = address;
    return ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  std::string line() {
    while (buffer.find("\r\n") == std::string::npos) {
      char b[256];
      const ssize_t n = ::recv(fd, b, sizeof b, 0);
      if (n <= 0) return "";
      buffer.append(b, static_cast<std::size_t>(n));
    }
    const auto eol = buffer.find("\r\n");
    std::string l = buffer.substr(0, eol);
    buffer.erase(0, eol + 2);
    return l;
  }
  std::string readAll() {
    std::string all;
    char b[256];
    for (ssize_t n; (n = ::recv(fd, b, sizeof b, 0)) > 0;) all.append(b, static_cast<std::size_t>(n));
    return all;
  }
  void send(const std::string& s) { ::send(fd, s.data(), s.size(), MSG_NOSIGNAL); }
  ~TcpClient() { if (fd >= 0) ::close(fd); }
};
}  // namespace

TEST(AtEmulatorThirdParty, FtpServesVersionTxtLikeArdroneToolExpects) {
  EmulatedDrone drone(emulatorAt("127.0.0.6"));
  drone.start();
  const std::uint32_t ip = Endpoint::parse("127.0.0.6", 0).address;
  TcpClient ctl;
  ASSERT_TRUE(ctl.connectTo(ip, ftpPort()));
  EXPECT_EQ(ctl.line().substr(0, 3), "220");
  // ARDroneTool (ardrone_ftp.c) sends only USER anonymous and requires 230, as busybox ftpd answers.
  ctl.send("USER anonymous\r\n");
  EXPECT_EQ(ctl.line().substr(0, 3), "230");
  ctl.send("TYPE I\r\n");
  EXPECT_EQ(ctl.line().substr(0, 3), "200");
  ctl.send("SIZE version.txt\r\n");
  EXPECT_EQ(ctl.line(), "213 6");
  ctl.send("PASV\r\n");
  const std::string pasv = ctl.line();
  ASSERT_EQ(pasv.substr(0, 3), "227") << pasv;
  unsigned h1, h2, h3, h4, p1, p2;
  ASSERT_EQ(std::sscanf(pasv.c_str(), "227 PASV ok (%u,%u,%u,%u,%u,%u)", &h1, &h2, &h3, &h4, &p1, &p2), 6);
  EXPECT_EQ(h1, 127u);
  EXPECT_EQ(h4, 6u);
  TcpClient data;
  ASSERT_TRUE(data.connectTo(ip, static_cast<std::uint16_t>(p1 * 256 + p2)));
  ctl.send("RETR version.txt\r\n");
  EXPECT_EQ(ctl.line().substr(0, 3), "150");
  const std::string version = data.readAll();
  EXPECT_EQ(version, "2.4.8\n");
  unsigned major = 0, minor = 0, rev = 0;
  EXPECT_EQ(std::sscanf(version.c_str(), "%u.%u.%u", &major, &minor, &rev), 3);  // how ARDroneTool reads it
  EXPECT_EQ(major, 2u);
  EXPECT_EQ(ctl.line().substr(0, 3), "226");
  ctl.send("RETR missing.txt\r\n");
  EXPECT_EQ(ctl.line().substr(0, 3), "425") << "no PASV for this transfer";
  ctl.send("QUIT\r\n");
  EXPECT_EQ(ctl.line().substr(0, 3), "221");
}

TEST(AtEmulatorWind, GustsPushAHoveringDroneOnlyWhenEnabled) {
  auto hoverDrift = [](double gust, const char* ip) {
    EmulatedDroneConfig c = emulatorAt(ip);
    c.wind_gust_mps2 = gust;
    c.wind_gust_time_constant_s = 0.5;
    EmulatedDrone drone(c);
    drone.start();
    ArdroneLinkConfig cfg = linkTo(ip);
    cfg.navdata_demo = true;
    ArdroneLink link(cfg, nullptr);
    link.start();
    EXPECT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0));
    link.takeoff();
    EXPECT_TRUE(waitFor([&] { return drone.snapshot().control_state == ControlState::kHovering; }, 6.0));
    const Eigen::Vector3d p0 = drone.snapshot().dynamics.position_W;
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const Eigen::Vector3d p1 = drone.snapshot().dynamics.position_W;
    return (p1 - p0).head<2>().norm();
  };
  // Both flights at once (two emulated drones, two links) to keep the test short.
  auto calm = std::async(std::launch::async, hoverDrift, 0.0, "127.0.0.7");
  auto windy = std::async(std::launch::async, hoverDrift, 3.0, "127.0.0.8");
  EXPECT_LT(calm.get(), 0.01) << "no wind: the own hover holds still";
  EXPECT_GT(windy.get(), 0.02) << "gusts must move a hovering drone";
}
