// Cost of the safety filter per control step, next to the potential field's own cost, measured in the
// same run on the same scenes: one drone among 8 obstacles (map and people) and 9 other drones
// (10 drones in all), each scene a random draw around the drone, as ControllerCore calls them:
// hazardsFrom() + SafetyFilter::filter() (the rows, the QP, the relaxation when infeasible) against
// PotentialField::track(). Goal: filter p99 <= 20 us. Prints p50/p99/max and the ratios.
#include "pf_tracker/core/control/controller_core.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

using namespace pf_tracker;
using Clock = std::chrono::steady_clock;

namespace {

struct Scene {
  DroneState drone;
  TargetState target;
  std::vector<ObstacleSample> obstacles;
  Eigen::Vector3d v_des;
};

Scene draw(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Scene s;
  s.drone.position_W = Eigen::Vector3d(g(rng), g(rng), 1.0 + 0.2 * g(rng));
  s.drone.velocity_W = Eigen::Vector3d(0.7 * g(rng), 0.7 * g(rng), 0.05 * g(rng));
  s.target.position_W = s.drone.position_W + Eigen::Vector3d(3 * g(rng), 3 * g(rng), 0.0);
  s.target.velocity_W = Eigen::Vector3d(g(rng), g(rng), 0.0);
  for (int i = 0; i < 8 + 9; ++i) {
    ObstacleSample o;
    const double angle = 2 * M_PI * u(rng);
    const Eigen::Vector3d n(std::cos(angle), std::sin(angle), 0.1 * g(rng));
    o.normal_W = n.normalized();
    // Flying: outside the margins (0.5 m map/people, ellipsoid + 0.2 m drones), up to the 3.5 m range.
    o.clearance_m = (i < 8 ? 0.55 : 0.25) + 3.0 * u(rng);
    o.nearest_point_W = s.drone.position_W - o.clearance_m * o.normal_W;
    if (i < 8) {
      o.id = "obstacle" + std::to_string(i);
      o.kind = i < 5 ? ObstacleKind::Static : ObstacleKind::Body;
      if (o.kind == ObstacleKind::Body) o.velocity_W = Eigen::Vector3d(0.7 * g(rng), 0.7 * g(rng), 0.0);
    } else {
      o.id = "body:drone" + std::to_string(i - 6);
      o.kind = ObstacleKind::Drone;
      o.center_W = s.drone.position_W - (o.clearance_m + 0.6) * o.normal_W;
      o.velocity_W = Eigen::Vector3d(0.7 * g(rng), 0.7 * g(rng), 0.0);
    }
    s.obstacles.push_back(o);
  }
  s.v_des = Eigen::Vector3d(1.2 * g(rng), 1.2 * g(rng), 0.2 * g(rng));
  return s;
}

struct Stats {
  double p50, p99, max;
};

Stats stats(std::vector<double> us) {
  std::sort(us.begin(), us.end());
  return {us[us.size() / 2], us[static_cast<std::size_t>(0.99 * (us.size() - 1))], us.back()};
}

}  // namespace

int main() {
  ControllerConfig config;
  config.name = "drone1";
  const PotentialField field(config.field);
  const SafetyFilter filter(effectiveSafetyConfig(config));
  std::mt19937 rng(2026);
  const int kScenes = 20000;
  std::vector<Scene> scenes;
  scenes.reserve(kScenes);
  for (int i = 0; i < kScenes; ++i) scenes.push_back(draw(rng));

  std::vector<double> field_us, filter_us, infeasible_us, feasible_us;
  field_us.reserve(kScenes);
  filter_us.reserve(kScenes);
  int infeasible = 0, active = 0;
  double sink = 0.0;  // keeps the optimiser from dropping the calls
  for (int pass = 0; pass < 2; ++pass) {  // pass 0 warms the caches up; pass 1 is measured
    field_us.clear();
    filter_us.clear();
    infeasible_us.clear();
    feasible_us.clear();
    infeasible = active = 0;
    for (const Scene& s : scenes) {
      const auto t0 = Clock::now();
      const FieldOutput f = field.track(s.drone, s.target, s.obstacles);
      const auto t1 = Clock::now();
      const SafetyDecision d = filter.filter(s.drone.position_W, s.drone.velocity_W, s.v_des,
                                             hazardsFrom(s.obstacles, 0.01, config.name, config.safety.peer_priority_bias));
      const auto t2 = Clock::now();
      sink += f.v_command_W.x() + d.v_safe_W.x();
      infeasible += d.status == SafetyStatus::Infeasible ? 1 : 0;
      active += d.status == SafetyStatus::Active ? 1 : 0;
      field_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      filter_us.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
      (d.status == SafetyStatus::Infeasible ? infeasible_us : feasible_us).push_back(filter_us.back());
    }
  }
  const Stats fs = stats(field_us), ss = stats(filter_us);
  std::printf("scenes: %d (8 obstacles: 5 map, 3 people; 9 other drones), %d active, %d infeasible\n", kScenes, active,
              infeasible);
  std::printf("potential field (baseline): p50 %.2f us  p99 %.2f us  max %.1f us\n", fs.p50, fs.p99, fs.max);
  std::printf("safety filter:              p50 %.2f us  p99 %.2f us  max %.1f us  (goal p99 <= 20 us: %s)\n", ss.p50,
              ss.p99, ss.max, ss.p99 <= 20.0 ? "met" : "NOT met");
  const Stats feas = stats(feasible_us);
  std::printf("  of which feasible (%zu):   p50 %.2f us  p99 %.2f us\n", feasible_us.size(), feas.p50, feas.p99);
  if (!infeasible_us.empty()) {
    const Stats is = stats(infeasible_us);
    std::printf("  of which infeasible (%zu, relaxation by Farkas cuts): p50 %.2f us  p99 %.2f us\n", infeasible_us.size(),
                is.p50, is.p99);
  }
  std::printf("ratio filter / field:       p50 %.2f  p99 %.2f\n", ss.p50 / fs.p50, ss.p99 / fs.p99);
  std::printf("(checksum %.3f)\n", sink);
  return 0;
}
