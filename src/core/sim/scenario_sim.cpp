#include "pf_tracker/core/sim/scenario_sim.hpp"

#include "pf_tracker/core/map/navigation_function.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPhysicsDt_s = 0.002;
// The driver's push and read-back of a new firmware tilt limit, as ClosedLoopConfig::tilt_limit_switch_s [s].
constexpr double kTiltSwitch_s = 0.5;
constexpr double kPi = 3.14159265358979323846;

/// Signed horizontal distance from p to a box (negative inside), nearest surface point and normal.
double boxDistance(const ScenarioBox& b, const Eigen::Vector2d& p, Eigen::Vector2d* q, Eigen::Vector2d* n) {
  const Eigen::Vector2d c = p.cwiseMax(b.min_W).cwiseMin(b.max_W);
  const Eigen::Vector2d d = p - c;
  if (d.norm() > 1e-12) {
    *q = c;
    *n = d.normalized();
    return d.norm();
  }
  // inside: the nearest face
  const double faces[4] = {p.x() - b.min_W.x(), b.max_W.x() - p.x(), p.y() - b.min_W.y(), b.max_W.y() - p.y()};
  const Eigen::Vector2d normals[4] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
  int k = static_cast<int>(std::min_element(faces, faces + 4) - faces);
  *n = normals[k];
  *q = p - faces[k] * normals[k];
  return -faces[k];
}

Eigen::Vector2d cylinderCenter(const ScenarioCylinder& c, double t) {
  return c.center_W + c.velocity_W * std::max(0.0, std::min(t, c.stop_s) - c.start_s);
}

Eigen::Vector2d cylinderVelocity(const ScenarioCylinder& c, double t) {
  return t >= c.start_s && t < c.stop_s ? c.velocity_W : Eigen::Vector2d::Zero();
}

Eigen::Vector3d targetAt(const ScenarioTarget& tg, double t) { return tg.position_W + tg.velocity_W * t; }

TargetState formationTarget(const ScenarioFormation& f, double t) {
  TargetState out;
  if (f.trajectory) {
    const TrajectorySample ts = f.trajectory->sample(t);
    out.position_W = ts.position_W;
    out.velocity_W = ts.velocity_W;
  } else {
    out.position_W = targetAt(f.target, t);
    out.velocity_W = f.target.velocity_W;
  }
  return out;
}

struct Agent {
  std::unique_ptr<ControllerCore> core;
  std::unique_ptr<NavigationFunction> nav;
  double last_plan_s = -1e9;
  bool have_goal = false;
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  std::unique_ptr<DroneDynamics> dyn;
  std::deque<std::pair<double, DynamicsState>> history;  // true states for the measurement age
  std::deque<std::pair<double, CommandFractions>> in_flight;  // the command latency
  int phase = 0;  // 0 flying; a drone that left its formation: 1 descending (LAND), 2 on the ground
  // A firmware tilt limit the controller asked for (auto_tilt_limit), as the driver pushes it and
  // reads it back: in effect on the airframe and confirmed to the controller kTiltSwitch_s later.
  double tilt_pending_rad = std::numeric_limits<double>::quiet_NaN();
  double tilt_confirm_s = 0.0;
};

// The driver takes a tilt-limit request (ControlStep::tilt_limit_request_rad, given once) to the drone.
void noteTiltRequest(Agent& a, const ControlStep& st, double t) {
  if (!std::isfinite(st.tilt_limit_request_rad) || std::isfinite(a.tilt_pending_rad)) return;
  a.tilt_pending_rad = st.tilt_limit_request_rad;
  a.tilt_confirm_s = t + kTiltSwitch_s;
}

double goalError(const Scenario& s, const ScenarioDrone& d, const Eigen::Vector3d& p, double t) {
  const Eigen::Vector3d tg = targetAt(d.target, t);
  const double rho = (p - tg).head<2>().norm();
  const double standoff = s.controller.field.standoff_radius_m;
  return std::hypot(rho - standoff, p.z() - s.controller.field.tracking_altitude_m);
}

}  // namespace

ScenarioResult runScenario(const Scenario& s) {
  s.controller.validate();
  requirePositive("Scenario.duration_s", s.duration_s);
  requirePositive("Scenario.control_rate_hz", s.control_rate_hz);
  requireInRange("Scenario.command_latency_s", s.command_latency_s, 0.0, 1.0);
  requireInRange("Scenario.measurement_age_s", s.measurement_age_s, 0.0, 0.5);
  if (s.drones.empty()) throw std::invalid_argument("Scenario " + s.name + " has no drones");

  const std::size_t n = s.drones.size();
  // ---- formations: which drone belongs to which (members now or by a later join) ----
  std::vector<int> formation_of(n, -1);
  std::vector<Formation> forms;
  std::vector<std::size_t> next_event(s.formations.size(), 0);
  std::vector<bool> starts_tracking(n, true);
  auto indexOf = [&](const std::string& name) {
    for (std::size_t i = 0; i < n; ++i) {
      if (s.drones[i].name == name) return i;
    }
    throw std::invalid_argument("Scenario " + s.name + ": formation names unknown drone '" + name + "'");
  };
  for (std::size_t f = 0; f < s.formations.size(); ++f) {
    forms.emplace_back(s.formations[f].config);
    auto claim = [&](const std::string& name) {
      const std::size_t i = indexOf(name);
      if (formation_of[i] >= 0 && formation_of[i] != static_cast<int>(f)) {
        throw std::invalid_argument("Scenario " + s.name + ": drone " + name + " in two formations");
      }
      formation_of[i] = static_cast<int>(f);
    };
    for (const std::string& d : s.formations[f].config.drones) claim(d);
    for (const ScenarioFormationEvent& e : s.formations[f].events) {
      claim(e.drone);
      // a drone whose first event is a join waits in HOVER until then
      if (e.join && !forms.back().isMember(e.drone)) starts_tracking[indexOf(e.drone)] = false;
    }
    for (std::size_t k = 1; k < s.formations[f].events.size(); ++k) {
      if (s.formations[f].events[k].t_s < s.formations[f].events[k - 1].t_s) {
        throw std::invalid_argument("Scenario " + s.name + ": formation events must be in time order");
      }
    }
  }
  double last_event_s = 0.0;
  std::vector<Agent> agents(n);
  for (std::size_t i = 0; i < n; ++i) {
    ControllerConfig cc = s.controller;
    cc.name = s.drones[i].name;
    agents[i].core = std::make_unique<ControllerCore>(cc);
    agents[i].dyn = std::make_unique<DroneDynamics>(s.plant, s.controller.mapping.limits);
    DynamicsState st;
    st.position_W = s.drones[i].start_W;
    st.yaw_rad = s.drones[i].yaw_rad;
    agents[i].dyn->reset(st);
    agents[i].dyn->setHover();
  }
  const SafetyConfig safety = effectiveSafetyConfig(s.controller);
  // The map's clearance at flight height (static obstacles only), for the navigation function.
  auto static_clearance = [&](const Eigen::Vector2d& p) {
    double c = kInf;
    Eigen::Vector2d q, nrm;
    for (const ScenarioBox& b : s.boxes) c = std::min(c, boxDistance(b, p, &q, &nrm));
    for (const ScenarioCylinder& cyl : s.cylinders) {
      if (!cyl.body) c = std::min(c, (p - cyl.center_W).norm() - cyl.radius_m);
    }
    return c;
  };
  if (s.navigation && (!s.boxes.empty() || !s.cylinders.empty())) {
    NavigationConfig nc;
    nc.min_W = s.controller.geofence.min_W.head<2>();
    nc.max_W = s.controller.geofence.max_W.head<2>();
    nc.required_clearance_m = s.hull_radius_m + safety.static_margin_m;
    for (std::size_t i = 0; i < n; ++i) agents[i].nav = std::make_unique<NavigationFunction>(nc, static_clearance);
  }
  const double ellipsoid_scale = safety.peer_horizontal_m / safety.peer_vertical_m;
  auto targetOf = [&](std::size_t i, double t) {
    if (formation_of[i] >= 0) return formationTarget(s.formations[formation_of[i]], t);
    TargetState tg;
    tg.position_W = targetAt(s.drones[i].target, t);
    tg.velocity_W = s.drones[i].target.velocity_W;
    return tg;
  };

  ScenarioResult res;
  res.name = s.name;
  res.feasible = s.feasible;
  res.expect_reached = s.expect_reached;
  res.min_static_clearance_m = kInf;
  res.min_body_clearance_m = kInf;
  res.min_peer_ellipsoid_m = kInf;
  res.min_peer_center_m = kInf;
  res.paths.resize(n);
  res.target_paths.resize(s.formations.size());
  res.slot_paths.resize(s.formations.size());
  bool last_step_all_in = false;
  double slot_error_sq = 0.0;
  long slot_error_n = 0;
  std::vector<int> movers;
  for (std::size_t c = 0; c < s.cylinders.size(); ++c) {
    if (s.cylinders[c].body) movers.push_back(static_cast<int>(c));
  }
  res.body_paths.resize(movers.size());

  // What drone i's map would report at time t_seen with the drone at p (measured).
  auto obstaclesFor = [&](std::size_t i, const Eigen::Vector3d& p, double t_seen) {
    std::vector<ObstacleSample> out;
    const Eigen::Vector2d p2 = p.head<2>();
    auto add = [&](ObstacleSample o) {
      if (o.clearance_m <= s.sensing_range_m) out.push_back(std::move(o));
    };
    for (const ScenarioBox& b : s.boxes) {
      Eigen::Vector2d q, nrm;
      const double dist = boxDistance(b, p2, &q, &nrm);
      ObstacleSample o;
      o.id = b.id;
      o.kind = ObstacleKind::Static;
      o.clearance_m = dist - s.hull_radius_m;
      o.normal_W = Eigen::Vector3d(nrm.x(), nrm.y(), 0.0);
      o.nearest_point_W = Eigen::Vector3d(q.x(), q.y(), p.z());
      add(o);
    }
    auto cylinder = [&](const std::string& id, const Eigen::Vector2d& c, double r, const Eigen::Vector2d& v,
                        ObstacleKind kind) {
      const Eigen::Vector2d d = p2 - c;
      const double dist = d.norm();
      if (dist < 1e-9) return;
      ObstacleSample o;
      o.id = id;
      o.kind = kind;
      o.clearance_m = dist - r - s.hull_radius_m;
      o.normal_W = Eigen::Vector3d(d.x() / dist, d.y() / dist, 0.0);
      o.nearest_point_W = Eigen::Vector3d(c.x() + r * o.normal_W.x(), c.y() + r * o.normal_W.y(), p.z());
      o.velocity_W = Eigen::Vector3d(v.x(), v.y(), 0.0);
      add(o);
    };
    for (const ScenarioCylinder& c : s.cylinders) {
      cylinder(c.id, cylinderCenter(c, t_seen), c.radius_m, cylinderVelocity(c, t_seen),
               c.body ? ObstacleKind::Body : ObstacleKind::Static);
    }
    for (std::size_t f = 0; f < s.formations.size(); ++f) {
      if (formation_of[i] == static_cast<int>(f)) continue;  // my own target: the keep-out, not an obstacle
      const TargetState tg = formationTarget(s.formations[f], t_seen);
      cylinder("body:" + s.formations[f].config.target, tg.position_W.head<2>(), s.formations[f].target.radius_m,
               tg.velocity_W.head<2>(), ObstacleKind::Body);
    }
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const ScenarioTarget& tg = s.drones[j].target;
      if (formation_of[j] < 0 && tg.person && formation_of[i] < 0 &&
          (s.drones[i].target.position_W - tg.position_W).norm() > 1e-9) {  // not my own target
        cylinder("body:target_of_" + s.drones[j].name, targetAt(tg, t_seen).head<2>(), tg.radius_m,
                 tg.velocity_W.head<2>(), ObstacleKind::Body);
      }
      // the other drone, as mocap saw it at t_seen (a sphere for the field, its centre for the filter)
      const DynamicsState& other = agents[j].history.front().second;
      const Eigen::Vector3d d = p - other.position_W;
      const double dist = d.norm();
      if (dist < 1e-9) continue;
      ObstacleSample o;
      o.id = "body:" + s.drones[j].name;
      o.kind = ObstacleKind::Drone;
      o.clearance_m = dist - 2.0 * s.hull_radius_m;
      o.normal_W = d / dist;
      o.nearest_point_W = other.position_W + s.hull_radius_m * o.normal_W;
      o.center_W = other.position_W;
      o.velocity_W = other.velocity_W;
      add(o);
    }
    return out;
  };

  const double control_period = 1.0 / s.control_rate_hz;
  double next_control_s = 0.0;
  double last_outside_s = 0.0;
  bool started = false;
  const long steps = static_cast<long>(std::ceil(s.duration_s / kPhysicsDt_s));
  for (long k = 0; k <= steps; ++k) {
    const double t = k * kPhysicsDt_s;
    // ---- ground truth, every physics step ----
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = agents[i].dyn->state().position_W;
      Eigen::Vector2d q, nrm;
      for (const ScenarioBox& b : s.boxes) {
        res.min_static_clearance_m = std::min(res.min_static_clearance_m, boxDistance(b, p.head<2>(), &q, &nrm) - s.hull_radius_m);
      }
      for (const ScenarioCylinder& c : s.cylinders) {
        const double cl = (p.head<2>() - cylinderCenter(c, t)).norm() - c.radius_m - s.hull_radius_m;
        double& slot = c.body ? res.min_body_clearance_m : res.min_static_clearance_m;
        slot = std::min(slot, cl);
      }
      for (std::size_t f = 0; f < s.formations.size(); ++f) {
        if (formation_of[i] == static_cast<int>(f)) continue;
        res.min_body_clearance_m = std::min(res.min_body_clearance_m,
            (p - formationTarget(s.formations[f], t).position_W).head<2>().norm() - s.formations[f].target.radius_m -
                s.hull_radius_m);
      }
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const ScenarioTarget& tg = s.drones[j].target;
        if (formation_of[j] < 0 && formation_of[i] < 0 && tg.person &&
            (s.drones[i].target.position_W - tg.position_W).norm() > 1e-9) {
          res.min_body_clearance_m = std::min(res.min_body_clearance_m,
              (p - targetAt(tg, t)).head<2>().norm() - tg.radius_m - s.hull_radius_m);
        }
        if (j > i) {
          Eigen::Vector3d dp = p - agents[j].dyn->state().position_W;
          res.min_peer_center_m = std::min(res.min_peer_center_m, dp.norm());
          dp.z() *= ellipsoid_scale;
          res.min_peer_ellipsoid_m = std::min(res.min_peer_ellipsoid_m, dp.norm() - safety.peer_horizontal_m);
        }
      }
      agents[i].history.emplace_back(t, agents[i].dyn->state());
      while (agents[i].history.size() > 1 && agents[i].history[1].first <= t - s.measurement_age_s + 1e-12) {
        agents[i].history.pop_front();
      }
    }
    // ---- control, at the control rate ----
    if (t + 1e-12 >= next_control_s) {
      next_control_s += control_period;
      const double t_seen = std::max(0.0, t - s.measurement_age_s);
      // ---- the fleet: join/leave events, then every formation's slots from what mocap saw ----
      std::vector<bool> has_slot(n, false);
      std::vector<SlotState> slot_of(n);
      for (std::size_t f = 0; f < forms.size(); ++f) {
        const ScenarioFormation& sf = s.formations[f];
        while (started && next_event[f] < sf.events.size() && sf.events[next_event[f]].t_s <= t + 1e-12) {
          const ScenarioFormationEvent& e = sf.events[next_event[f]++];
          const std::size_t i = indexOf(e.drone);
          Agent& a = agents[i];
          if (e.join) {
            if (a.phase != 0 || a.core->mode() == MissionMode::Landed) {  // on the ground: take off first
              a.phase = 0;
              a.core->setNavdata(90.0, FlightState::Landed, t);
              const Transition to = a.core->request(ModeRequest::Takeoff, t);
              if (!to.accepted) throw std::logic_error("join: takeoff refused: " + to.reason);
              a.core->setNavdata(90.0, FlightState::Hovering, t);
              noteTiltRequest(a, a.core->step(t), t);
            }
            forms[f].join(e.drone);
            const Transition tr = a.core->request(ModeRequest::Track, t);
            if (!tr.accepted) throw std::logic_error("join: track refused: " + tr.reason);
          } else {
            // as /fleet/leave: the slot is given up and the drone lands (an obstacle until it is down
            // and, on the floor, still one: ground truth keeps judging the separation to it)
            forms[f].leave(e.drone);
            a.core->clearSlot();
            a.core->request(ModeRequest::Land, t);
            a.phase = 1;
            a.in_flight.clear();
          }
          last_event_s = t;
        }
        std::vector<Eigen::Vector3d> seen;
        for (const std::string& m : forms[f].members()) seen.push_back(agents[indexOf(m)].history.front().second.position_W);
        const TargetState tg = formationTarget(sf, t_seen);
        if (forms[f].update(tg.position_W, tg.velocity_W, t_seen, seen)) ++res.slot_assignments;
        std::vector<std::pair<std::string, Eigen::Vector3d>> slots_now;
        if (forms[f].assigned()) {
          for (std::size_t k = 0; k < forms[f].members().size(); ++k) {
            const std::size_t i = indexOf(forms[f].members()[k]);
            slot_of[i] = forms[f].slotOf(k);
            has_slot[i] = true;
            const SlotState go = forms[f].referenceFor(k, seen[k]);  // around the ring, never across
            SlotReference ref;
            ref.position_W = go.position_W;
            ref.velocity_W = go.velocity_W;
            agents[i].core->setSlot(ref, t_seen);
            slots_now.emplace_back(forms[f].members()[k], slot_of[i].position_W);
          }
        }
        res.target_paths[f].push_back(formationTarget(sf, t).position_W);
        res.slot_paths[f].push_back(std::move(slots_now));
      }
      for (std::size_t i = 0; i < n; ++i) {
        Agent& a = agents[i];
        const DynamicsState& m = a.history.front().second;
        DroneState own;
        own.position_W = m.position_W;
        own.velocity_W = m.velocity_W;
        own.yaw_rad = m.yaw_rad;
        a.core->setOwnState(own, t_seen);
        a.core->setTarget(targetOf(i, t_seen), t_seen);
        a.core->setObstacles(obstaclesFor(i, m.position_W, t_seen), t_seen);
        a.core->setNavdata(90.0, a.phase == 0 ? FlightState::Hovering : a.phase == 1 ? FlightState::Landing
                                                                                       : FlightState::Landed, t);
        if (a.nav && a.have_goal) {
          // replanned at a few Hz and when the goal moves a cell (in the stack: a background thread)
          if (t - a.last_plan_s >= s.replan_period_s || a.nav->goalMoved(a.goal_W)) {
            const Eigen::Vector2d from = m.position_W.head<2>();
            a.nav->plan(a.goal_W, &from);
            a.last_plan_s = t;
          }
          const NavigationWaypoint w = a.nav->waypoint(m.position_W.head<2>());
          if (w.valid) a.core->setWaypoint(Eigen::Vector3d(w.carrot_W.x(), w.carrot_W.y(), m.position_W.z()), w.direct, t_seen);
        }
        if (!started) {
          if (!a.core->request(ModeRequest::Takeoff, t).accepted) throw std::logic_error("takeoff refused");
          noteTiltRequest(a, a.core->step(t), t);  // navdata says hovering: TAKING_OFF -> HOVER
          if (starts_tracking[i]) {
            const Transition tr = a.core->request(ModeRequest::Track, t);
            if (!tr.accepted) throw std::logic_error("track refused: " + tr.reason);
          }
        }
        const auto cpu_start = std::chrono::steady_clock::now();
        const ControlStep st = a.core->step(t);
        res.controller_cpu_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - cpu_start).count();
        noteTiltRequest(a, st, t);
        if (std::isfinite(a.tilt_pending_rad) && t >= a.tilt_confirm_s) {
          DroneLimits limits = s.controller.mapping.limits;
          limits.euler_angle_max_rad = a.tilt_pending_rad;
          const DynamicsState now = a.dyn->state();
          a.dyn = std::make_unique<DroneDynamics>(s.plant, limits);
          a.dyn->reset(now);
          a.dyn->setHover();
          a.in_flight.clear();
          a.core->tiltLimitConfirmed(a.tilt_pending_rad);
          a.tilt_pending_rad = std::numeric_limits<double>::quiet_NaN();
        }
        if (st.computed) ++res.controller_steps;
        if (st.computed && st.mode == MissionMode::Track) {
          a.goal_W = st.navigation_goal_W.head<2>();
          a.have_goal = true;
        }
        if (!st.computed && (st.mode == MissionMode::Hover || st.mode == MissionMode::Track)) ++res.own_hover_steps;
        if (st.computed && st.safety.status == SafetyStatus::Infeasible) {
          if (res.infeasible_steps == 0) {
            std::ostringstream why;
            why << "t=" << t << " " << s.drones[i].name << " worst " << st.safety.worst_id << " relax "
                << st.safety.relaxation_mps << " rows:";
            for (const SafetyRow& r : st.safety.rows) {
              if (r.id != "speed" && r.distance_m < 2.0) why << " " << r.id << "(" << r.distance_m << ")";
            }
            res.first_infeasible = why.str();
          }
          ++res.infeasible_steps;
        }
        a.in_flight.emplace_back(t + s.command_latency_s, st.mapping.command);
        res.paths[i].push_back(a.dyn->state().position_W);
      }
      for (std::size_t b = 0; b < movers.size(); ++b) res.body_paths[b].push_back(cylinderCenter(s.cylinders[movers[b]], t));
      started = true;
      bool all_in = true;
      double min_center = kInf;
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Vector3d& p = agents[i].dyn->state().position_W;
        for (std::size_t j = i + 1; j < n; ++j) min_center = std::min(min_center, (p - agents[j].dyn->state().position_W).norm());
        if (formation_of[i] >= 0) {
          if (!has_slot[i]) continue;  // left its formation: holds, nothing to reach
          const double e = (p - slot_of[i].position_W).norm();
          all_in = all_in && e <= s.reach_band_m;
          if (t >= s.formation_settle_s && t >= last_event_s + s.formation_settle_s) {
            slot_error_sq += e * e;
            ++slot_error_n;
            res.slot_error_max_m = std::max(res.slot_error_max_m, e);
          }
        } else {
          all_in = all_in && goalError(s, s.drones[i], p, t) <= s.reach_band_m;
        }
      }
      res.min_peer_center_per_step_m.push_back(min_center);
      if (t >= s.formation_settle_s && t >= last_event_s + s.formation_settle_s) {
        for (std::size_t f = 0; f < forms.size(); ++f) {
          if (!forms[f].config().even_spacing || forms[f].members().size() < 2) continue;
          const Eigen::Vector3d tg = formationTarget(s.formations[f], t).position_W;
          std::vector<double> bearings;
          for (const std::string& m : forms[f].members()) {
            const Eigen::Vector3d d = agents[indexOf(m)].dyn->state().position_W - tg;
            bearings.push_back(std::atan2(d.y(), d.x()) * 180.0 / kPi);
          }
          std::sort(bearings.begin(), bearings.end());
          const double ideal = 360.0 / static_cast<double>(bearings.size());
          for (std::size_t k = 0; k < bearings.size(); ++k) {
            const double gap = k + 1 < bearings.size() ? bearings[k + 1] - bearings[k] : bearings[0] + 360.0 - bearings[k];
            res.spacing_error_max_deg = std::max(res.spacing_error_max_deg, std::abs(gap - ideal));
          }
        }
      }
      if (!all_in) last_outside_s = t;
      last_step_all_in = all_in;
    }
    if (k == steps) break;
    for (std::size_t i = 0; i < n; ++i) {
      Agent& a = agents[i];
      if (a.phase == 1) {  // landing: the firmware descends on its own (the controller sends zero)
        CommandFractions down;
        down.linear_z = -1.0;
        a.dyn->setCommand(down);
        a.in_flight.clear();
        if (a.dyn->state().position_W.z() <= 0.05) a.phase = 2;
      }
      if (a.phase == 2) {  // on the floor: motors off
        DynamicsState ground = a.dyn->state();
        ground.position_W.z() = 0.0;
        ground.velocity_W.setZero();
        a.dyn->reset(ground);
        a.in_flight.clear();
        continue;
      }
      while (!a.in_flight.empty() && a.in_flight.front().first <= t + 1e-12) {
        const CommandFractions& c = a.in_flight.front().second;
        if (c.isHover()) a.dyn->setHover(); else a.dyn->setCommand(c);
        a.in_flight.pop_front();
      }
      a.dyn->step(kPhysicsDt_s);
    }
  }
  bool all_in = true;
  for (std::size_t i = 0; i < n; ++i) {
    if (formation_of[i] >= 0) continue;  // judged on its slot at the last control step
    all_in = all_in && goalError(s, s.drones[i], agents[i].dyn->state().position_W, s.duration_s) <= s.reach_band_m;
  }
  all_in = all_in && (forms.empty() || last_step_all_in);  // formation members: at the last control step
  res.slot_error_rms_m = slot_error_n > 0 ? std::sqrt(slot_error_sq / static_cast<double>(slot_error_n)) : 0.0;
  res.reached = all_in;
  res.reach_time_s = all_in ? last_outside_s : -1.0;
  res.contact = res.min_static_clearance_m < 0.0 || res.min_body_clearance_m < 0.0 || res.min_peer_ellipsoid_m < 0.0;
  res.margin_kept = res.min_static_clearance_m >= safety.static_margin_m &&
                    res.min_body_clearance_m >= safety.body_margin_m && res.min_peer_ellipsoid_m >= safety.peer_margin_m;
  return res;
}

namespace {

Scenario base(const std::string& name, const std::string& description) {
  Scenario s;
  s.name = name;
  s.description = description;
  s.controller.mapping.kind = MappingKind::Model;
  s.controller.field = recommendedFieldConfig(MappingKind::Model);
  s.controller.geofence.min_W = Eigen::Vector3d(-6.0, -5.0, 0.0);
  s.controller.geofence.max_W = Eigen::Vector3d(6.0, 5.0, 3.0);
  return s;
}

ScenarioDrone drone(const std::string& name, const Eigen::Vector2d& start, const Eigen::Vector2d& marker,
                    bool person = false) {
  ScenarioDrone d;
  d.name = name;
  d.start_W = Eigen::Vector3d(start.x(), start.y(), 1.0);
  const Eigen::Vector2d to = marker - start;
  d.yaw_rad = std::atan2(to.y(), to.x());
  d.target.position_W = Eigen::Vector3d(marker.x(), marker.y(), 1.0);
  d.target.person = person;
  return d;
}

ScenarioBox box(const std::string& id, double x0, double y0, double x1, double y1) {
  ScenarioBox b;
  b.id = id;
  b.min_W = Eigen::Vector2d(x0, y0);
  b.max_W = Eigen::Vector2d(x1, y1);
  return b;
}

ScenarioCylinder pole(const std::string& id, double x, double y, double r) {
  ScenarioCylinder c;
  c.id = id;
  c.center_W = Eigen::Vector2d(x, y);
  c.radius_m = r;
  return c;
}

/// n drones on a circle of radius r, each going to the opposite point (its marker 1 m beyond it).
Scenario swap(const std::string& name, int n, double r) {
  Scenario s = base(name, std::to_string(n) + " drones on a circle of radius " + std::to_string(r).substr(0, 3) +
                              " m swap to the opposite side through the centre");
  s.duration_s = 40.0;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * kPi * k / n;
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    s.drones.push_back(drone("drone" + std::to_string(k + 1), r * u, -(r + 1.0) * u));
  }
  return s;
}

}  // namespace

std::vector<Scenario> scenarioSuite() {
  std::vector<Scenario> out;
  {
    Scenario s = base("u_shape", "U of three boxes opening toward the drone, target behind it");
    s.duration_s = 35.0;
    s.boxes = {box("u_back", 0.4, -1.0, 0.6, 1.0), box("u_left", -1.0, 0.8, 0.6, 1.0),
               box("u_right", -1.0, -1.0, 0.6, -0.8)};
    s.drones = {drone("drone1", {-4.0, 0.0}, {3.0, 0.0})};
    out.push_back(s);
  }
  {
    Scenario s = base("broad_wall", "2.4 m wall across the line, target behind it");
    s.duration_s = 30.0;
    s.boxes = {box("wall", -0.1, -1.2, 0.1, 1.2)};
    s.drones = {drone("drone1", {-4.0, 0.0}, {3.0, 0.0})};
    out.push_back(s);
  }
  {
    Scenario s = base("gap_0.4m_wall", "wall across the room with a 0.4 m gap (narrower than the 0.6 m drone)");
    s.duration_s = 20.0;
    s.expect_reached = false;  // no way through, none around: it must stop in front, not squeeze
    s.boxes = {box("wall_south", -0.1, -5.0, 0.1, -0.2), box("wall_north", -0.1, 0.2, 0.1, 5.0)};
    s.drones = {drone("drone1", {-4.0, 0.0}, {3.0, 0.0})};
    out.push_back(s);
  }
  {
    Scenario s = base("gap_1.0m_poles", "two poles 1.0 m apart on the line (too narrow for hull + margins)");
    s.duration_s = 25.0;
    s.cylinders = {pole("pole_a", 0.0, 0.9, 0.2), pole("pole_b", 0.0, -0.9, 0.2)};
    s.drones = {drone("drone1", {-4.0, 0.0}, {3.0, 0.0})};
    out.push_back(s);
  }
  {
    Scenario s = base("gap_2.2m_wall", "wall across the room with a 2.2 m gap (wide enough with margins)");
    s.duration_s = 20.0;
    s.boxes = {box("wall_south", -0.1, -5.0, 0.1, -1.1), box("wall_north", -0.1, 1.1, 0.1, 5.0)};
    s.drones = {drone("drone1", {-4.0, 0.0}, {3.0, 0.0})};
    out.push_back(s);
  }
  const struct {
    const char* name;
    Eigen::Vector2d from, dir;
  } directions[] = {{"front", {6.0, 0.0}, {-1.0, 0.0}}, {"side", {0.0, -6.0}, {0.0, 1.0}},
                    {"behind", {-6.0, 0.0}, {1.0, 0.0}}};
  for (double speed : {0.5, 1.0, 2.0, 3.0}) {
    for (const auto& dir : directions) {
      std::ostringstream name;
      name << "body_" << dir.name << "_" << speed << "mps";
      Scenario s = base(name.str(), std::string("a person walks through the hovering drone from the ") + dir.name);
      s.duration_s = 1.0 + 12.0 / speed + 5.0;
      // Beyond the guarantee: a body that closes faster than the drone can get out of its path.
      s.feasible = speed <= 2.0;
      ScenarioCylinder body = pole("person", dir.from.x(), dir.from.y(), 0.25);
      body.velocity_W = speed * dir.dir;
      body.start_s = 1.0;
      body.body = true;
      s.cylinders = {body};
      s.drones = {drone("drone1", {0.0, 0.0}, {1.0, 0.0})};  // the goal is where it starts
      out.push_back(s);
    }
  }
  for (double speed : {2.0, 3.0}) {
    std::ostringstream name;
    name << "corridor_runner_" << speed << "mps";
    Scenario s = base(name.str(), "a person runs down a 2.4 m corridor at the drone: no way past, only ahead");
    s.duration_s = 1.0 + 8.0 / speed + 6.0;
    // 3 m/s is faster than the drone's 2.5 m/s speed limit: it cannot stay ahead (beyond the guarantee)
    s.feasible = speed <= 2.5;
    s.boxes = {box("corridor_south", -6.0, -1.4, 6.0, -1.2), box("corridor_north", -6.0, 1.2, 6.0, 1.4)};
    ScenarioCylinder body = pole("runner", -5.5, 0.0, 0.25);
    body.velocity_W = Eigen::Vector2d(speed, 0.0);
    body.start_s = 1.0;
    body.stop_s = 1.0 + 8.0 / speed;  // stops at x = 2.5
    body.body = true;
    s.cylinders = {body};
    s.drones = {drone("drone1", {0.0, 0.0}, {1.0, 0.0})};
    s.expect_reached = false;  // its goal is where the runner stops
    out.push_back(s);
  }
  {
    Scenario s = base("two_head_on", "two drones fly at each other along one line");
    s.duration_s = 25.0;
    s.drones = {drone("drone1", {-3.0, 0.0}, {3.0, 0.0}), drone("drone2", {3.0, 0.0}, {-3.0, 0.0})};
    out.push_back(s);
  }
  out.push_back(swap("swap_4", 4, 3.0));
  out.push_back(swap("swap_8", 8, 3.5));
  {
    Scenario s = base("person_through_fleet", "a person walks at 1 m/s through a row of four hovering drones");
    s.duration_s = 18.0;
    ScenarioCylinder body = pole("person", 0.0, -6.0, 0.25);
    body.velocity_W = Eigen::Vector2d(0.0, 1.0);
    body.start_s = 1.0;
    body.body = true;
    s.cylinders = {body};
    for (int k = 0; k < 4; ++k) {
      const double y = -1.95 + 1.3 * k;
      s.drones.push_back(drone("drone" + std::to_string(k + 1), {0.0, y}, {1.0, y}));
    }
    out.push_back(s);
  }
  return out;
}

Scenario formationPersonScenario(bool with_leave_join) {
  Scenario s = base(with_leave_join ? "formation_person_leave_join" : "formation_person",
                    "three drones at 120 deg around a walking person, the ring fixed in the world");
  s.duration_s = with_leave_join ? 60.0 : 30.0;
  s.navigation = false;  // open room: no static obstacles to plan around
  s.controller.geofence.min_W = Eigen::Vector3d(-5.0, -4.5, 0.0);
  s.controller.geofence.max_W = Eigen::Vector3d(5.0, 4.5, 3.0);
  ScenarioFormation f;
  f.config.name = "ring";
  f.config.target = "person";
  f.config.even_spacing = true;
  f.config.radius_m = 1.5;
  f.config.height_m = 1.2;
  f.config.frame = FormationFrame::World;  // as config/fleet_formation.yaml
  FormationSlotSpec behind;
  behind.bearing_rad = kPi;  // the first slot behind the walker
  f.config.slots = {behind};
  f.config.drones = {"drone1", "drone2", "drone3"};
  f.target.person = true;
  WalkingPersonConfig w;
  w.start_W = Eigen::Vector3d(0.0, 0.0, 1.2);
  w.area_min_W = Eigen::Vector2d(-2.0, -1.5);
  w.area_max_W = Eigen::Vector2d(2.0, 1.5);
  w.speed_max_mps = 0.8;  // as config/fleet_formation.yaml (the demo and the rostest)
  w.turn_rate_max_radps = 1.0;
  w.seed = 3;
  f.trajectory = std::make_shared<WalkingPersonTrajectory>(w);
  if (with_leave_join) f.events = {{25.0, "drone3", false}, {40.0, "drone3", true}};
  s.formations.push_back(f);
  s.drones = {drone("drone1", {-3.0, 0.0}, {0.0, 0.0}), drone("drone2", {2.0, 2.5}, {0.0, 0.0}),
              drone("drone3", {2.0, -2.5}, {0.0, 0.0})};
  for (ScenarioDrone& d : s.drones) d.start_W.z() = 1.2;
  return s;
}

Scenario fleetScaleScenario(int n, unsigned seed) {
  if (n < 5 || n % 5 != 0) {
    throw std::invalid_argument("fleetScaleScenario: n must be a positive multiple of 5, got " + std::to_string(n));
  }
  const int groups = n / 5;
  // cells of 9 m, an even number of columns: cell 2k and 2k+1 are neighbours in a row and swap drones
  int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(groups))));
  cols += cols % 2;
  if (groups == 1) cols = 1;
  const int rows = (groups + cols - 1) / cols;
  const double cell_m = 9.0;  // target circle 1 m + ring 1.5 m + hull: neighbouring formations stay ~3 m apart
  Scenario s = base("fleet_scale_" + std::to_string(n),
                    std::to_string(n) + " drones: two columns of five swap through each other into the neighbouring "
                    "cells' formations around walking targets, then follow them");
  s.duration_s = 45.0;
  s.navigation = false;
  s.formation_settle_s = 30.0;
  const Eigen::Vector2d origin(-0.5 * cols * cell_m, -0.5 * rows * cell_m);
  s.controller.geofence.min_W = Eigen::Vector3d(origin.x() - 1.0, origin.y() - 1.0, 0.0);
  s.controller.geofence.max_W = Eigen::Vector3d(-origin.x() + 1.0, -origin.y() + 1.0, 3.0);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.05, 0.05);
  auto centre = [&](int g) {
    return Eigen::Vector2d(origin.x() + (g % cols + 0.5) * cell_m, origin.y() + (g / cols + 0.5) * cell_m);
  };
  for (int g = 0; g < groups; ++g) {
    // five drones in a column (1.2 m apart, jittered by 5 cm) half way to the partner cell, 0.75 m on this side of
    // the middle: the two columns of a pair pass through each other on the way to the other's ring
    const int partner = (g ^ 1) < groups ? (g ^ 1) : g;
    const Eigen::Vector2d c = centre(g);
    const double side = partner == g ? 1.0 : (centre(partner).x() > c.x() ? 1.0 : -1.0);
    for (int m = 0; m < 5; ++m) {
      ScenarioDrone d;
      d.name = "drone" + std::to_string(5 * g + m + 1);
      d.start_W = Eigen::Vector3d(c.x() + side * (0.5 * cell_m - 0.75) + jitter(rng), c.y() + (m - 2) * 1.2 + jitter(rng), 1.2);
      d.yaw_rad = side > 0 ? 0.0 : kPi;
      s.drones.push_back(d);
    }
  }
  for (int g = 0; g < groups; ++g) {
    const int partner = (g ^ 1) < groups ? (g ^ 1) : g;  // a lone last cell keeps its own drones
    ScenarioFormation f;
    f.config.name = "ring" + std::to_string(g + 1);
    f.config.target = "walker" + std::to_string(g + 1);
    f.config.even_spacing = true;
    f.config.radius_m = 1.5;
    f.config.height_m = 1.2;
    f.config.frame = FormationFrame::World;  // a ring turning with a circling walker orbits for ever
    for (int m = 0; m < 5; ++m) f.config.drones.push_back(s.drones[5 * partner + m].name);
    const Eigen::Vector2d c = centre(g);
    f.target.person = true;
    f.trajectory = std::make_shared<CircleTrajectory>(Eigen::Vector3d(c.x(), c.y(), 1.2), 1.0, 0.4, g % 2 == 1,
                                                      2.0 * kPi * std::uniform_real_distribution<double>(0, 1)(rng));
    s.formations.push_back(f);
  }
  return s;
}

}  // namespace pf_tracker
