// Gains and geometry of the potential-field controller (DESIGN.md section 4).
// Pure configuration: no ROS. One loader (in the controller nodelet) fills it from parameters.
#pragma once

#include "pf_tracker/core/control/command_mapping.hpp"  // MappingKind

namespace pf_tracker {

/// Parameters of PotentialField. Defaults are the gains tuned for the `model` command mapping on the
/// identified AR.Drone 2.0 dynamics (doc/readme/core.md lists the measured numbers).
///
/// Terms used below: e = q_g - q_d is the goal error, d = clearance_m - safety_margin_m is the
/// "field distance" of an obstacle (clearance from the drone's hull to the obstacle's surface, minus
/// the safety margin), n the unit normal from the obstacle toward the drone.
struct FieldConfig {
  /// lambda1: attractive position gain [1/s]. v_att,pos = lambda1 * e near the goal. 3 with the
  /// `model` mapping's position prediction (MappingConfig::predict_position), which takes the command
  /// latency out of this loop; 2 was the limit without it. Lowered on a slow loop, see below.
  double lambda1_per_s = 3.0;
  /// On a loop with a long delay (the latency plus the tilt lag of the model the mapping flies,
  /// PotentialField::setLoopDelay) lambda1 falls linearly from lambda1_per_s at
  /// lambda1_full_until_s to lambda1_lagged_per_s at lambda1_lagged_from_s and beyond; it is never
  /// raised by it. At 0.2 s lag with 0.2 s latency, lambda1 3 limit-cycles around the goal (+-5 cm at
  /// full tilt, 1 Hz) where 2.5 settles; a constant 2.5 costs the nominal plant 0.1-0.35 s of
  /// experiment 1. `make sweep`'s goal domain (216 runs each; constant 3 / constant 2.5 / this):
  /// experiment 1 met in 206 / 209 / 209, experiment 3 in 214 / 216 / 215 (measured in session 8).
  double lambda1_lagged_per_s = 2.5;
  double lambda1_full_until_s = 0.25;   ///< [s]
  double lambda1_lagged_from_s = 0.4;   ///< [s]
  /// lambda2: relative-velocity gain [-]. v_att,vel = lambda2 * (p_t - p_d) (paper eq. 6-7, sign fixed).
  double lambda2 = 0.0;
  /// Deceleration the approach profile plans with [m/s^2]: far from the goal the attractive position
  /// term is limited to sqrt(2 * a * |e|) so the drone can brake in time (a gradient of a potential too,
  /// see PotentialField::attractivePotential). 0 disables the profile (pure paper law lambda1 * e).
  /// Tuned for the nominal airframe (c1 c2 = 10.3 m/s^2 per unit tilt: 1.4 is 65 % of its full-tilt
  /// acceleration from rest); see approach_scales_with_authority.
  double approach_accel_mps2 = 1.4;
  /// Scale approach_accel_mps2 down with the identified authority (PotentialField::setAuthority): the
  /// deceleration available at full tilt is proportional to c1 c2 (issue 12: a -30 % airframe
  /// overshot experiment 1 by 0.2 m braking on the nominal one's profile).
  bool approach_scales_with_authority = true;
  /// eta1: position-repulsion gain [m^4/s]. v_rep,pos = eta1 / d^3 * n inside the influence distance.
  double eta1_m4ps = 0.2;
  /// eta2: closing-speed repulsion gain [-]. v_rep,vel = eta2 * max(0, -(p_d - p_o).n) * n.
  double eta2 = 1.0;
  /// d0: obstacles whose field distance d is at least this do not act [m].
  double influence_distance_m = 1.5;
  /// Safety margin subtracted from the hull clearance [m]; d = clearance - margin.
  double safety_margin_m = 0.5;
  /// Smallest d used in the formulas [m]; inside it (the margin is already violated) the repulsion
  /// stays at its value at this distance instead of dividing by ~0. Must be < influence_distance_m.
  double min_clearance_m = 0.05;
  /// Largest stiffness of one obstacle's position repulsion, |d v_rep,pos / d d| [1/s]; 0: the paper's
  /// eta1 / d^3 down to min_clearance_m. Close to an obstacle the paper's slope 3 eta1 / d^4 reaches
  /// tens of 1/s, and two facing walls add theirs: with the ~0.1 s command latency that is a limit
  /// cycle between them (corridor scenario). Below the knee where the slope reaches this value the
  /// repulsion goes on growing linearly with this slope (still a potential's gradient, C1 at the knee).
  double repulsion_stiffness_max_per_s = 4.0;
  /// Standoff radius r_s: the goal is this far from the target, on the target-to-drone line,
  /// in the horizontal plane [m] (paper: 1 m). PotentialField::hold() uses an explicit goal instead.
  double standoff_radius_m = 1.0;
  /// Saturation of the summed desired velocity |v| <= v_max, direction kept [m/s].
  double speed_limit_mps = 2.5;
  /// Yaw-rate command = yaw_gain * wrapped heading error [1/s].
  double yaw_gain_per_s = 1.5;
  /// Limit of the yaw-rate command [rad/s] (AR.Drone indoor control_yaw is 1.75 rad/s).
  double yaw_rate_limit_radps = 1.75;
  /// Height of the tracking goal, world frame [m]. The paper works in the horizontal plane: the goal's
  /// z is this altitude, not the target's height.
  double tracking_altitude_m = 1.0;
  /// Escape gain [-]: tangential velocity around an obstacle that blocks the way to the goal, as a
  /// fraction of that obstacle's repulsion (breaks the collinear local minimum). 0 disables it.
  double escape_gain = 2.0;
  /// Below this |sin| of the angle between the way to the goal and the obstacle normal, the geometry
  /// is called collinear and the escape turns LEFT (counter-clockwise seen from above) [-].
  double collinear_tolerance = 0.05;
  /// Restoring term along the standoff ring (TRACK, when the target gives a preferred bearing): the
  /// standoff goal is turned toward the preferred bearing by this fraction of the bearing error, so
  /// the attraction pulls the drone back along the ring at ring_restoring_gain * lambda1 [1/s] instead
  /// of letting a trim or steady wind walk it around the person [-]. 0 disables it.
  double ring_restoring_gain = 0.25;
  /// The goal is turned by at most this angle [rad].
  double ring_restoring_max_rad = 0.35;
  /// The term fades out linearly as the target's horizontal speed reaches this (a walking person is
  /// followed, not circled) [m/s].
  double ring_restoring_fade_speed_mps = 0.3;

  /// Throws std::invalid_argument naming the field and its value ("FieldConfig.eta1_m4ps must be > 0,
  /// got -1") for a non-finite, negative or inconsistent value.
  void validate() const;
};

/// Field gains recommended for each mapping (the defaults of FieldConfig are the `model` ones).
FieldConfig recommendedFieldConfig(MappingKind mapping);

}  // namespace pf_tracker
