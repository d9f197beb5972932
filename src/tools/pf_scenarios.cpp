// Runs one core-only safety scenario (scenario_sim.hpp) and writes its result as JSON.
//   pf_scenarios --list                      names of the suite, one a line
//   pf_scenarios --run NAME [--out FILE]     run it; JSON to FILE (default stdout)
//   pf_scenarios --run NAME --baseline ...   the same without the safety filter and the navigation function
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

}  // namespace

int main(int argc, char** argv) {
  std::string run, out;
  bool list = false, baseline = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--list")) list = true;
    else if (!std::strcmp(argv[i], "--run") && i + 1 < argc) run = argv[++i];
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--baseline")) baseline = true;
    else {
      std::cerr << "usage: pf_scenarios --list | --run NAME [--baseline] [--out FILE]\n";
      return 2;
    }
  }
  const std::vector<Scenario> suite = scenarioSuite();
  if (list) {
    for (const Scenario& s : suite) std::cout << s.name << "\n";
    return 0;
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
