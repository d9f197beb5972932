// Who talks to whom: the driver's link takes navdata only from its drone's 5554 (anything else is
// counted and ignored, never parsed), and notices when another client commands its drone (a real
// AR.Drone obeys every client on its network; the emulator reports the AT senders it hears).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <thread>

#include "../emulator_test_support.hpp"
#include "pf_tracker/core/ardrone/ardrone_link.hpp"
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

using namespace pf_tracker::ardrone;

namespace {

using pf_tracker::test_support::waitFor;


std::uint16_t portBase() { return pf_tracker::test_support::processPortBase(1); }

EmulatedDroneConfig drone(const std::string& ip) {
  EmulatedDroneConfig c;
  c.name = "victim";
  c.ip = ip;
  c.command_latency_s = 0.02;
  c.navdata_port = portBase();
  c.at_port = static_cast<std::uint16_t>(portBase() + 1);
  c.control_port = static_cast<std::uint16_t>(portBase() + 2);
  c.ftp_port = static_cast<std::uint16_t>(portBase() + 3);
  return c;
}

ArdroneLinkConfig linkTo(const EmulatedDroneConfig& d) {
  ArdroneLinkConfig c;
  c.drone_ip = d.ip;
  c.navdata_port = d.navdata_port;
  c.at_port = d.at_port;
  return c;
}

}  // namespace

TEST(LinkSecurity, NavdataFromAnotherSourceIsCountedAndNeverParsed) {
  const EmulatedDroneConfig d = drone("127.0.0.90");
  EmulatedDrone emulator(d);
  emulator.start();
  ArdroneLink link(linkTo(d), nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0));
  const auto before = link.stats();
  // A spoofer on this host sends navdata-sized garbage straight to the link's navdata socket.
  UdpSocket spoofer;
  spoofer.bind(Endpoint::parse("127.0.0.1", 0));
  const std::string junk(500, '\x55');
  for (int i = 0; i < 20; ++i) spoofer.sendTo(Endpoint::parse("127.0.0.1", link.navdataLocalPort()), junk.data(), junk.size());
  ASSERT_TRUE(waitFor([&] { return link.stats().navdata_foreign >= 20; }, 2.0)) << link.stats().navdata_foreign;
  const auto after = link.stats();
  EXPECT_EQ(after.navdata_rejected, before.navdata_rejected) << "foreign datagrams must not even be parsed";
  EXPECT_EQ(after.last_foreign_source, spoofer.localEndpoint().toString())
      << after.last_foreign_source;
  EXPECT_EQ(after.state, LinkState::kConnected);
  const LinkHealth h = assessLink(after, 200);
  EXPECT_GE(h.level, 1);
  EXPECT_NE(h.summary.find("not the drone"), std::string::npos) << h.summary;
}

TEST(LinkSecurity, ASecondClientThatLandsTheDroneIsNoticed) {
  const EmulatedDroneConfig d = drone("127.0.0.91");
  EmulatedDrone emulator(d);
  emulator.start();
  ArdroneLink link(linkTo(d), nullptr);
  link.start();
  ASSERT_TRUE(waitFor([&] { return link.stats().state == LinkState::kConnected; }, 5.0));
  link.takeoff();
  ASSERT_TRUE(waitFor([&] { return emulator.snapshot().control_state == ControlState::kHovering; }, 6.0));
  EXPECT_EQ(emulator.snapshot().at_clients, 1u) << emulator.snapshot().at_client_list;
  EXPECT_EQ(link.stats().foreign_commands, 0u);

  // The attack: another client sends REF "land" with a sequence number far above the driver's.
  UdpSocket intruder;
  intruder.bind(Endpoint::parse("127.0.0.1", 0));
  const Endpoint at = Endpoint::parse(d.ip, d.at_port);
  std::atomic<bool> stop{false};
  std::thread attack([&] {
    for (unsigned seq = 1000000; !stop; ++seq) {
      char cmd[64];
      const int n = std::snprintf(cmd, sizeof cmd, "AT*REF=%u,290717696\r", seq);  // bit 9 clear: land
      intruder.sendTo(at, cmd, static_cast<std::size_t>(n));
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  });
  const bool seen_two = waitFor([&] { return emulator.snapshot().at_clients >= 2; }, 2.0);
  const bool landed = waitFor([&] { return emulator.snapshot().control_state == ControlState::kLanded; }, 8.0);
  const bool noticed = waitFor([&] { return link.stats().foreign_commands >= 1; }, 4.0);
  stop = true;
  attack.join();
  EXPECT_TRUE(seen_two) << "the emulator must report the second AT sender: " << emulator.snapshot().at_client_list;
  EXPECT_TRUE(landed) << "the drone obeys any client (as a real AR.Drone does)";
  ASSERT_TRUE(noticed) << "the driver must notice that its drone obeys someone else";
  EXPECT_NE(link.stats().last_foreign_command.find("land this driver did not send"), std::string::npos)
      << link.stats().last_foreign_command;
  EXPECT_NE(assessLink(link.stats(), 200).summary.find("another client"), std::string::npos);
}
