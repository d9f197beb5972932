# One drone of the fleet as /fleet/state sees it (pf_tracker/FleetState).
string name
bool present                  # answering: its controller reports a live navdata link
string absent_reason          # why it is left out of fleet transactions ("" when present)
uint8 mode                    # ControllerState mode constants
string mode_name
string link_state             # ControllerState.link_state
float32 battery_percent       # [%], -1 unknown
string hold_reason            # why it is in its own hover right now ("" if not)
string failsafe               # ControllerState.failsafe: the rung of the failsafe ladder in force ("" none)
string safety_status          # its safety filter: "ok", "active", "infeasible", "disabled" (ControllerState)
float64 state_age_s           # age of its newest ControllerState [s]; -1 never received
