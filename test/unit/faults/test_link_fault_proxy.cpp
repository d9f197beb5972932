// LinkFaultProxy on real UDP between our ArdroneLink and an EmulatedDrone: a clean proxy is
// transparent (handshake, takeoff), a lossy and jittery link still flies, and a navdata blackout
// makes the link report it lost and come back once the blackout ends.
#include "../emulator_test_support.hpp"
#include "pf_tracker/core/faults/link_fault_proxy.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <thread>

#include "pf_tracker/core/ardrone/ardrone_link.hpp"
#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

using namespace pf_tracker::ardrone;
using namespace pf_tracker::faults;

namespace {

using pf_tracker::test_support::waitFor;


std::uint16_t portBase() { return pf_tracker::test_support::processPortBase(2); }

struct Rig {
  Rig(const std::string& proxy_ip, const std::string& drone_ip, const LinkFaultProxyConfig& faults) {
    EmulatedDroneConfig e;
    e.name = "proxied";
    e.ip = drone_ip;
    e.command_latency_s = 0.02;
    e.navdata_port = portBase();
    e.at_port = static_cast<std::uint16_t>(portBase() + 1);
    e.control_port = static_cast<std::uint16_t>(portBase() + 2);
    e.ftp_port = static_cast<std::uint16_t>(portBase() + 3);
    drone = std::make_unique<EmulatedDrone>(e);
    LinkFaultProxyConfig p = faults;
    p.listen_ip = proxy_ip;
    p.drone_ip = drone_ip;
    p.navdata_port = e.navdata_port;
    p.at_port = e.at_port;
    p.control_port = e.control_port;
    proxy = std::make_unique<LinkFaultProxy>(p);
    ArdroneLinkConfig l;
    l.drone_ip = proxy_ip;
    l.navdata_port = e.navdata_port;
    l.at_port = e.at_port;
    l.control_port = e.control_port;
    link = std::make_unique<ArdroneLink>(l, [](const Navdata&, const AutonomyNavdata&) {});
    drone->start();
    proxy->start();
    link->start();
  }
  std::unique_ptr<EmulatedDrone> drone;
  std::unique_ptr<LinkFaultProxy> proxy;
  std::unique_ptr<ArdroneLink> link;
};

}  // namespace

TEST(LinkFaultProxy, CleanProxyIsTransparent) {
  Rig rig("127.0.0.10", "127.0.0.11", LinkFaultProxyConfig{});
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kConnected; }, 5.0))
      << linkStateName(rig.link->stats().state);
  rig.link->takeoff();
  ASSERT_TRUE(waitFor([&] { return rig.drone->snapshot().control_state == ControlState::kHovering; }, 6.0));
  const auto c = rig.proxy->counters();
  EXPECT_GT(c.at.received, 50u);
  EXPECT_GT(c.navdata.received, 100u);
  EXPECT_EQ(c.at.dropped + c.navdata.dropped + c.uplink.dropped, 0u);
  EXPECT_EQ(rig.link->stats().navdata_rejected, 0u);
  // The configuration port is relayed: the link read its configuration back through the proxy.
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().config_verified; }, 5.0)) << "configuration never verified";
  EXPECT_GE(rig.proxy->counters().control.connections, 1u);
  EXPECT_GT(rig.proxy->counters().control.bytes_to_client, 100u);
  EXPECT_EQ(rig.proxy->counters().control.upstream_failures, 0u);
}

TEST(LinkFaultProxy, LossyJitteryLinkStillConnectsAndFlies) {
  LinkFaultProxyConfig f;
  for (LinkFaultSchedule* s : {&f.at, &f.navdata, &f.uplink}) {
    s->baseline.loss_rate = 0.2;
    s->baseline.delay_s = 0.01;
    s->baseline.jitter_s = 0.02;
  }
  f.at.seed = 1;
  f.navdata.seed = 2;
  f.uplink.seed = 3;
  Rig rig("127.0.0.12", "127.0.0.13", f);
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kConnected; }, 10.0))
      << "20 % loss: the CONFIG handshake must still complete (resends), state "
      << linkStateName(rig.link->stats().state);
  rig.link->takeoff();
  ASSERT_TRUE(waitFor([&] { return rig.drone->snapshot().control_state == ControlState::kHovering; }, 8.0));
  const auto c = rig.proxy->counters();
  EXPECT_GT(c.at.dropped, 0u) << "the proxy must really have dropped AT datagrams";
  EXPECT_GT(c.navdata.dropped, 0u);
  rig.link->land();
  EXPECT_TRUE(waitFor([&] { return rig.drone->snapshot().control_state == ControlState::kLanded; }, 8.0));
}

TEST(LinkFaultProxy, NavdataBlackoutIsSeenAsLostAndRecovers) {
  // Blackout of every channel from 3 s to 4.5 s on the proxy's clock.
  LinkFaultProxyConfig f;
  LinkFaultPhase blackout;
  blackout.start_s = 3.0;
  blackout.end_s = 4.5;
  blackout.impairment.blackout = true;
  for (LinkFaultSchedule* s : {&f.at, &f.navdata, &f.uplink}) s->phases.push_back(blackout);
  Rig rig("127.0.0.14", "127.0.0.15", f);
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kConnected; }, 2.9))
      << "must connect before the blackout";
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kLost; }, 4.5))
      << "the link must notice a 1.5 s navdata blackout (navdata_timeout 0.5 s); state "
      << linkStateName(rig.link->stats().state) << ", proxy at " << rig.proxy->elapsedS() << " s, navdata received "
      << rig.proxy->counters().navdata.received << ", blacked out " << rig.proxy->counters().navdata.blacked_out
      << ", link navdata age " << rig.link->stats().navdata_age_s;
  EXPECT_GE(rig.proxy->elapsedS(), 3.0 + 0.45) << "lost only after the timeout, not before the blackout";
  EXPECT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kConnected; }, 5.0))
      << "reconnects after the blackout, state " << linkStateName(rig.link->stats().state);
  EXPECT_GT(rig.proxy->counters().navdata.blacked_out, 0u);
}

TEST(LinkFaultProxy, BadConfigurationIsNamed) {
  LinkFaultProxyConfig c;
  c.listen_ip = "127.0.0.16";
  c.drone_ip = "127.0.0.16";
  EXPECT_THROW(LinkFaultProxy{c}, std::invalid_argument);
  c.drone_ip = "not-an-ip";
  try {
    LinkFaultProxy p(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("drone_ip"), std::string::npos) << e.what();
  }
  c = LinkFaultProxyConfig{};
  c.at.baseline.loss_rate = 2.0;
  try {
    LinkFaultProxy p(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("LinkFaultProxyConfig.at.loss_rate"), std::string::npos) << e.what();
  }
}

TEST(LinkFaultProxy, FaultsYamlAllAppliesToEveryChannelAndOwnSectionWins) {
  LinkFaultProxyConfig c;
  readLinkFaultsYaml("all: {loss_rate: 0.1, seed: 5}\nnavdata: {jitter_s: 0.03}\n", "faults.yaml", c);
  EXPECT_DOUBLE_EQ(c.at.baseline.loss_rate, 0.1);
  EXPECT_DOUBLE_EQ(c.uplink.baseline.loss_rate, 0.1);
  EXPECT_NE(c.at.seed, c.uplink.seed) << "independent random streams per channel";
  EXPECT_DOUBLE_EQ(c.navdata.baseline.loss_rate, 0.0) << "navdata has its own section";
  EXPECT_DOUBLE_EQ(c.navdata.baseline.jitter_s, 0.03);
  try {
    readLinkFaultsYaml("video: {loss_rate: 0.1}\n", "faults.yaml", c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'video'"), std::string::npos) << e.what();
  }
  try {
    readLinkFaultsYaml("all: {loss_rate: 3}\n", "faults.yaml", c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("faults.yaml.all.loss_rate"), std::string::npos) << e.what();
  }
}

TEST(LinkFaultProxy, WaitForStartPassesEverythingUntilTheFaultsStart) {
  LinkFaultProxyConfig f;
  for (LinkFaultSchedule* s : {&f.at, &f.navdata, &f.uplink}) s->baseline.blackout = true;  // everything cut
  f.wait_for_start = true;
  Rig rig("127.0.0.18", "127.0.0.19", f);
  ASSERT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kConnected; }, 5.0))
      << "before startFaults() the proxy must be transparent";
  EXPECT_EQ(rig.proxy->counters().navdata.received, 0u) << "the model sees nothing before the start";
  EXPECT_DOUBLE_EQ(rig.proxy->elapsedS(), 0.0);
  rig.proxy->startFaults();
  EXPECT_TRUE(waitFor([&] { return rig.link->stats().state == LinkState::kLost; }, 2.0))
      << "after startFaults() the blackout cuts the link";
  EXPECT_GT(rig.proxy->counters().navdata.blacked_out, 0u);
}
