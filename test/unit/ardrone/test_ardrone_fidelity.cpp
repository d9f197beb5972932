// The AR.Drone as it really is (issue 16), no ROS, real UDP/TCP on loopback 127.0.0.10-19:
// firmware profiles with other option sizes, multiconfig sessions, the indoor/outdoor limit reload,
// the ACK handshake against a scripted drone (stale ACK, CTRL 5 repeated), the com-watchdog
// sequence reset, takeoff not latched across a reboot, and the emulator's protocol behaviour
// (navdata stop, AT sequence reset, CONFIG not delayed, altitude_max, FTRIM "n,", PaVE video, FTP 21).
#include "../emulator_test_support.hpp"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <functional>
#include <future>
#include <memory>
#include <thread>

using namespace pf_tracker::ardrone;

namespace {

using pf_tracker::test_support::waitFor;


std::uint16_t portBase() { return pf_tracker::test_support::processPortBase(0); }

EmulatedDroneConfig emulatorAt(const std::string& ip) {
  EmulatedDroneConfig c;
  c.name = "fidelity";
  c.ip = ip;
  c.command_latency_s = 0.02;
  c.navdata_port = portBase();
  c.at_port = static_cast<std::uint16_t>(portBase() + 1);
  c.control_port = static_cast<std::uint16_t>(portBase() + 2);
  c.ftp_port = static_cast<std::uint16_t>(portBase() + 3);
  c.ftp_port_alt = static_cast<std::uint16_t>(portBase() + 4);
  c.video_port = static_cast<std::uint16_t>(portBase() + 5);
  return c;
}

ArdroneLinkConfig linkTo(const std::string& ip) {
  ArdroneLinkConfig c;
  c.drone_ip = ip;
  c.navdata_port = portBase();
  c.at_port = static_cast<std::uint16_t>(portBase() + 1);
  c.control_port = static_cast<std::uint16_t>(portBase() + 2);
  return c;
}

MulticonfigIds freeFlightSession() {
  MulticonfigIds ids;
  ids.session = "d2e081a3";
  ids.profile = "be27e2e4";
  ids.application = "b0a9ddb3";
  return ids;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "; ";
  return s;
}

struct FlightCase {
  std::string profile;
  bool demo, session, outdoor;
  std::string name() const {
    return profile + (demo ? " demo" : " full") + (session ? " session" : " no-session") +
           (outdoor ? " outdoor" : " indoor");
  }
};

// Connects our link to an emulated drone of this firmware profile, checks the configuration the
// drone holds afterwards (the emulator's own limits, not the driver's belief), then takes off, flies
// forward and lands. Returns an empty string on success, else what went wrong.
std::string flyCase(const FlightCase& fc, const std::string& ip) {
  EmulatedDroneConfig ec = emulatorAt(ip);
  ec.firmware_profile = fc.profile;
  if (fc.session) ec.existing_session = freeFlightSession();
  EmulatedDrone drone(ec);
  drone.start();
  ArdroneLinkConfig lc = linkTo(ip);
  lc.navdata_demo = fc.demo;
  lc.outdoor = fc.outdoor;
  lc.euler_angle_max_rad = 0.25;
  lc.control_vz_max_mmps = 900;
  lc.control_yaw_radps = 2.0;
  lc.altitude_max_mm = 2500;
  std::atomic<int> full_packets{0};
  ArdroneLink link(lc, [&](const Navdata& n, const AutonomyNavdata&) {
    if (n.pwm && n.magneto && n.wind_speed && n.phys_measures) ++full_packets;
  });
  link.start();
  const std::string who = fc.name() + ": ";
  if (!waitFor([&] { return link.stats().state == LinkState::kConnected; }, 8.0)) {
    return who + "link never connected (" + linkStateName(link.stats().state) + ", last navdata error '" +
           link.stats().last_navdata_error + "')";
  }
  const LinkStats st = link.stats();
  if (!st.config_verified) return who + "configuration not read back: " + st.config_dump_error;
  if (!st.config_mismatches.empty()) return who + "mismatches: " + joined(st.config_mismatches);
  if (st.navdata_rejected != 0) return who + std::to_string(st.navdata_rejected) + " navdata rejected: " + st.last_navdata_error;
  const auto snap = drone.snapshot();
  if (std::abs(snap.limits.euler_angle_max_rad - 0.25) > 1e-6 || std::abs(snap.limits.control_vz_max_mps - 0.9) > 1e-6 ||
      std::abs(snap.limits.control_yaw_radps - 2.0) > 1e-6) {
    return who + "the drone holds limits " + std::to_string(snap.limits.euler_angle_max_rad) + " / " +
           std::to_string(snap.limits.control_vz_max_mps) + " / " + std::to_string(snap.limits.control_yaw_radps);
  }
  if (std::abs(snap.altitude_max_m - 2.5) > 1e-9) return who + "altitude_max not applied";
  if (snap.configs_ignored != 0) return who + std::to_string(snap.configs_ignored) + " CONFIGs ignored by the drone";
  if (stateHas(snap.drone_state, kStateNavdataDemo) != fc.demo) return who + "navdata_demo not applied";
  if (!fc.demo && !waitFor([&] { return full_packets.load() > 10; }, 2.0)) return who + "no full navdata";
  link.takeoff();
  if (!waitFor([&] { return drone.snapshot().control_state == ControlState::kHovering; }, 8.0)) return who + "no hover";
  const double yaw = drone.snapshot().dynamics.yaw_rad;
  const Eigen::Vector3d p0 = drone.snapshot().dynamics.position_W;
  VelocityCommand fwd;
  fwd.linear_x = 0.5;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(1200);
  while (std::chrono::steady_clock::now() < end) {
    link.setCommand(fwd);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  link.setCommand(VelocityCommand{});
  const Eigen::Vector3d d = drone.snapshot().dynamics.position_W - p0;
  const double forward_m = d.x() * std::cos(yaw) + d.y() * std::sin(yaw);
  if (!(forward_m > 0.2)) return who + "forward command moved the drone " + std::to_string(forward_m) + " m forward";
  link.land();
  if (!waitFor([&] { return drone.snapshot().control_state == ControlState::kLanded; }, 8.0)) return who + "no landing";
  return "";
}

}  // namespace

TEST(ArdroneFirmwareProfiles, DriverFliesEveryProfileModeSessionAndLimitSet) {
  // Every firmware profile in full mode (where option sizes matter), demo mode once per profile,
  // with and without an existing multiconfig session, indoor and outdoor: 3 profiles x 2 = 6
  // flights, run concurrently on their own addresses to keep the test short.
  std::vector<FlightCase> cases;
  const auto profiles = firmwareProfileNames();
  for (std::size_t i = 0; i < profiles.size(); ++i) {
    cases.push_back({profiles[i], false, i % 2 == 0, i % 2 == 1});
    cases.push_back({profiles[i], true, i % 2 == 1, i % 2 == 0});
  }
  std::vector<std::future<std::string>> runs;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    runs.push_back(std::async(std::launch::async, flyCase, cases[i], "127.0.0." + std::to_string(10 + i)));
  }
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(runs[i].get(), "") << cases[i].name();
}

TEST(ArdroneFirmwareProfiles, ProfilesSendTheirOptionSizesAndVersion) {
  EXPECT_THROW(firmwareProfile("9.9.9"), std::invalid_argument);
  const auto grown = firmwareProfile("2.4.8-grown");
  EXPECT_EQ(grown.option_sizes[kTagPwm], 92);
  EXPECT_EQ(grown.option_sizes[kTagMagneto], 83);
  EXPECT_EQ(grown.option_sizes[kTagWindSpeed], 64);
  EXPECT_EQ(firmwareProfile("2.3.3-sdk").option_sizes[kTagZimmu3000], 12);
  EXPECT_EQ(firmwareProfile("2.3.3-sdk").version, "2.3.3");
  EmulatedDroneConfig c = emulatorAt("127.0.0.16");
  c.firmware_profile = "nope";
  try {
    EmulatedDrone d(c);
    FAIL() << "unknown profile accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("firmware_profile 'nope'"), std::string::npos) << e.what();
  }
  c = emulatorAt("127.0.0.16");
  c.existing_session.session = "xyz";
  EXPECT_THROW(EmulatedDrone d(c), std::invalid_argument);
}

namespace {
// A raw AT client (what an old driver or a third-party library does), for the emulator's rules.
struct RawClient {
  UdpSocket nav, at;
  Endpoint nav_ep, at_ep;
  std::uint32_t seq = 1;
  explicit RawClient(const std::string& ip) {
    nav.bind(Endpoint::parse("127.0.0.1", 0));
    at.bind(Endpoint::parse("127.0.0.1", 0));
    nav_ep = Endpoint::parse(ip, portBase());
    at_ep = Endpoint::parse(ip, static_cast<std::uint16_t>(portBase() + 1));
  }
  void send(const std::string& s) { at.sendTo(at_ep, s.data(), s.size()); }
  void subscribe() {
    const std::uint8_t one[4] = {1, 0, 0, 0};
    nav.sendTo(nav_ep, one, 4);
  }
  bool packet(Navdata& n, double timeout_s = 1.0) {
    std::vector<std::uint8_t> buf(kNavdataMaxSize);
    return waitFor([&] {
      const long len = nav.receive(buf.data(), buf.size(), nullptr);
      return len > 0 && parseNavdata(buf.data(), static_cast<std::size_t>(len), n).ok();
    }, timeout_s);
  }
};
}  // namespace

TEST(ArdroneEmulatorMulticonfig, SessionKeysWithoutIdsAreIgnoredAndOutdoorReloadsTheLimits) {
  EmulatedDroneConfig ec = emulatorAt("127.0.0.17");
  ec.existing_session = freeFlightSession();
  EmulatedDrone drone(ec);
  drone.start();
  RawClient c("127.0.0.17");
  auto config = [&](const std::string& k, const std::string& v) {
    c.send("AT*CONFIG=" + std::to_string(c.seq++) + ",\"" + k + "\",\"" + v + "\"\r");
  };
  auto ids = [&](const MulticonfigIds& i) {
    c.send("AT*CONFIG_IDS=" + std::to_string(c.seq++) + ",\"" + i.session + "\",\"" + i.profile + "\",\"" +
           i.application + "\"\r");
  };
  const double before = drone.snapshot().limits.euler_angle_max_rad;
  config("control:euler_angle_max", "0.3");  // CAT_USER without ids: ignored, as ardrone_autonomy #24 saw
  config("control:altitude_max", "2000");    // CAT_COMMON: applies
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().configs_ignored >= 1 && drone.snapshot().altitude_max_m == 2.0; }, 1.0));
  EXPECT_EQ(drone.snapshot().limits.euler_angle_max_rad, before);
  EXPECT_NE(drone.configDump().find("custom:session_id = d2e081a3\n"), std::string::npos);
  MulticonfigIds wrong = freeFlightSession();
  wrong.application = "00000000";
  ids(wrong);
  config("control:euler_angle_max", "0.3");
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().configs_ignored >= 2; }, 1.0)) << "wrong ids must be ignored too";
  ids(freeFlightSession());
  config("control:euler_angle_max", "0.3");
  ASSERT_TRUE(waitFor([&] { return std::abs(drone.snapshot().limits.euler_angle_max_rad - 0.3) < 1e-9; }, 1.0));
  config("control:control_vz_max", "1500");  // the ids covered one CONFIG only
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().configs_ignored >= 3; }, 1.0));
  // control:outdoor loads the outdoor set, overwriting 0.3 (so limits must be sent after it).
  config("control:outdoor", "TRUE");
  ASSERT_TRUE(waitFor([&] { return std::abs(drone.snapshot().limits.euler_angle_max_rad - 0.349) < 1e-9; }, 1.0));
  EXPECT_NEAR(drone.snapshot().limits.control_vz_max_mps, 1.0, 1e-9);
  // Back indoor: the indoor set holds the 0.3 written while indoor.
  config("control:outdoor", "FALSE");
  ASSERT_TRUE(waitFor([&] { return std::abs(drone.snapshot().limits.euler_angle_max_rad - 0.3) < 1e-9; }, 1.0));
}

TEST(ArdroneEmulatorProtocol, ConfigNotDelayedNavdataStopsSequenceResetsFtrimAltitude) {
  EmulatedDroneConfig ec = emulatorAt("127.0.0.18");
  ec.command_latency_s = 0.8;  // flight commands only
  EmulatedDrone drone(ec);
  drone.start();
  RawClient c("127.0.0.18");
  c.subscribe();
  Navdata n;
  ASSERT_TRUE(c.packet(n));
  const auto t0 = std::chrono::steady_clock::now();
  c.send("AT*CONFIG=" + std::to_string(c.seq++) + ",\"general:navdata_demo\",\"TRUE\"\r");
  ASSERT_TRUE(waitFor([&] { return c.packet(n, 0.2) && n.has(kStateCommandAck); }, 2.0));
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 0.5)
      << "CONFIG must not wait for the 0.8 s flight latency";
  c.send("AT*CTRL=" + std::to_string(c.seq++) + ",5,0\r");
  ASSERT_TRUE(waitFor([&] { return c.packet(n, 0.2) && !n.has(kStateCommandAck); }, 2.0));
  // The SDK's argument-less form with a trailing comma.
  c.send("AT*FTRIM=" + std::to_string(c.seq++) + ",\r");
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().ftrims == 1; }, 1.0));
  EXPECT_EQ(drone.snapshot().at_rejected, 0u);

  // Silence: navdata stops ~2 s after the last command; a new subscription resumes it; after the
  // silence a client restarting at a low sequence number (node-ar-drone starts at 0) is obeyed.
  c.seq = 5000;
  c.send("AT*COMWDG=" + std::to_string(c.seq++) + "\r");
  std::this_thread::sleep_for(std::chrono::milliseconds(2600));
  while (c.packet(n, 0.05)) {}  // drain what was sent before the stop
  EXPECT_FALSE(c.packet(n, 0.4)) << "navdata must stop after 2 s without commands";
  EXPECT_FALSE(drone.snapshot().subscribed);
  c.subscribe();
  EXPECT_TRUE(c.packet(n, 1.0));
  const auto accepted = drone.snapshot().at_accepted;
  c.send("AT*COMWDG=0\r");
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().at_accepted == accepted + 1; }, 1.0))
      << "sequence 0 after a silence must be accepted";
}

TEST(ArdroneEmulatorProtocol, AltitudeMaxCapsTheClimb) {
  EmulatedDroneConfig ec = emulatorAt("127.0.0.19");
  EmulatedDrone drone(ec);
  drone.start();
  ArdroneLinkConfig lc = linkTo("127.0.0.19");
  lc.navdata_demo = true;
  lc.altitude_max_mm = 1000;
  lc.control_vz_max_mmps = 1500;
  ArdroneLink link(lc, nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 6.0));
  link.takeoff();
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().control_state == ControlState::kHovering; }, 8.0));
  VelocityCommand up;
  up.linear_z = 1.0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(2500);
  double top = 0;
  while (std::chrono::steady_clock::now() < end) {
    link.setCommand(up);
    top = std::max(top, drone.snapshot().dynamics.position_W.z());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_LT(top, 1.2) << "altitude_max 1 m: climbed to " << top;
  EXPECT_GT(top, 0.9) << "the climb itself must work";
  link.land();
}

namespace {
// A scripted drone: navdata from its 5554 with a state word the test chooses, AT lines recorded.
struct FakeDrone {
  UdpSocket nav, at;
  Endpoint client;
  std::vector<std::string> lines;
  std::uint32_t seq = 1;
  explicit FakeDrone(const std::string& ip) {
    nav.bind(Endpoint::parse(ip, portBase()));
    at.bind(Endpoint::parse(ip, static_cast<std::uint16_t>(portBase() + 1)));
  }
  void pump() {
    char buf[2048];
    Endpoint from;
    std::uint8_t sub[64];
    while (nav.receive(sub, sizeof sub, &from) > 0) client = from;
    for (long n; (n = at.receive(buf, sizeof buf, nullptr)) > 0;) {
      std::string d(buf, static_cast<std::size_t>(n));
      std::size_t start = 0;
      for (std::size_t e; (e = d.find('\r', start)) != std::string::npos; start = e + 1) lines.push_back(d.substr(start, e - start));
    }
  }
  void send(std::uint32_t state, std::uint32_t sequence) {
    if (!client.valid()) return;
    Navdata n;
    n.state = state;
    n.sequence = sequence;
    n.demo.emplace();
    n.demo->ctrl_state = makeCtrlState(ControlState::kLanded);
    const auto bytes = encodeNavdata(n);
    nav.sendTo(client, bytes.data(), bytes.size());
  }
  // Runs for `seconds`, sending a packet every 10 ms with `state`, collecting AT lines.
  void run(double seconds, std::uint32_t state) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      pump();
      send(state, seq++);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pump();
  }
  std::size_t count(const std::string& what, std::size_t from = 0) const {
    std::size_t k = 0;
    for (std::size_t i = from; i < lines.size(); ++i) k += lines[i].find(what) != std::string::npos;
    return k;
  }
};
}  // namespace

TEST(ArdroneLinkHandshake, StaleAckIsClearedFirstAndCtrl5RepeatsUntilTheBitClears) {
  FakeDrone fake("127.0.0.20");
  ArdroneLinkConfig lc = linkTo("127.0.0.20");
  lc.config_dump_timeout_s = 0.2;  // the fake has no 5559
  ArdroneLink link(lc, nullptr);
  link.start();
  const std::uint32_t ack = stateMask(kStateCommandAck), boot = stateMask(kStateNavdataBootstrap);
  // A stale ACK (left by someone else): the link must clear it and send no CONFIG meanwhile.
  fake.run(0.4, boot | ack);
  EXPECT_EQ(fake.count("AT*CONFIG="), 0u) << "a CONFIG sent under a stale ACK would be 'acknowledged' by it";
  EXPECT_GE(fake.count("AT*CTRL=") , 5u) << "CTRL 5 must repeat while the ACK bit stays set";
  // ACK clear: now the CONFIG goes out.
  fake.run(0.2, boot);
  ASSERT_GE(fake.count("general:navdata_demo"), 1u);
  // The drone acknowledges and keeps the ACK set for a while: CTRL 5 repeats, no next CONFIG yet.
  const std::size_t mark = fake.lines.size();
  fake.run(0.4, ack);  // navdata_demo applied: bootstrap gone
  EXPECT_GE(fake.count(",5,0", mark), 5u);
  EXPECT_EQ(fake.count("AT*CONFIG=", mark), 0u) << "next CONFIG before the ACK cleared";
  // The ACK clears: the link goes on (to the dump read, which fails fast here, then the next CONFIG).
  const std::size_t mark2 = fake.lines.size();
  fake.run(0.6, 0);
  EXPECT_GE(fake.count("AT*CONFIG=", mark2), 1u);
  EXPECT_FALSE(link.stats().config_dump_error.empty());
}

TEST(ArdroneLinkHandshake, ComWatchdogBitResetsTheSequenceExpectation) {
  FakeDrone fake("127.0.0.21");
  ArdroneLinkConfig lc = linkTo("127.0.0.21");
  lc.config_dump_timeout_s = 0.2;
  ArdroneLink link(lc, nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { fake.pump(); return fake.client.valid(); }, 2.0));
  for (std::uint32_t s = 1000; s < 1010; ++s) fake.send(0, s);
  ASSERT_TRUE(waitFor([&] { return link.stats().navdata_accepted >= 10; }, 1.0));
  fake.send(0, 5);  // lower, no watchdog bit: out of order
  ASSERT_TRUE(waitFor([&] { return link.stats().navdata_out_of_order == 1; }, 1.0));
  const auto accepted = link.stats().navdata_accepted;
  fake.send(stateMask(kStateComWatchdog), 6);  // the drone restarted its count: accepted
  ASSERT_TRUE(waitFor([&] { return link.stats().navdata_accepted == accepted + 1; }, 1.0));
  ASSERT_TRUE(waitFor([&] { fake.pump(); return fake.count("AT*COMWDG") >= 1; }, 1.0)) << "COMWDG answers bit 30";
  fake.send(0, 7);
  ASSERT_TRUE(waitFor([&] { return link.stats().navdata_accepted == accepted + 2; }, 1.0));
  EXPECT_EQ(link.stats().navdata_out_of_order, 1u);
}

TEST(ArdroneLinkReboot, TakeoffIsNotLatchedAcrossADroneReboot) {
  const std::string ip = "127.0.0.22";
  auto drone = std::make_unique<EmulatedDrone>(emulatorAt(ip));
  drone->start();
  ArdroneLinkConfig lc = linkTo(ip);
  lc.navdata_demo = true;
  ArdroneLink link(lc, nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 6.0));
  link.takeoff();
  ASSERT_TRUE(waitFor([&] { return drone->snapshot().control_state == ControlState::kHovering; }, 8.0));
  drone.reset();  // battery swap / power cycle
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kLost; }, 3.0));
  drone = std::make_unique<EmulatedDrone>(emulatorAt(ip));
  drone->start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 8.0));
  EXPECT_EQ(link.stats().drone_reboots, 1u);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  EXPECT_EQ(drone->snapshot().control_state, ControlState::kLanded) << "the rebooted drone took off by itself";
  EXPECT_EQ(drone->snapshot().last_ref & kRefTakeoffBit, 0u);
}

TEST(ArdroneLinkTiltLimit, ChangedInFlightWithTheSessionIdsAndReadBackFromTheDrone) {
  // The controller's auto_tilt_limit: control:euler_angle_max pushed in flight (a CAT_USER key: the
  // session's CONFIG_IDS must precede it, or the firmware ignores it) and read back from the dump.
  const std::string ip = "127.0.0.27";
  EmulatedDroneConfig ec = emulatorAt(ip);
  ec.existing_session = freeFlightSession();
  EmulatedDrone drone(ec);
  drone.start();
  ArdroneLinkConfig lc = linkTo(ip);
  lc.navdata_demo = true;
  ArdroneLink link(lc, nullptr);
  std::string error;
  EXPECT_FALSE(link.requestTiltLimit(0.6, &error));
  EXPECT_NE(error.find("euler_angle_max must be in"), std::string::npos) << error;
  EXPECT_FALSE(link.requestTiltLimit(std::nan("")));
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected && link.stats().config_verified; }, 8.0));
  EXPECT_NEAR(link.stats().euler_angle_max_rad, 0.21, 1e-6);  // read back at connect
  link.takeoff();
  ASSERT_TRUE(waitFor([&] { return drone.snapshot().control_state == ControlState::kHovering; }, 8.0));
  ASSERT_TRUE(link.requestTiltLimit(0.44, &error)) << error;
  ASSERT_TRUE(waitFor([&] { return link.stats().config_verified && std::abs(link.stats().euler_angle_max_rad - 0.44) < 1e-6; }, 6.0))
      << "read back " << link.stats().euler_angle_max_rad << ", " << link.stats().config_dump_error;
  EXPECT_TRUE(link.stats().config_mismatches.empty()) << joined(link.stats().config_mismatches);
  EXPECT_NEAR(drone.snapshot().limits.euler_angle_max_rad, 0.44, 1e-6);  // the drone flies with it
  EXPECT_EQ(drone.snapshot().configs_ignored, 0u);
  EXPECT_EQ(drone.snapshot().control_state, ControlState::kHovering);  // still flying
  link.land();
}

TEST(ArdroneEmulatorVideo, PortServesPaveFramedH264AndFtpAnswersOnTheAltPort) {
  const std::string ip = "127.0.0.23";
  EmulatedDrone drone(emulatorAt(ip));
  drone.start();
  auto connectTo = [&](std::uint16_t port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    timeval tv{2, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = Endpoint::parse(ip, 0).address;
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << "port " << port;
    return fd;
  };
  const int v = connectTo(static_cast<std::uint16_t>(portBase() + 5));
  std::string stream;
  char buf[4096];
  while (stream.size() < 3000) {
    const ssize_t r = ::recv(v, buf, sizeof buf, 0);
    if (r <= 0) break;
    stream.append(buf, static_cast<std::size_t>(r));
  }
  ::close(v);
  // Walk the PaVE frames as node-ar-drone's PaVEParser does.
  std::size_t off = 0;
  int frames = 0;
  std::uint32_t last_number = 0;
  while (off + 64 <= stream.size()) {
    ASSERT_EQ(stream.substr(off, 4), "PaVE") << "at " << off;
    std::uint16_t header_size;
    std::uint32_t payload_size, number;
    std::memcpy(&header_size, &stream[off + 6], 2);
    std::memcpy(&payload_size, &stream[off + 8], 4);
    std::memcpy(&number, &stream[off + 20], 4);
    ASSERT_EQ(header_size, 64);
    ASSERT_GT(payload_size, 0u);
    if (off + header_size + payload_size > stream.size()) break;
    const std::string payload = stream.substr(off + header_size, payload_size);
    // H.264 Annex-B: SPS (7), PPS (8) and an IDR slice (5), each after a start code.
    EXPECT_EQ(payload.substr(0, 5), std::string("\0\0\0\1\x67", 5));
    EXPECT_NE(payload.find(std::string("\0\0\0\1\x68", 5)), std::string::npos);
    EXPECT_NE(payload.find(std::string("\0\0\0\1\x65", 5)), std::string::npos);
    if (frames > 0) {
      EXPECT_EQ(number, last_number + 1);
    }
    last_number = number;
    ++frames;
    off += header_size + payload_size;
  }
  EXPECT_GE(frames, 2);
  // FTP on the second port (the drone's 21) answers like busybox ftpd.
  const int f = connectTo(static_cast<std::uint16_t>(portBase() + 4));
  std::string greet(256, '\0');
  const ssize_t r = ::recv(f, &greet[0], greet.size(), 0);
  ASSERT_GT(r, 3);
  EXPECT_EQ(greet.substr(0, 3), "220");
  const std::string user = "USER anonymous\r\n";
  ::send(f, user.data(), user.size(), MSG_NOSIGNAL);
  std::string reply(256, '\0');
  ASSERT_GT(::recv(f, &reply[0], reply.size(), 0), 3);
  EXPECT_EQ(reply.substr(0, 3), "230");
  ::close(f);
}

TEST(ArdroneEmulatorClientPortMode, ClientThatBinds5554OnAllAddressesGetsNavdata) {
  // python-ardrone binds 0.0.0.0:5554 itself; with the drone's own 5554 bound that bind fails. In
  // client_navdata_port mode the emulator leaves the port free and answers the AT sender there.
  const std::string ip = "127.0.0.24";
  const std::uint16_t client_port = static_cast<std::uint16_t>(portBase() + 6);
  EmulatedDroneConfig ec = emulatorAt(ip);
  ec.navdata_port = client_port;  // the "5554" of this run
  ec.client_navdata_port = client_port;
  EmulatedDrone drone(ec);
  drone.start();
  UdpSocket nav, at;
  ASSERT_NO_THROW(nav.bind(Endpoint::parse("0.0.0.0", client_port))) << "the client's own 5554 must be free";
  at.bind(Endpoint::parse("127.0.0.1", 0));
  const std::string cfg = "AT*CONFIG=1,\"general:navdata_demo\",\"TRUE\"\r";
  at.sendTo(Endpoint::parse(ip, static_cast<std::uint16_t>(portBase() + 1)), cfg.data(), cfg.size());
  std::vector<std::uint8_t> buf(kNavdataMaxSize);
  Navdata n;
  ASSERT_TRUE(waitFor([&] {
    const long len = nav.receive(buf.data(), buf.size(), nullptr);
    return len > 0 && parseNavdata(buf.data(), static_cast<std::size_t>(len), n).ok() && n.demo.has_value();
  }, 2.0)) << "no demo navdata on the client's own port";
  EXPECT_TRUE(n.has(kStateNavdataDemo));
}

TEST(ArdroneEmulatorConfig, UnavailableSecondFtpPortIsAWarningNotAFailure) {
  // Port 21 without root: the drone must still start (FTP on its main port), saying why.
  const std::string ip = "127.0.0.25";
  EmulatedDroneConfig ec = emulatorAt(ip);
  TcpListener taken(Endpoint::parse(ip, ec.ftp_port_alt));
  std::unique_ptr<EmulatedDrone> drone;
  ASSERT_NO_THROW(drone = std::make_unique<EmulatedDrone>(ec));
  ASSERT_EQ(drone->warnings().size(), 1u);
  EXPECT_NE(drone->warnings()[0].find("second FTP port"), std::string::npos) << drone->warnings()[0];
  EmulatedDrone other(emulatorAt("127.0.0.26"));
  EXPECT_TRUE(other.warnings().empty());
}
