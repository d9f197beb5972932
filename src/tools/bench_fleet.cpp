// The fleet at scale, in the core (no ROS): 10, 50 and 100 drones swap across a large room into
// formations of five around walking targets and follow them (fleetScaleScenario: the same
// ControllerCore, safety filter and Formation slot assignment as the nodelets). Prints, per fleet size,
// the smallest drone separation over every control step (ground truth), the steps below the separation
// bound, the slot error, and the controller's cost per drone per control step, with its ratio against
// the 5-drone fleet measured first in the same run (the baseline) and the share of one core that 100
// drones at 100 Hz would take at that cost (goal <= 25 %). Writes report/fleet_scale.json when run from
// the package root with --report DIR.
#include "pf_tracker/core/fleet/slot_assignment.hpp"
#include "pf_tracker/core/sim/scenario_sim.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

using namespace pf_tracker;

namespace {
struct Row {
  int n = 0;
  double min_separation_m = 0.0, min_ellipsoid_m = 0.0, min_body_m = 0.0;
  long steps = 0, steps_below = 0;
  double slot_rms_m = 0.0, slot_max_m = 0.0;
  double us_per_drone_step = 0.0;
  int infeasible = 0;
  double wall_s = 0.0;
  // per drone: the time after which it stays within 1 m of its slot (the swap done) [s]
  double settle_median_s = 0.0, settle_p90_s = 0.0, settle_max_s = 0.0;
  int never_settled = 0;  // still > 1 m from its slot at the last step
};

Row run(int n, double separation_bound_m) {
  const Scenario s = fleetScaleScenario(n);
  const auto t0 = std::chrono::steady_clock::now();
  const ScenarioResult r = runScenario(s);
  Row row;
  row.n = n;
  row.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  row.min_separation_m = *std::min_element(r.min_peer_center_per_step_m.begin(), r.min_peer_center_per_step_m.end());
  row.steps = static_cast<long>(r.min_peer_center_per_step_m.size());
  for (double d : r.min_peer_center_per_step_m) row.steps_below += d < separation_bound_m ? 1 : 0;
  row.min_ellipsoid_m = r.min_peer_ellipsoid_m;
  row.min_body_m = r.min_body_clearance_m;
  row.slot_rms_m = r.slot_error_rms_m;
  row.slot_max_m = r.slot_error_max_m;
  row.us_per_drone_step = 1e6 * r.controller_cpu_s / static_cast<double>(std::max(1L, r.controller_steps));
  row.infeasible = r.infeasible_steps;
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < s.drones.size(); ++i) index[s.drones[i].name] = i;
  std::vector<double> settle;
  for (std::size_t f = 0; f < r.slot_paths.size(); ++f) {
    std::map<std::string, double> last_out;
    for (std::size_t k = 0; k < r.slot_paths[f].size(); ++k) {
      for (const auto& m : r.slot_paths[f][k]) {
        last_out.emplace(m.first, 0.0);
        if ((r.paths[index[m.first]][k] - m.second).norm() > 1.0) last_out[m.first] = k / s.control_rate_hz;
      }
    }
    for (const auto& kv : last_out) {
      settle.push_back(kv.second);
      if (kv.second >= s.duration_s - 2.0 / s.control_rate_hz) ++row.never_settled;
    }
  }
  std::sort(settle.begin(), settle.end());
  if (!settle.empty()) {
    row.settle_median_s = settle[settle.size() / 2];
    row.settle_p90_s = settle[settle.size() * 9 / 10];
    row.settle_max_s = settle.back();
  }
  return row;
}
}  // namespace

int main(int argc, char** argv) {
  std::string report_dir;
  std::vector<int> sizes = {10, 50, 100};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--report") && i + 1 < argc) report_dir = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) sizes = {10, 50};
  }
  const SafetyConfig safety = effectiveSafetyConfig(fleetScaleScenario(5).controller);
  const double bound = safety.peer_horizontal_m + safety.peer_margin_m;
  std::printf("fleet scale: drones swap into formations of 5 and follow walking targets, 45 s each, 50 Hz control\n");
  std::printf("separation bound (peer_horizontal_m + peer_margin_m) %.2f m; baseline: the 5-drone fleet\n", bound);
  const Row base = run(5, bound);
  std::vector<Row> rows = {base};
  for (int n : sizes) {
    std::printf("  running %d drones ...\n", n);
    std::fflush(stdout);
    rows.push_back(run(n, bound));
  }
  // the one-off cost of a re-assignment (Hungarian) at 100 drones
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  std::vector<Eigen::Vector3d> a, b;
  for (int i = 0; i < 100; ++i) {
    a.emplace_back(u(rng), u(rng), 1.2);
    b.emplace_back(u(rng), u(rng), 1.2);
  }
  const auto h0 = std::chrono::steady_clock::now();
  const int reps = 20;
  for (int k = 0; k < reps; ++k) (void)assignSlotsMinSquaredTravel(a, b);
  const double hungarian_ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - h0).count() / reps;

  std::printf("\n| drones | control steps | min separation [m] | steps < %.2f m | min ellipsoid [m] | min to a person [m] | "
              "infeasible steps | slot RMS / max [m] | within 1 m of its slot for good after: median / 90 %% / slowest [s] | "
              "not there at the end | us per drone step | ratio to 5 drones | 100 drones @ 100 Hz [%% core] | run [s] |\n",
              bound);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    std::printf("| %d | %ld | %.3f | %ld | %.3f | %.3f | %d | %.3f / %.3f | %.1f / %.1f / %.1f | %d | %.2f | %.2f | %.1f | %.1f |\n",
                r.n, r.steps, r.min_separation_m, r.steps_below, r.min_ellipsoid_m, r.min_body_m, r.infeasible,
                r.slot_rms_m, r.slot_max_m, r.settle_median_s, r.settle_p90_s, r.settle_max_s, r.never_settled,
                r.us_per_drone_step, r.us_per_drone_step / base.us_per_drone_step,
                100.0 * 100.0 * 100.0 * r.us_per_drone_step * 1e-6, r.wall_s);
  }
  std::printf("slot re-assignment (Hungarian, 100 drones x 100 slots): %.2f ms once per join/leave\n", hungarian_ms);
  if (!report_dir.empty()) {
    std::ofstream f(report_dir + "/fleet_scale.json");
    f << "{\n  \"separation_bound_m\": " << bound << ",\n  \"hungarian_100_ms\": " << hungarian_ms << ",\n  \"rows\": [\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      f << "    {\"drones\": " << r.n << ", \"steps\": " << r.steps << ", \"min_separation_m\": " << r.min_separation_m
        << ", \"steps_below_bound\": " << r.steps_below << ", \"min_ellipsoid_m\": " << r.min_ellipsoid_m
        << ", \"min_body_clearance_m\": " << r.min_body_m << ", \"infeasible_steps\": " << r.infeasible
        << ", \"slot_error_rms_m\": " << r.slot_rms_m << ", \"slot_error_max_m\": " << r.slot_max_m
        << ", \"us_per_drone_step\": " << r.us_per_drone_step << "}" << (i + 1 < rows.size() ? "," : "") << "\n";
    }
    f << "  ]\n}\n";
  }
  long violations = 0;
  for (const Row& r : rows) violations += r.steps_below;
  return violations == 0 ? 0 : 1;
}
