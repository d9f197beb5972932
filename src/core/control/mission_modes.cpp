#include "pf_tracker/core/control/mission_modes.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pf_tracker {

namespace {

std::string formatSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f s", s);
  return buf;
}

std::string formatPercent(double p) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.0f%%", p);
  return buf;
}

bool batteryKnown(double percent) { return percent >= 0.0 && std::isfinite(percent); }

}  // namespace

const char* toString(MissionMode mode) {
  switch (mode) {
    case MissionMode::Landed: return "LANDED";
    case MissionMode::TakingOff: return "TAKING_OFF";
    case MissionMode::Hover: return "HOVER";
    case MissionMode::Track: return "TRACK";
    case MissionMode::Landing: return "LANDING";
    case MissionMode::Emergency: return "EMERGENCY";
  }
  return "UNKNOWN";
}

const char* toString(ModeRequest request) {
  switch (request) {
    case ModeRequest::Takeoff: return "TAKEOFF";
    case ModeRequest::Hover: return "HOVER";
    case ModeRequest::Track: return "TRACK";
    case ModeRequest::Land: return "LAND";
    case ModeRequest::Emergency: return "EMERGENCY";
    case ModeRequest::Reset: return "RESET";
  }
  return "UNKNOWN";
}

const char* toString(DriverAction action) {
  switch (action) {
    case DriverAction::None: return "none";
    case DriverAction::Takeoff: return "takeoff";
    case DriverAction::Land: return "land";
    case DriverAction::Reset: return "reset";
  }
  return "unknown";
}

std::optional<ModeRequest> parseModeRequest(const std::string& text) {
  std::string t;
  for (char c : text) {
    if (!std::isspace(static_cast<unsigned char>(c))) {
      t.push_back(static_cast<char>(std::toupper(static_cast<unsigned char>(c))));
    }
  }
  if (t == "TAKEOFF") return ModeRequest::Takeoff;
  if (t == "HOVER") return ModeRequest::Hover;
  if (t == "TRACK") return ModeRequest::Track;
  if (t == "LAND") return ModeRequest::Land;
  if (t == "EMERGENCY") return ModeRequest::Emergency;
  if (t == "RESET") return ModeRequest::Reset;
  return std::nullopt;
}

FlightState flightStateFromNavdata(int state, bool emergency) {
  if (emergency) return FlightState::Emergency;
  switch (state) {
    case 2: return FlightState::Landed;
    case 3:
    case 7:
    case 9: return FlightState::Flying;
    case 4: return FlightState::Hovering;
    case 6: return FlightState::TakingOff;
    case 8: return FlightState::Landing;
    default: return FlightState::Unknown;  // 0 unknown, 1 inited, 5 test
  }
}

bool isAirborne(MissionMode mode) {
  return mode == MissionMode::TakingOff || mode == MissionMode::Hover ||
         mode == MissionMode::Track || mode == MissionMode::Landing;
}

StateCheck checkState(const std::string& what, bool received, double stamp_s, double now_s,
                      const Eigen::Vector3d& position_W, const Eigen::Vector3d& velocity_W,
                      double stale_after_s) {
  requirePositive("stale_after_s", stale_after_s);
  StateCheck c;
  if (!received) {
    c.reason = what + " never received";
    return c;
  }
  if (!std::isfinite(stamp_s) || !position_W.allFinite() || !velocity_W.allFinite()) {
    c.reason = what + " not finite";
    return c;
  }
  const double age = now_s - stamp_s;
  if (age > stale_after_s) {
    c.reason = what + " stale (" + formatSeconds(age) + " > " + formatSeconds(stale_after_s) + ")";
    return c;
  }
  c.ok = true;
  return c;
}

void MissionConfig::validate() const {
  requireInRange("battery_land_percent", battery_land_percent, 0.0, 100.0);
  requireInRange("battery_takeoff_percent", battery_takeoff_percent, 0.0, 100.0);
  if (battery_takeoff_percent < battery_land_percent) {
    throw std::invalid_argument("battery_takeoff_percent (" + std::to_string(battery_takeoff_percent) +
                                ") must be >= battery_land_percent (" +
                                std::to_string(battery_land_percent) + ")");
  }
  requirePositive("takeoff_timeout_s", takeoff_timeout_s);
  requirePositive("landing_timeout_s", landing_timeout_s);
  requirePositive("reset_clear_timeout_s", reset_clear_timeout_s);
  requirePositive("own_lost_land_after_s", own_lost_land_after_s);
}

MissionMachine::MissionMachine(const MissionConfig& config) : config_(config) { config_.validate(); }

Transition MissionMachine::go(MissionMode to, DriverAction action, const std::string& reason,
                              double now_s) {
  Transition t;
  t.from = mode_;
  t.to = to;
  t.changed = (to != mode_);
  t.action = action;
  t.reason = reason;
  if (t.changed) {
    mode_since_s_ = now_s;
    own_bad_since_s_ = -1.0;  // each mode's failsafe clock starts afresh
  }
  mode_ = to;
  return t;
}

Transition MissionMachine::refuse(ModeRequest request, const std::string& why) {
  Transition t;
  t.accepted = false;
  t.from = mode_;
  t.to = mode_;
  t.reason = std::string(toString(request)) + " refused: " + why;
  last_refusal_ = t.reason;
  return t;
}

Transition MissionMachine::request(ModeRequest request, const MissionInputs& in) {
  const std::string mode_text = std::string("drone is ") + toString(mode_);
  switch (request) {
    case ModeRequest::Takeoff:
      if (mode_ == MissionMode::Emergency) return refuse(request, mode_text + " (RESET first)");
      if (mode_ != MissionMode::Landed) return refuse(request, mode_text);
      if (config_.require_navdata && !in.navdata_ok) return refuse(request, "no navdata from the drone");
      if (batteryKnown(in.battery_percent) && in.battery_percent < config_.battery_takeoff_percent) {
        return refuse(request, "battery " + formatPercent(in.battery_percent) + " below " +
                                   formatPercent(config_.battery_takeoff_percent));
      }
      if (!in.own.ok) return refuse(request, in.own.reason);
      return go(MissionMode::TakingOff, DriverAction::Takeoff, "takeoff requested", in.now_s);

    case ModeRequest::Hover:
      if (mode_ == MissionMode::Hover) return go(mode_, DriverAction::None, "already HOVER", in.now_s);
      if (mode_ != MissionMode::Track) return refuse(request, mode_text);
      if (!in.own.ok) return refuse(request, in.own.reason);
      return go(MissionMode::Hover, DriverAction::None, "hover requested", in.now_s);

    case ModeRequest::Track:
      if (mode_ != MissionMode::Hover && mode_ != MissionMode::Track) return refuse(request, mode_text);
      if (!in.own.ok) return refuse(request, in.own.reason);
      if (!in.target.ok) return refuse(request, "no fresh target: " + in.target.reason);
      return go(MissionMode::Track, DriverAction::None, "track requested", in.now_s);

    case ModeRequest::Land:
      if (mode_ == MissionMode::Emergency) return refuse(request, mode_text + " (RESET first)");
      if (mode_ == MissionMode::Landed) return go(mode_, DriverAction::None, "already LANDED", in.now_s);
      // Landing again re-sends the land command (a lost UDP datagram must not strand the drone).
      return go(MissionMode::Landing, DriverAction::Land, "land requested", in.now_s);

    case ModeRequest::Emergency:
      if (mode_ == MissionMode::Emergency) return go(mode_, DriverAction::None, "already EMERGENCY", in.now_s);
      return go(MissionMode::Emergency, DriverAction::Reset, "emergency requested: motors cut", in.now_s);

    case ModeRequest::Reset:
      if (mode_ != MissionMode::Emergency) return refuse(request, mode_text + " (RESET only clears EMERGENCY)");
      reset_pending_ = true;
      reset_sent_s_ = in.now_s;
      return go(MissionMode::Landed, DriverAction::Reset, "emergency cleared", in.now_s);
  }
  return refuse(request, "unknown request");
}

Transition MissionMachine::update(const MissionInputs& in) {
  const Transition none = go(mode_, DriverAction::None, "", in.now_s);
  if (!flight_seen_ && in.flight != FlightState::Unknown) {
    flight_seen_ = true;
    const bool airborne = in.flight == FlightState::Flying || in.flight == FlightState::Hovering ||
                          in.flight == FlightState::TakingOff;
    if (mode_ == MissionMode::Landed && airborne) {
      // Started under a flying drone: whatever it was doing is unknown here (no stale mission is
      // resumed); the firmware holds it meanwhile. Landing is the one action safe without that memory.
      return go(MissionMode::Landing, DriverAction::Land, "started with the drone airborne (restart?): landing",
                in.now_s);
    }
  }
  if (reset_pending_ && in.flight != FlightState::Emergency && in.flight != FlightState::Unknown) {
    reset_pending_ = false;  // the drone has left its emergency state
  }
  if (in.flight == FlightState::Emergency && mode_ != MissionMode::Emergency) {
    if (reset_pending_ && in.now_s - reset_sent_s_ <= config_.reset_clear_timeout_s) return none;
    reset_pending_ = false;
    return go(MissionMode::Emergency, DriverAction::None,
              mode_ == MissionMode::Landed && in.now_s - reset_sent_s_ > config_.reset_clear_timeout_s &&
                      reset_sent_s_ > 0.0
                  ? "drone reports emergency (RESET did not clear it)"
                  : "drone reports emergency",
              in.now_s);
  }
  const bool low_battery = batteryKnown(in.battery_percent) &&
                           in.battery_percent <= config_.battery_land_percent;
  switch (mode_) {
    case MissionMode::TakingOff:
      if (low_battery) {
        return go(MissionMode::Landing, DriverAction::Land,
                  "battery " + formatPercent(in.battery_percent) + " low: landing", in.now_s);
      }
      if (in.flight == FlightState::Flying || in.flight == FlightState::Hovering) {
        return go(MissionMode::Hover, DriverAction::None, "takeoff complete", in.now_s);
      }
      if (in.now_s - mode_since_s_ > config_.takeoff_timeout_s) {
        return go(MissionMode::Landing, DriverAction::Land,
                  "takeoff not complete after " + formatSeconds(config_.takeoff_timeout_s) + ": landing",
                  in.now_s);
      }
      return none;
    case MissionMode::Hover:
    case MissionMode::Track:
      if (low_battery) {
        return go(MissionMode::Landing, DriverAction::Land,
                  "battery " + formatPercent(in.battery_percent) + " low: landing", in.now_s);
      }
      if (in.flight == FlightState::Landed) {
        return go(MissionMode::Landed, DriverAction::None, "drone reports landed", in.now_s);
      }
      if (in.own.ok) {
        own_bad_since_s_ = -1.0;
      } else {
        if (own_bad_since_s_ < 0.0) own_bad_since_s_ = in.now_s;
        if (in.now_s - own_bad_since_s_ >= config_.own_lost_land_after_s) {
          return go(MissionMode::Landing, DriverAction::Land,
                    "failsafe: " + in.own.reason + " for " + formatSeconds(config_.own_lost_land_after_s) +
                        ": landing",
                    in.now_s);
        }
      }
      return none;
    case MissionMode::Landing:
      if (in.flight == FlightState::Landed) {
        return go(MissionMode::Landed, DriverAction::None, "landing complete", in.now_s);
      }
      if (in.now_s - mode_since_s_ > config_.landing_timeout_s) {
        return go(MissionMode::Landed, DriverAction::None,
                  "no landed state after " + formatSeconds(config_.landing_timeout_s), in.now_s);
      }
      return none;
    case MissionMode::Landed:
    case MissionMode::Emergency:
      return none;
  }
  return none;
}

std::string MissionMachine::holdReason(const MissionInputs& in) const {
  if (mode_ != MissionMode::Hover && mode_ != MissionMode::Track) {
    return std::string("mode ") + toString(mode_);
  }
  if (!in.own.ok) return in.own.reason;
  if (config_.require_navdata && !in.navdata_ok) return "no navdata from the drone";
  if (mode_ == MissionMode::Track && !in.target.ok) return in.target.reason;
  return "";
}

}  // namespace pf_tracker
