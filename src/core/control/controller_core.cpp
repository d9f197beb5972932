#include "pf_tracker/core/control/controller_core.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <limits>
#include <stdexcept>

namespace pf_tracker {

void ControllerConfig::validate() const {
  field.validate();
  mapping.validate();
  geofence.validate();
  mission.validate();
  odometry_crosscheck.validate();
  maneuver.validate();
  requireNonNegative("tilt_limit_min_gain", tilt_limit_min_gain);
  requirePositive("tilt_limit_timeout_s", tilt_limit_timeout_s);
  requirePositive("own_stale_after_s", own_stale_after_s);
  requirePositive("target_stale_after_s", target_stale_after_s);
  requirePositive("navdata_stale_after_s", navdata_stale_after_s);
  requirePositive("obstacles_stale_after_s", obstacles_stale_after_s);
  requirePositive("obstacles_hover_after_s", obstacles_hover_after_s);
  requirePositive("waypoint_stale_after_s", waypoint_stale_after_s);
  requirePositive("slot_stale_after_s", slot_stale_after_s);
  requirePositive("navdata_brake_full_tilt_mps", navdata_brake_full_tilt_mps);
  requireNonNegative("navdata_brake_until_mps", navdata_brake_until_mps);
  requirePositive("navdata_brake_max_age_s", navdata_brake_max_age_s);
  requirePositive("infeasible_hold_after_s", infeasible_hold_after_s);
  requirePositive("infeasible_release_after_s", infeasible_release_after_s);
  if (obstacles_hover_after_s < obstacles_stale_after_s) {
    throw std::invalid_argument("obstacles_hover_after_s (" + std::to_string(obstacles_hover_after_s) +
                                ") must be >= obstacles_stale_after_s (" + std::to_string(obstacles_stale_after_s) + ")");
  }
  const SafetyConfig sc = effectiveSafetyConfig(*this);
  sc.validate();
  if (sc.max_measurement_age_s < obstacles_hover_after_s) {
    throw std::invalid_argument("safety.max_measurement_age_s (" + std::to_string(sc.max_measurement_age_s) +
                                ") must be >= obstacles_hover_after_s (" + std::to_string(obstacles_hover_after_s) +
                                ")");
  }
  if (!std::isnan(preferred_bearing_rad)) requireFinite("preferred_bearing_rad", preferred_bearing_rad);
  requireNonNegative("target_keepout_m", target_keepout_m);
  requirePositive("target_keepout_gain_per_s", target_keepout_gain_per_s);
  if (target_keepout_m >= field.standoff_radius_m && field.standoff_radius_m > 0.0) {
    throw std::invalid_argument("target_keepout_m (" + std::to_string(target_keepout_m) +
                                ") must be < field.standoff_radius_m (" +
                                std::to_string(field.standoff_radius_m) + ")");
  }
}

Eigen::Vector3d limitTargetApproach(const Eigen::Vector3d& drone_position_W, const Eigen::Vector3d& velocity_W,
                                    const Eigen::Vector3d& target_position_W,
                                    const Eigen::Vector3d& target_velocity_W, double keepout_m, double gain_per_s,
                                    bool* limited, double reaction_time_s, double decel_mps2) {
  Eigen::Vector3d away = drone_position_W - target_position_W;
  away.z() = 0.0;
  const double distance = away.norm();
  if (limited) *limited = false;
  if (distance < 1e-6) return velocity_W;  // on top of the target: no direction to limit
  away /= distance;
  // closing speed of the pair along the line (positive = getting closer)
  const double closing = -(velocity_W - target_velocity_W).dot(away);
  double allowed = gain_per_s * (distance - keepout_m);  // negative inside: must open the gap
  if (reaction_time_s > 0.0 && decel_mps2 > 0.0) {
    allowed = std::min(allowed, maxClosingSpeed(distance - keepout_m, reaction_time_s, decel_mps2));
  }
  if (closing <= allowed) return velocity_W;
  if (limited) *limited = true;
  return velocity_W + (closing - allowed) * away;
}

SafetyConfig effectiveSafetyConfig(const ControllerConfig& config) {
  SafetyConfig s = config.safety;
  s.geofence_enabled = true;
  s.geofence_min_W = config.geofence.min_W;
  s.geofence_max_W = config.geofence.max_W;
  s.geofence_stop_margin_m = config.geofence.stop_margin_m;
  s.speed_limit_mps = config.field.speed_limit_mps;
  s.vertical_speed_limit_mps = config.mapping.limits.control_vz_max_mps;
  return s;
}

std::vector<SafetyHazard> hazardsFrom(const std::vector<ObstacleSample>& obstacles, double age_s,
                                      const std::string& own_name, double peer_priority_bias) {
  std::vector<SafetyHazard> out;
  out.reserve(obstacles.size());
  for (const ObstacleSample& o : obstacles) {
    SafetyHazard h;
    h.id = o.id;
    h.kind = o.kind == ObstacleKind::Static ? SafetyHazard::Kind::Static
             : o.kind == ObstacleKind::Body ? SafetyHazard::Kind::Body
                                            : SafetyHazard::Kind::Peer;
    h.clearance_m = o.clearance_m;
    h.normal_W = o.normal_W;
    h.velocity_W = o.velocity_W;
    h.peer_position_W = o.center_W;
    h.cooperative = true;  // every drone of the fleet runs this filter on the same mocap data
    if (h.kind == SafetyHazard::Kind::Peer) {
      const std::string peer = o.id.rfind("body:", 0) == 0 ? o.id.substr(5) : o.id;
      h.responsibility = peerResponsibility(own_name, peer, peer_priority_bias);
    }
    h.age_s = std::max(0.0, age_s);
    out.push_back(h);
  }
  return out;
}

namespace {
const ControllerConfig& validated(const ControllerConfig& c) {
  c.validate();
  return c;
}
}  // namespace

ControllerCore::ControllerCore(const ControllerConfig& config)
    : config_(validated(config)),
      machine_(config_.mission),
      field_(std::make_unique<PotentialField>(config_.field)),
      mapper_(std::make_unique<CommandMapper>(config_.mapping)),
      geofence_(config_.geofence),
      safety_(std::make_unique<SafetyFilter>(effectiveSafetyConfig(config_))),
      crosscheck_(config_.odometry_crosscheck),
      ring_anchor_(config_.preferred_bearing_rad),
      maneuver_(config_.maneuver) {}

void ControllerCore::setOwnState(const DroneState& drone, double stamp_s) {
  own_ = drone;
  own_stamp_s_ = stamp_s;
  have_own_ = true;
  crosscheck_.addOwnState(stamp_s, drone.position_W.head<2>(), drone.yaw_rad);
}

void ControllerCore::setNavdataVelocity(const Eigen::Vector2d& velocity_B, double stamp_s) {
  crosscheck_.addNavdataVelocity(stamp_s, velocity_B);
  if (velocity_B.allFinite() && std::isfinite(stamp_s)) {
    navdata_velocity_B_ = velocity_B;
    navdata_velocity_stamp_s_ = stamp_s;
    have_navdata_velocity_ = true;
  }
}

void ControllerCore::setTarget(const TargetState& target, double stamp_s) {
  target_ = target;
  target_stamp_s_ = stamp_s;
  have_target_ = true;
}

void ControllerCore::setObstacles(const std::vector<ObstacleSample>& obstacles, double stamp_s) {
  obstacles_ = obstacles;
  obstacles_stamp_s_ = stamp_s;
  have_obstacles_ = true;
}

void ControllerCore::setWaypoint(const Eigen::Vector3d& carrot_W, bool direct, double stamp_s) {
  requireFinite("waypoint carrot_W", carrot_W);
  waypoint_W_ = carrot_W;
  waypoint_direct_ = direct;
  waypoint_stamp_s_ = stamp_s;
  have_waypoint_ = true;
}

void ControllerCore::setSlot(const SlotReference& slot, double stamp_s) {
  slot_ = slot;  // validated at use (the field names a non-finite slot)
  slot_stamp_s_ = stamp_s;
  have_slot_ = true;
}

void ControllerCore::setNavdata(double battery_percent, FlightState flight, double stamp_s) {
  battery_percent_ = std::isfinite(battery_percent) ? battery_percent : -1.0;
  flight_ = flight;
  navdata_stamp_s_ = stamp_s;
  have_navdata_ = true;
}

MissionInputs ControllerCore::inputs(double now_s) const {
  MissionInputs in;
  in.now_s = now_s;
  in.own = checkState("own odom", have_own_, own_stamp_s_, now_s, own_.position_W, own_.velocity_W,
                      config_.own_stale_after_s);
  if (in.own.ok && !std::isfinite(own_.yaw_rad)) in.own = StateCheck{false, "own odom not finite"};
  if (in.own.ok && crosscheck_.tripped()) in.own = StateCheck{false, crosscheck_.reason()};
  in.target = checkState("target odom", have_target_, target_stamp_s_, now_s, target_.position_W,
                         target_.velocity_W, config_.target_stale_after_s);
  const bool navdata_fresh = have_navdata_ && now_s - navdata_stamp_s_ <= config_.navdata_stale_after_s;
  in.navdata_ok = navdata_fresh;
  in.battery_percent = navdata_fresh ? battery_percent_ : -1.0;
  in.flight = navdata_fresh ? flight_ : FlightState::Unknown;
  return in;
}

void ControllerCore::captureHoldPoint(const MissionInputs& in) {
  if (!in.own.ok) {
    hold_valid_ = false;  // captured at the first step with a fresh own state
    return;
  }
  hold_point_W_ = geofence_.clampGoal(own_.position_W);
  hold_yaw_rad_ = own_.yaw_rad;
  hold_valid_ = true;
}

Transition ControllerCore::request(ModeRequest request, double now_s) {
  const MissionInputs in = inputs(now_s);
  const MissionMode before = machine_.mode();
  Transition t = machine_.request(request, in);
  if (t.accepted && request == ModeRequest::Takeoff) failsafe_cause_.clear();
  if (t.accepted && machine_.mode() == MissionMode::Hover && before != MissionMode::Hover) {
    captureHoldPoint(in);
  }
  // The operator's word ends the identification flight; HOVER then holds where the drone is.
  if (t.accepted && maneuver_.running() && request != ModeRequest::Takeoff) {
    maneuver_.abort();
    if (machine_.mode() == MissionMode::Hover) captureHoldPoint(in);
  }
  return t;
}

Transition ControllerCore::check(ModeRequest request, double now_s) const {
  MissionMachine trial = machine_;  // a copy: the real machine is untouched
  return trial.request(request, inputs(now_s));
}

std::string ControllerCore::failsafe(const ControlStep& s) const {
  if (!failsafe_cause_.empty()) return failsafe_cause_;
  const bool flying_mode = s.mode == MissionMode::Hover || s.mode == MissionMode::Track;
  if (!flying_mode) return "";
  if (!s.hold_reason.empty()) return "hover: " + s.hold_reason;
  if (!s.degraded_reason.empty()) return "hold: " + s.degraded_reason;
  if (s.computed && s.safety.status == SafetyStatus::Infeasible) return "safety: infeasible";
  return "";
}

bool ControllerCore::identifyAfterTakeoff() const {
  return config_.identify_after_takeoff && config_.mapping.kind == MappingKind::Model && config_.mapping.identify;
}

bool ControllerCore::holdPoint(Eigen::Vector3d* point_W, double* yaw_rad) const {
  if (!hold_valid_) return false;
  if (point_W) *point_W = hold_point_W_;
  if (yaw_rad) *yaw_rad = hold_yaw_rad_;
  return true;
}

Eigen::Vector3d ControllerCore::arbitrate(const FieldOutput& f, bool tracking, double obstacle_age_s,
                                          const std::vector<ObstacleSample>& obstacles, ControlStep* out) {
  // 1. the field's command (goal already inside the fence)
  Eigen::Vector3d v = f.v_command_W;
  // Braking planned on the airframe the mapping flies (identified once confident): a weak one cannot
  // brake at the configured 1.5 m/s^2 (issue 12: 2 of 19 scenarios lost the people margin).
  const MappingModel model = mapper_->modelInUse();
  SafetyAirframe airframe;
  airframe.drag_per_s = model.drag_per_s;
  airframe.full_tilt_speed_mps = model.thrust_speed_mps * std::sin(config_.mapping.limits.euler_angle_max_rad);
  // 2. the target keep-out
  if (tracking) {
    // In HOVER (and the identification flight) it also plans the braking: the field does not steer
    // around the target there. TRACK keeps the linear limit: the field holds the standoff itself.
    double reaction_s = 0.0, decel = 0.0;
    if (out->mode == MissionMode::Hover) {
      Eigen::Vector3d toward = own_.position_W - target_.position_W;
      toward.z() = 0.0;
      const double approach = toward.norm() > 1e-6 ? target_.velocity_W.dot(toward.normalized()) : 0.0;
      reaction_s = config_.safety.reaction_time_s;
      decel = safety_->horizontalDecel(airframe, approach);
    }
    v = limitTargetApproach(own_.position_W, v, target_.position_W, target_.velocity_W, config_.target_keepout_m,
                            config_.target_keepout_gain_per_s, &out->keepout_limited, reaction_s, decel);
    // The drone follows its command with a lag (slowly with the `paper` mapping): when it is
    // actually closing faster than the barrier allows, command the excess away from the target too.
    bool measured_limited = false;
    const Eigen::Vector3d v_measured = limitTargetApproach(own_.position_W, own_.velocity_W, target_.position_W,
                                                           target_.velocity_W, config_.target_keepout_m,
                                                           config_.target_keepout_gain_per_s, &measured_limited,
                                                           reaction_s, decel);
    if (measured_limited) {
      v += v_measured - own_.velocity_W;
      out->keepout_limited = true;
    }
  }
  // 3. without the filter, the geofence's own limiter; with it, the faces are rows of the QP
  if (!config_.safety.enabled) {
    bool limited = false;
    v = geofence_.limitVelocity(own_.position_W, v, &limited);
    out->geofence_limited = out->geofence_limited || limited;
  }
  out->v_desired_W = v;
  // 4. the safety filter: the last word
  out->safety = safety_->filter(own_.position_W, own_.velocity_W, v,
                                hazardsFrom(obstacles, obstacle_age_s, config_.name, config_.safety.peer_priority_bias),
                                airframe);
  if (out->safety.worst_id.rfind("geofence:", 0) == 0) out->geofence_limited = true;
  return out->safety.v_safe_W;
}

ControlStep ControllerCore::step(double now_s, bool compute) {
  ControlStep out;
  out.stamp_s = now_s;
  // On the ground the cross-check starts over (its verdict is for one flight).
  if (machine_.mode() == MissionMode::Landed) crosscheck_.reset();
  const MissionInputs in = inputs(now_s);
  out.transition = machine_.update(in);
  if (out.transition.changed &&
      (out.transition.to == MissionMode::Landing || out.transition.to == MissionMode::Emergency)) {
    failsafe_cause_ = std::string(out.transition.to == MissionMode::Landing ? "land: " : "emergency: ") +
                      out.transition.reason;
  }
  if (out.transition.changed && machine_.mode() == MissionMode::Hover) captureHoldPoint(in);
  out.mode = machine_.mode();
  if (out.transition.changed && out.transition.from == MissionMode::TakingOff && out.mode == MissionMode::Hover &&
      identifyAfterTakeoff()) {
    maneuver_.start(now_s);
    tilt_checked_ = false;
  }
  if (out.mode != MissionMode::Hover && maneuver_.running()) maneuver_.abort();
  if (out.mode != last_mode_) {
    // A new flight starts the bias estimate afresh (the trim of the last one, maybe another battery
    // or a knock on landing, is not this one's); between HOVER and TRACK it carries over, since
    // the trim is the airframe's, learnt in the hover and the identification flight. Every mode
    // change restarts the preferred bearing on the ring.
    if (out.mode == MissionMode::TakingOff || out.mode == MissionMode::Landed) mapper_->resetDisturbance();
    ring_anchor_.reset();
    last_mode_ = out.mode;
  }
  out.tilt_limit_rad = mapper_->config().limits.euler_angle_max_rad;
  if (tilt_change_ == TiltChange::Pending && now_s - tilt_requested_s_ > config_.tilt_limit_timeout_s) {
    tilt_change_ = TiltChange::Failed;
  }
  out.own_state_ok = in.own.ok;
  out.target_ok = in.target.ok;
  out.navdata_ok = in.navdata_ok;
  out.battery_percent = in.battery_percent;
  out.field.nearest_clearance_m = std::numeric_limits<double>::infinity();

  // Own hover only when the drone cannot be steered (see the safety contract in the header).
  const bool flying_mode = out.mode == MissionMode::Hover || out.mode == MissionMode::Track;
  const double obstacle_age_s = now_s - obstacles_stamp_s_;
  if (!flying_mode) {
    out.hold_reason = machine_.holdReason(in);
  } else if (tilt_change_ != TiltChange::None) {
    std::ostringstream msg;
    msg << std::fixed << std::setprecision(3);
    if (tilt_change_ == TiltChange::Pending) msg << "changing the firmware tilt limit to " << tilt_wanted_rad_ << " rad";
    else msg << "the driver did not confirm the firmware tilt limit " << tilt_wanted_rad_ << " rad within "
             << config_.tilt_limit_timeout_s << " s: holding in the firmware hover, land";
    out.hold_reason = msg.str();
    out.identifying = tilt_change_ == TiltChange::Pending;  // the flight is not over until the limit is in use
  } else if (!in.own.ok) {
    out.hold_reason = in.own.reason;
  } else if (config_.require_obstacles && !have_obstacles_) {
    out.hold_reason = "obstacles never received";
  } else if (config_.require_obstacles && obstacle_age_s > config_.obstacles_hover_after_s) {
    std::ostringstream msg;
    msg << "obstacles stale (" << std::fixed << std::setprecision(2) << obstacle_age_s << " s > "
        << config_.obstacles_hover_after_s << " s)";
    out.hold_reason = msg.str();
  }
  if (out.hold_reason.empty() && out.mode == MissionMode::Hover && !hold_valid_) captureHoldPoint(in);

  if (in.own.ok) brake_done_ = false;
  if (!out.hold_reason.empty()) {
    was_holding_ = true;
    infeasible_since_s_ = feasible_since_s_ = -1.0;
    // Own state lost in flight: brake on the drone's own (fresh) navdata velocity first.
    const bool navdata_fresh = have_navdata_velocity_ && now_s - navdata_velocity_stamp_s_ >= -1e-9 &&
                               now_s - navdata_velocity_stamp_s_ <= config_.navdata_brake_max_age_s;
    if (flying_mode && !in.own.ok && config_.navdata_brake && !brake_done_ && navdata_fresh) {
      if (navdata_velocity_B_.norm() < config_.navdata_brake_until_mps) {
        brake_done_ = true;
      } else {
        const Eigen::Vector2d f =
            (-navdata_velocity_B_ / config_.navdata_brake_full_tilt_mps).cwiseMax(-1.0).cwiseMin(1.0);
        out.mapping.command.linear_x = f.x();  // forward fraction: nose down accelerates forward
        out.mapping.command.linear_y = f.y();  // left fraction
        out.navdata_brake = true;
        out.hold_reason += "; braking on the navdata velocity";
      }
    }
    return out;  // all-zero command, or the navdata brake
  }
  // Degraded but steerable: hold with avoidance.
  const bool tracking = out.mode == MissionMode::Track && in.target.ok;
  if (machine_.config().require_navdata && !in.navdata_ok) {
    out.degraded_reason = "no navdata from the drone";
  } else if (out.mode == MissionMode::Track && !in.target.ok) {
    out.degraded_reason = in.target.reason;
  } else if (out.mode == MissionMode::Track && have_slot_ && now_s - slot_stamp_s_ > config_.slot_stale_after_s) {
    std::ostringstream msg;
    msg << "formation slot stale (" << std::fixed << std::setprecision(2) << now_s - slot_stamp_s_ << " s > "
        << config_.slot_stale_after_s << " s)";
    out.degraded_reason = msg.str();
  } else if (config_.require_obstacles && obstacle_age_s > config_.obstacles_stale_after_s) {
    std::ostringstream msg;
    msg << "obstacles stale (" << std::fixed << std::setprecision(2) << obstacle_age_s << " s > "
        << config_.obstacles_stale_after_s << " s)";
    out.degraded_reason = msg.str();
  }
  // The ladder's infeasibility rung: TRACK suspended into a hold where the drone is, until the filter
  // has been feasible again for a while.
  if (out.mode != MissionMode::Track) {
    infeasible_hold_ = false;
  } else if (!infeasible_hold_ && infeasible_since_s_ >= 0.0 &&
             now_s - infeasible_since_s_ >= config_.infeasible_hold_after_s) {
    infeasible_hold_ = true;
    infeasible_hold_W_ = geofence_.clampGoal(own_.position_W);
  } else if (infeasible_hold_ && feasible_since_s_ >= 0.0 &&
             now_s - feasible_since_s_ >= config_.infeasible_release_after_s) {
    infeasible_hold_ = false;
  }
  if (infeasible_hold_ && out.degraded_reason.empty()) {
    std::ostringstream msg;
    msg << "safety filter infeasible for " << std::fixed << std::setprecision(1) << config_.infeasible_hold_after_s
        << " s: holding here until it is feasible for " << config_.infeasible_release_after_s << " s";
    out.degraded_reason = msg.str();
  }
  if (!compute) return out;

  static const std::vector<ObstacleSample> kNone;
  const std::vector<ObstacleSample>& obstacles = config_.require_obstacles ? obstacles_ : kNone;
  try {
    if (was_holding_) mapper_->reset();
    MappingInput mi;
    mi.velocity_W = own_.velocity_W;
    mi.yaw_rad = own_.yaw_rad;
    mi.stamp_s = now_s;
    mi.measurement_age_s = std::clamp(now_s - own_stamp_s_, 0.0, 1.0);  // the mocap sample's age
    // The field acts on the state the command will meet (MappingConfig::predict_position): the drone
    // and the target (or slot) moved on by the measurement's age and the latency; the keep-out and
    // the safety filter keep the measured state (they budget the latency themselves).
    const MappingPrediction ahead = mapper_->predict(mi);
    DroneState own_ahead = own_;
    own_ahead.position_W += ahead.displacement_W;
    own_ahead.velocity_W = ahead.velocity_W;
    // The way to the goal the approach brakes on: last step's goal (this step's comes out of the field).
    const Eigen::Vector2d toward_W =
        have_field_goal_ ? Eigen::Vector2d((last_field_goal_W_ - own_.position_W).head<2>()) : Eigen::Vector2d::Zero();
    field_->setAuthority(mapper_->approachAuthorityRatio(toward_W, own_.yaw_rad));
    const MappingModel flown = mapper_->modelInUse();
    field_->setLoopDelay(flown.latency_s + flown.tilt_time_constant_s);
    out.field_lambda1_per_s = field_->lambda1();
    out.field_approach_accel_mps2 = field_->approachAccel();
    if (maneuver_.running()) maneuver_.update(now_s, mapper_->estimate());
    out.identifying = maneuver_.running();
    maybeRequestTiltLimit(now_s, &out);
    out.identification_done = maneuver_.identified() && tilt_change_ == TiltChange::None;
    FieldOutput f;
    if (tracking && out.degraded_reason.empty()) {
      if (have_slot_) {
        // A formation slot: the field works on position and velocity relative to the slot.
        requireFinite("slot position_W", slot_.position_W);  // before the prediction mixes them
        requireFinite("slot velocity_W", slot_.velocity_W);
        f = field_->follow(own_ahead, slot_.position_W + slot_.velocity_W * ahead.horizon_s, slot_.velocity_W,
                           target_.position_W, obstacles, &escape_latch_);
        out.following_slot = true;
      } else {
        TargetState target = target_;
        target.preferred_bearing_rad =
            ring_anchor_.update(own_.position_W, target_.position_W, target_.velocity_W,
                                config_.field.standoff_radius_m, config_.field.ring_restoring_fade_speed_mps);
        target.position_W += target_.velocity_W * ahead.horizon_s;
        f = field_->track(own_ahead, target, obstacles, &escape_latch_);
      }
      const Eigen::Vector3d clamped = geofence_.clampGoal(f.goal_W);
      const Eigen::Vector3d d = target_.position_W - own_.position_W;
      const double face = std::hypot(d.x(), d.y()) > 1e-6 ? std::atan2(d.y(), d.x()) : own_.yaw_rad;
      out.navigation_goal_W = clamped;
      const bool carrot = have_waypoint_ && !waypoint_direct_ && now_s - waypoint_stamp_s_ <= config_.waypoint_stale_after_s;
      if (carrot) {
        // The way to the goal is blocked: the field attracts to the navigation function's carrot.
        Eigen::Vector3d c = waypoint_W_;
        c.z() = clamped.z();
        f = field_->hold(own_ahead, geofence_.clampGoal(c), face, obstacles, &escape_latch_);
        out.following_waypoint = true;
      } else if (!clamped.isApprox(f.goal_W, 1e-12)) {
        // The standoff goal is outside the fence: hold the nearest point inside, still facing the target.
        f = field_->hold(own_ahead, clamped, face, obstacles, &escape_latch_);
        out.geofence_limited = true;
      }
      last_goal_W_ = clamped;
      last_goal_yaw_rad_ = face;
      goal_valid_ = true;
    } else if (out.mode == MissionMode::Track && infeasible_hold_) {
      f = field_->hold(own_ahead, infeasible_hold_W_, goal_valid_ ? last_goal_yaw_rad_ : own_.yaw_rad, obstacles, &escape_latch_);
    } else if (out.mode == MissionMode::Track) {
      // Target stale (or navdata/obstacles degraded): hold the last goal, still avoiding.
      if (!goal_valid_) {
        last_goal_W_ = geofence_.clampGoal(own_.position_W);
        last_goal_yaw_rad_ = own_.yaw_rad;
        goal_valid_ = true;
      }
      f = field_->hold(own_ahead, last_goal_W_, last_goal_yaw_rad_, obstacles, &escape_latch_);
    } else if (out.identifying) {
      // The identification flight: follow its reference around the hover point (inside the fence),
      // keeping the hover heading.
      const IdentificationManeuver::Reference ref = maneuver_.reference(now_s);
      const Eigen::Vector3d ahead_W(std::cos(hold_yaw_rad_), std::sin(hold_yaw_rad_), 0.0);
      f = field_->follow(own_ahead, geofence_.clampGoal(hold_point_W_ + ref.offset_W), ref.velocity_W,
                         own_ahead.position_W + 100.0 * ahead_W, obstacles, &escape_latch_);
      goal_valid_ = false;
    } else {
      f = field_->hold(own_ahead, hold_point_W_, hold_yaw_rad_, obstacles, &escape_latch_);
      goal_valid_ = false;
    }
    // The keep-out toward a fresh target holds in the infeasibility hold too (the target still moves),
    // and in HOVER: the drone's own target is in no one's obstacle list for it (the map leaves it out
    // for the drone that tracks it), so a person walking at a hovering drone must still be kept out.
    const bool keepout = in.target.ok && ((tracking && (out.degraded_reason.empty() || infeasible_hold_)) ||
                                          out.mode == MissionMode::Hover);
    f.v_command_W = arbitrate(f, keepout, std::max(0.0, obstacle_age_s), obstacles, &out);
    // A hazard moved the drone (the filter changed the command): the bearing it comes to rest at on the
    // ring is accepted, not fought back to through the hazard or a neighbour (the restoring term is for
    // a slow trim drift in free space).
    if (out.safety.status == SafetyStatus::Active || out.safety.status == SafetyStatus::Infeasible) {
      ring_anchor_.reset();
    }
    if (out.safety.status != SafetyStatus::Infeasible) {
      infeasible_since_s_ = -1.0;
      if (feasible_since_s_ < 0.0) feasible_since_s_ = now_s;
    } else {
      feasible_since_s_ = -1.0;
      if (infeasible_since_s_ < 0.0) infeasible_since_s_ = now_s;
    }

    mi.velocity_command_W = f.v_command_W;
    mi.yaw_rate_command_radps = f.yaw_rate_command_radps;
    out.mapping = mapper_->map(mi);
    out.field = f;
    out.computed = true;
    last_field_goal_W_ = f.goal_W;
    have_field_goal_ = true;
    was_holding_ = false;
  } catch (const std::invalid_argument& e) {
    out.hold_reason = std::string("rejected input: ") + e.what();
    out.mapping = MappingOutput();
    out.computed = false;
    have_field_goal_ = false;
    was_holding_ = true;
  }
  return out;
}

void ControllerCore::maybeRequestTiltLimit(double now_s, ControlStep* out) {
  if (!config_.auto_tilt_limit || tilt_checked_ || tilt_change_ != TiltChange::None) return;
  if (machine_.mode() != MissionMode::Hover || maneuver_.running() || !maneuver_.identified()) return;
  tilt_checked_ = true;  // once per identification flight
  if (!mapper_->modelInUse().identified) return;
  const double current = mapper_->config().limits.euler_angle_max_rad;
  const double wanted = tiltLimitForNominalAuthority(DroneLimits().euler_angle_max_rad, mapper_->authorityRatio());
  if (!tiltLimitRaiseWorthwhile(current, wanted, config_.tilt_limit_min_gain)) return;
  tilt_change_ = TiltChange::Pending;
  tilt_wanted_rad_ = wanted;
  tilt_requested_s_ = now_s;
  out->tilt_limit_request_rad = wanted;
}

void ControllerCore::tiltLimitConfirmed(double euler_angle_max_rad) {
  if (tilt_change_ == TiltChange::None || !std::isfinite(euler_angle_max_rad)) return;
  if (std::abs(euler_angle_max_rad - tilt_wanted_rad_) < 1e-3) {
    mapper_->setTiltLimit(tilt_wanted_rad_);  // keeps the identified model
    config_.mapping.limits.euler_angle_max_rad = tilt_wanted_rad_;
    tilt_change_ = TiltChange::None;
    was_holding_ = true;
  } else if (tilt_change_ == TiltChange::Failed &&
             std::abs(euler_angle_max_rad - mapper_->config().limits.euler_angle_max_rad) < 1e-3) {
    tilt_change_ = TiltChange::None;  // the drone kept the old limit: the scale is known again
  }
}

void ControllerCore::reconfigure(const FieldConfig& field, const MappingConfig& mapping) {
  auto new_field = std::make_unique<PotentialField>(field);  // throws before anything changes
  auto new_mapper = std::make_unique<CommandMapper>(mapping);
  ControllerConfig next = config_;
  next.field = field;
  next.mapping = mapping;
  auto new_safety = std::make_unique<SafetyFilter>(effectiveSafetyConfig(next));  // speed limits follow
  safety_ = std::move(new_safety);
  field_ = std::move(new_field);
  mapper_ = std::move(new_mapper);
  config_.field = field;
  config_.mapping = mapping;
  was_holding_ = true;
}

}  // namespace pf_tracker
