// Runs one core-only safety scenario (scenario_sim.hpp) and writes its result as JSON.
//   pf_scenarios --list                      names of the suite, one a line
//   pf_scenarios --run NAME [--out FILE]     run it; JSON to FILE (default stdout)
//   pf_scenarios --run NAME --baseline ...   the same without the safety filter and the navigation function
//   pf_scenarios --describe NAME             the scenario itself as JSON (drones, boxes, cylinders, bodies,
//                                            geofence, margins): scripts/full_stack_scenario.py flies it
//                                            on the full stack from this one definition
// scripts/run_scenarios.py drives it for `make scenarios`.
#include "pf_tracker/core/sim/scenario_sim.hpp"

#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

using namespace pf_tracker;

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o.precision(6);
  o << v;
  return o.str();
}

std::string json(const Scenario& s, const ScenarioResult& r, double wall_s) {
  std::ostringstream o;
  o << "{\"name\": \"" << r.name << "\", \"description\": \"" << s.description << "\", \"layer\": \"core\""
    << ", \"drones\": " << s.drones.size() << ", \"feasible\": " << (r.feasible ? "true" : "false")
    << ", \"expect_reached\": " << (r.expect_reached ? "true" : "false")
    << ", \"min_static_clearance_m\": " << num(r.min_static_clearance_m)
    << ", \"min_body_clearance_m\": " << num(r.min_body_clearance_m)
    << ", \"min_peer_ellipsoid_m\": " << num(r.min_peer_ellipsoid_m)
    << ", \"min_peer_center_m\": " << num(r.min_peer_center_m) << ", \"contact\": " << (r.contact ? "true" : "false")
    << ", \"margin_kept\": " << (r.margin_kept ? "true" : "false") << ", \"reached\": " << (r.reached ? "true" : "false")
    << ", \"reach_time_s\": " << (r.reached ? num(r.reach_time_s) : "null")
    << ", \"duration_s\": " << num(s.duration_s) << ", \"infeasible_steps\": " << r.infeasible_steps
    << ", \"own_hover_steps\": " << r.own_hover_steps << ", \"first_infeasible\": \"" << r.first_infeasible << "\"" << ", \"wall_time_s\": " << num(wall_s);
  // paths, every 5th control step, for the plot
  o << ", \"boxes\": [";
  for (std::size_t b = 0; b < s.boxes.size(); ++b) {
    o << (b ? ", " : "") << "[" << s.boxes[b].min_W.x() << ", " << s.boxes[b].min_W.y() << ", " << s.boxes[b].max_W.x()
      << ", " << s.boxes[b].max_W.y() << "]";
  }
  o << "], \"poles\": [";
  bool first = true;
  for (const ScenarioCylinder& c : s.cylinders) {
    if (c.body) continue;
    o << (first ? "" : ", ") << "[" << c.center_W.x() << ", " << c.center_W.y() << ", " << c.radius_m << "]";
    first = false;
  }
  o << "], \"paths\": [";
  auto path = [&](const auto& pts) {
    o << "[";
    for (std::size_t k = 0; k < pts.size(); k += 5) o << (k ? ", " : "") << "[" << num(pts[k].x()) << ", " << num(pts[k].y()) << "]";
    o << "]";
  };
  for (std::size_t i = 0; i < r.paths.size(); ++i) {
    if (i) o << ", ";
    path(r.paths[i]);
  }
  o << "], \"body_paths\": [";
  for (std::size_t i = 0; i < r.body_paths.size(); ++i) {
    if (i) o << ", ";
    path(r.body_paths[i]);
  }
  o << "]}";
  return o.str();
}

std::string vec(const Eigen::Vector2d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + "]"; }
std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

/// The definition, not a result: the full-stack runner builds its fleet, map and check from it, so the
/// two layers fly the same scenario.
std::string describe(const Scenario& s) {
  const SafetyConfig sc = effectiveSafetyConfig(s.controller);
  std::ostringstream o;
  o << "{\"name\": \"" << s.name << "\", \"description\": \"" << s.description << "\""
    << ", \"feasible\": " << (s.feasible ? "true" : "false")
    << ", \"expect_reached\": " << (s.expect_reached ? "true" : "false") << ", \"duration_s\": " << num(s.duration_s)
    << ", \"reach_band_m\": " << num(s.reach_band_m) << ", \"hull_radius_m\": " << num(s.hull_radius_m)
    << ", \"standoff_m\": " << num(s.controller.field.standoff_radius_m)
    << ", \"tracking_altitude_m\": " << num(s.controller.field.tracking_altitude_m)
    << ", \"geofence_min\": " << vec(s.controller.geofence.min_W) << ", \"geofence_max\": " << vec(s.controller.geofence.max_W)
    << ", \"static_margin_m\": " << num(sc.static_margin_m) << ", \"body_margin_m\": " << num(sc.body_margin_m)
    << ", \"peer_margin_m\": " << num(sc.peer_margin_m) << ", \"peer_horizontal_m\": " << num(sc.peer_horizontal_m)
    << ", \"peer_vertical_m\": " << num(sc.peer_vertical_m) << ", \"command_latency_s\": " << num(s.command_latency_s);
  o << ", \"drones\": [";
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const ScenarioDrone& d = s.drones[i];
    o << (i ? ", " : "") << "{\"name\": \"" << d.name << "\", \"start\": " << vec(d.start_W) << ", \"yaw_rad\": " << num(d.yaw_rad)
      << ", \"target\": " << vec(d.target.position_W) << ", \"target_velocity\": " << vec(d.target.velocity_W)
      << ", \"target_person\": " << (d.target.person ? "true" : "false") << ", \"target_radius_m\": " << num(d.target.radius_m) << "}";
  }
  o << "], \"boxes\": [";
  for (std::size_t b = 0; b < s.boxes.size(); ++b) {
    o << (b ? ", " : "") << "{\"id\": \"" << s.boxes[b].id << "\", \"min\": " << vec(s.boxes[b].min_W) << ", \"max\": " << vec(s.boxes[b].max_W) << "}";
  }
  o << "], \"cylinders\": [";
  for (std::size_t c = 0; c < s.cylinders.size(); ++c) {
    const ScenarioCylinder& y = s.cylinders[c];
    o << (c ? ", " : "") << "{\"id\": \"" << y.id << "\", \"center\": " << vec(y.center_W) << ", \"radius_m\": " << num(y.radius_m)
      << ", \"velocity\": " << vec(y.velocity_W) << ", \"start_s\": " << num(y.start_s) << ", \"stop_s\": " << num(y.stop_s)
      << ", \"body\": " << (y.body ? "true" : "false") << "}";
  }
  o << "]}";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::string run, out, desc;
  bool list = false, baseline = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--list")) list = true;
    else if (!std::strcmp(argv[i], "--run") && i + 1 < argc) run = argv[++i];
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--baseline")) baseline = true;
    else if (!std::strcmp(argv[i], "--describe") && i + 1 < argc) desc = argv[++i];
    else {
      std::cerr << "usage: pf_scenarios --list | --describe NAME | --run NAME [--baseline] [--out FILE]\n";
      return 2;
    }
  }
  const std::vector<Scenario> suite = scenarioSuite();
  if (list) {
    for (const Scenario& s : suite) std::cout << s.name << "\n";
    return 0;
  }
  if (!desc.empty()) {
    for (const Scenario& s : suite) {
      if (s.name != desc) continue;
      std::cout << describe(s) << "\n";
      return 0;
    }
    std::cerr << "pf_scenarios: no scenario '" << desc << "' (--list shows them)\n";
    return 2;
  }
  for (Scenario s : suite) {
    if (s.name != run) continue;
    if (baseline) {  // the controller without this layer: no filter (the old geofence limiter), no navigation
      s.controller.safety.enabled = false;
      s.navigation = false;
    }
    const auto t0 = std::clock();
    const ScenarioResult r = runScenario(s);
    const double wall = double(std::clock() - t0) / CLOCKS_PER_SEC;
    const std::string text = json(s, r, wall);
    if (out.empty()) {
      std::cout << text << "\n";
    } else {
      std::ofstream f(out);
      f << text << "\n";
      if (!f) {
        std::cerr << "pf_scenarios: cannot write " << out << "\n";
        return 1;
      }
    }
    return 0;
  }
  std::cerr << "pf_scenarios: no scenario '" << run << "' (--list shows them)\n";
  return 2;
}
