// Which of the control panel's buttons are valid in a drone's current mode, decided by the
// controller's own MissionMachine (mission_modes.hpp) so the transition rules exist only once.
#pragma once

#include "pf_tracker/core/control/mission_modes.hpp"

#include <array>
#include <string>

namespace pf_tracker::viz {

/// The panel's requests in button order.
constexpr std::array<ModeRequest, 6> kPanelRequests{ModeRequest::Takeoff, ModeRequest::Track, ModeRequest::Hover,
                                                    ModeRequest::Land,    ModeRequest::Emergency,
                                                    ModeRequest::Reset};

/// What the panel knows of one drone (from its ControllerState message).
struct DroneStatus {
  MissionMode mode = MissionMode::Landed;
  bool own_state_ok = false;
  bool target_ok = false;
  double battery_percent = -1.0;  ///< [%], negative = unknown
  bool link_ok = false;           ///< link_state == "OK"
};

/// Verdict on one request.
struct ButtonState {
  bool enabled = false;
  std::string reason;  ///< the controller's refusal text when disabled ("" when enabled)
};

/// Asks a MissionMachine, brought into status.mode, whether `request` would be accepted with the
/// inputs in status. `config` should be the controller's (defaults otherwise). Requests that are
/// accepted but change nothing and send nothing ("already HOVER") count as disabled; LAND while
/// landing stays enabled because the controller re-sends the land command. If the mode cannot be reached through the machine's own
/// transitions (a future rule change), the button stays enabled and the controller decides.
ButtonState panelButton(const DroneStatus& status, ModeRequest request,
                        const MissionConfig& config = MissionConfig());

}  // namespace pf_tracker::viz
