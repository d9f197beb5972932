#include "pf_tracker/core/viz/viz_mode_buttons.hpp"

#include <gtest/gtest.h>

using pf_tracker::MissionMode;
using pf_tracker::ModeRequest;
using pf_tracker::viz::DroneStatus;
using pf_tracker::viz::panelButton;

namespace {
DroneStatus healthy(MissionMode mode) {
  DroneStatus s;
  s.mode = mode;
  s.own_state_ok = true;
  s.target_ok = true;
  s.battery_percent = 80.0;
  s.link_ok = true;
  return s;
}
bool enabled(MissionMode mode, ModeRequest r) { return panelButton(healthy(mode), r).enabled; }
}  // namespace

TEST(VizModeButtons, LandedOffersTakeoffAndEmergencyOnly) {
  EXPECT_TRUE(enabled(MissionMode::Landed, ModeRequest::Takeoff));
  EXPECT_FALSE(enabled(MissionMode::Landed, ModeRequest::Track));
  EXPECT_FALSE(enabled(MissionMode::Landed, ModeRequest::Hover));
  EXPECT_FALSE(enabled(MissionMode::Landed, ModeRequest::Land));
  EXPECT_TRUE(enabled(MissionMode::Landed, ModeRequest::Emergency));
  EXPECT_FALSE(enabled(MissionMode::Landed, ModeRequest::Reset));
  const auto track = panelButton(healthy(MissionMode::Landed), ModeRequest::Track);
  EXPECT_NE(track.reason.find("LANDED"), std::string::npos) << track.reason;
}

TEST(VizModeButtons, HoverAndTrackSwitchBothWays) {
  EXPECT_TRUE(enabled(MissionMode::Hover, ModeRequest::Track));
  EXPECT_FALSE(enabled(MissionMode::Hover, ModeRequest::Hover));  // already there
  EXPECT_TRUE(enabled(MissionMode::Hover, ModeRequest::Land));
  EXPECT_FALSE(enabled(MissionMode::Hover, ModeRequest::Takeoff));
  EXPECT_TRUE(enabled(MissionMode::Track, ModeRequest::Hover));
  EXPECT_TRUE(enabled(MissionMode::Track, ModeRequest::Land));
}

TEST(VizModeButtons, InputsMatter) {
  DroneStatus s = healthy(MissionMode::Hover);
  s.target_ok = false;
  const auto b = panelButton(s, ModeRequest::Track);
  EXPECT_FALSE(b.enabled);
  EXPECT_NE(b.reason.find("target"), std::string::npos) << b.reason;
  DroneStatus low = healthy(MissionMode::Landed);
  low.battery_percent = 5.0;
  EXPECT_FALSE(panelButton(low, ModeRequest::Takeoff).enabled);
  DroneStatus nolink = healthy(MissionMode::Landed);
  nolink.link_ok = false;
  EXPECT_FALSE(panelButton(nolink, ModeRequest::Takeoff).enabled);
}

TEST(VizModeButtons, EmergencyOffersOnlyReset) {
  for (ModeRequest r : pf_tracker::viz::kPanelRequests) {
    EXPECT_EQ(enabled(MissionMode::Emergency, r), r == ModeRequest::Reset) << pf_tracker::toString(r);
  }
}

TEST(VizModeButtons, LandingMayLandAgain) {
  EXPECT_TRUE(enabled(MissionMode::Landing, ModeRequest::Land));
  EXPECT_FALSE(enabled(MissionMode::Landing, ModeRequest::Track));
  EXPECT_TRUE(enabled(MissionMode::TakingOff, ModeRequest::Land));
}
