#include "pf_tracker/core/viz/viz_mode_buttons.hpp"

#include <optional>

namespace pf_tracker::viz {
namespace {

/// Inputs under which every request the mode allows is accepted: fresh states, link up, battery unknown.
MissionInputs favourableInputs() {
  MissionInputs in;
  in.own.ok = true;
  in.target.ok = true;
  in.navdata_ok = true;
  in.battery_percent = -1.0;
  in.flight = FlightState::Unknown;
  return in;
}

/// A machine in `mode`, reached through the machine's own transitions (no copy of the rules).
std::optional<MissionMachine> machineIn(MissionMode mode, const MissionConfig& config) {
  MissionMachine machine(config);
  MissionInputs in = favourableInputs();
  const auto step = [&](ModeRequest r) { machine.request(r, in); };
  const auto fly = [&]() {
    step(ModeRequest::Takeoff);
    in.flight = FlightState::Hovering;  // the drone reports it is up: TAKING_OFF -> HOVER
    machine.update(in);
  };
  switch (mode) {
    case MissionMode::Landed:
      break;
    case MissionMode::TakingOff:
      step(ModeRequest::Takeoff);
      break;
    case MissionMode::Hover:
      fly();
      break;
    case MissionMode::Track:
      fly();
      step(ModeRequest::Track);
      break;
    case MissionMode::Landing:
      fly();
      step(ModeRequest::Land);
      break;
    case MissionMode::Emergency:
      step(ModeRequest::Emergency);
      break;
  }
  if (machine.mode() != mode) {
    return std::nullopt;
  }
  return machine;
}

}  // namespace

ButtonState panelButton(const DroneStatus& status, ModeRequest request, const MissionConfig& config) {
  auto machine = machineIn(status.mode, config);
  if (!machine) {
    return {true, ""};
  }
  MissionInputs in;
  in.own.ok = status.own_state_ok;
  in.own.reason = status.own_state_ok ? "" : "own odometry not fresh";
  in.target.ok = status.target_ok;
  in.target.reason = status.target_ok ? "" : "target odometry not fresh";
  in.battery_percent = status.battery_percent;
  in.navdata_ok = status.link_ok;
  in.flight = FlightState::Unknown;
  const Transition t = machine->request(request, in);
  if (!t.accepted) {
    return {false, t.reason};
  }
  // A LAND that re-sends the land command is useful (lost datagrams); "already LANDED" is not.
  if (!t.changed && t.action == DriverAction::None) {
    return {false, t.reason.empty() ? std::string("nothing to change") : t.reason};
  }
  return {true, ""};
}

}  // namespace pf_tracker::viz
