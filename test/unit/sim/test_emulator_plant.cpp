// The emulated AR.Drone flying a plant that is not the model, over real UDP on loopback (no ROS):
// a flat-trim bias makes its own hover drift at the predicted speed, AT and navdata datagrams are
// lost at the configured rates, and a perfect link loses nothing.
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>

using namespace pf_tracker;
using namespace pf_tracker::ardrone;

namespace {

// Ports of this process (not the real ones): concurrent runs of this test never collide.
std::uint16_t portBase(int drone) { return static_cast<std::uint16_t>(45000 + (::getpid() % 2000) * 8 + drone * 4); }

EmulatedDroneConfig emulatorAt(const std::string& ip, int drone) {
  EmulatedDroneConfig c;
  c.name = "plant" + std::to_string(drone);
  c.ip = ip;
  c.command_latency_s = 0.02;
  c.navdata_port = portBase(drone);
  c.at_port = static_cast<std::uint16_t>(portBase(drone) + 1);
  c.control_port = static_cast<std::uint16_t>(portBase(drone) + 2);
  c.ftp_port = static_cast<std::uint16_t>(portBase(drone) + 3);
  return c;
}

bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

/// A bare AT client: numbered commands to the drone's AT port, one per datagram.
struct RawClient {
  explicit RawClient(const EmulatedDroneConfig& c) : to(Endpoint::parse(c.ip, c.at_port)) {
    socket.bind(Endpoint::parse("127.0.0.1", 0));
  }
  void send(const std::string& body) {
    const std::string text = body.substr(0, body.find('=') + 1) + std::to_string(++seq) + body.substr(body.find('=') + 1) + "\r";
    socket.sendTo(to, text.data(), text.size());
  }
  UdpSocket socket;
  Endpoint to;
  int seq = 0;
};

/// Navdata packets received in window_s after subscribing to the drone's navdata port.
int countNavdata(const EmulatedDroneConfig& c, double window_s) {
  UdpSocket s;
  s.bind(Endpoint::parse("127.0.0.1", 0));
  const std::uint8_t hello[4] = {1, 0, 0, 0};
  s.sendTo(Endpoint::parse(c.ip, c.navdata_port), hello, sizeof hello);
  std::uint8_t buf[4096];
  int n = 0;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(window_s);
  while (std::chrono::steady_clock::now() < end) {
    if (s.receive(buf, sizeof buf, nullptr) > 0) {
      ++n;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  return n;
}

}  // namespace

TEST(EmulatorPlant, FlatTrimBiasMakesTheHoveringDroneDriftAtThePredictedSpeed) {
  EmulatedDroneConfig c = emulatorAt("127.0.0.10", 0);
  c.dynamics.trim_pitch_rad = 2.0 * M_PI / 180.0;
  EmulatedDrone drone(c);
  drone.start();
  RawClient client(c);
  client.send("AT*REF=,290718208");  // takeoff bit
  ASSERT_TRUE(waitFor([&] { client.send("AT*REF=,290718208"); return drone.snapshot().control_state == ControlState::kHovering; }, 8.0));
  // Hold the REF and let the own hover (watchdog or flag-0 PCMD) brake toward its steady drift.
  for (int i = 0; i < 80; ++i) {
    client.send("AT*PCMD=,0,0,0,0,0");
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const double speed = drone.snapshot().dynamics.velocity_W.head<2>().norm();
  const double expected = c.dynamics.drag_per_s * c.dynamics.thrust_speed_mps * std::sin(c.dynamics.trim_pitch_rad) /
                          c.dynamics.hover_brake_per_s;  // 0.18 m/s
  EXPECT_NEAR(speed, expected, 0.1 * expected);
}

TEST(EmulatorPlant, AtAndNavdataAreLostAtTheConfiguredRates) {
  EmulatedDroneConfig lossy = emulatorAt("127.0.0.10", 0);
  lossy.demo_rate_hz = 200.0;  // bootstrap navdata rate, so that a second holds many packets
  lossy.link.at_loss_rate = 0.5;
  lossy.link.navdata_loss_rate = 0.5;
  lossy.link.seed = 11;
  EmulatedDroneConfig perfect = emulatorAt("127.0.0.11", 1);
  perfect.demo_rate_hz = 200.0;
  EmulatedDrone a(lossy), b(perfect);
  a.start();
  b.start();
  RawClient to_a(lossy), to_b(perfect);
  const int sent = 400;
  for (int i = 0; i < sent; ++i) {
    to_a.send("AT*PCMD=,0,0,0,0,0");
    to_b.send("AT*PCMD=,0,0,0,0,0");
    if (i % 50 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));  // never overflow the socket
  }
  ASSERT_TRUE(waitFor([&] { return b.snapshot().at_accepted == static_cast<std::uint64_t>(sent); }, 2.0))
      << "a perfect link delivers every command: " << b.snapshot().at_accepted;
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const double at_delivered = static_cast<double>(a.snapshot().at_accepted) / sent;
  EXPECT_NEAR(at_delivered, 0.5, 0.1);
  const int nav_lossy = countNavdata(lossy, 1.0);
  const int nav_perfect = countNavdata(perfect, 1.0);
  ASSERT_GT(nav_perfect, 100);
  EXPECT_NEAR(static_cast<double>(nav_lossy) / nav_perfect, 0.5, 0.15);
}

TEST(EmulatorPlant, BadLinkConfigurationIsRejectedNamingTheField) {
  EmulatedDroneConfig c = emulatorAt("127.0.0.10", 0);
  c.link.navdata_loss_rate = 1.5;
  try {
    EmulatedDrone d(c);
    ADD_FAILURE() << "accepted navdata_loss_rate 1.5";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("navdata_loss_rate"), std::string::npos) << e.what();
  }
}
