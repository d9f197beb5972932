// Benchmark of the obstacle map on the real geb079 octomap (../shared/data/geb079.bt), one run:
//   nearest-obstacle query at random free points: ours vs FCL's OcTree distance (p50, p99, ratio);
//   full build of our distance field vs DynamicEDT3D on the same map and bounding box;
//   adding a 0.4 m box (as a primitive, and as voxels into the distance field).
// Usage: bench_obstacle_map [map.bt]   (default: the shared geb079.bt, relative to the source tree)
#include "pf_tracker/core/map/obstacle_map.hpp"

#include <dynamicEDT3D/dynamicEDTOctomap.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

using Clock = std::chrono::steady_clock;
using pf_tracker::ObstacleInfo;
using pf_tracker::ObstacleMap;
using pf_tracker::Shape;

namespace {

double us(Clock::duration d) { return std::chrono::duration<double, std::micro>(d).count(); }

// CPU time of the whole process (all threads) [ms]: the build's work, whatever the machine's load.
double cpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

volatile double g_sink = 0.0;  // keeps results alive

}  // namespace

int main(int argc, char** argv) {
  const std::string file = argc > 1 ? argv[1] : std::string(PF_SOURCE_DIR "/../shared/data/geb079.bt");
  if (!std::ifstream(file).good()) {
    std::printf("bench_obstacle_map: SKIPPED, map %s absent\n", file.c_str());
    return 0;
  }
  const auto tree = pf_tracker::readOctomapFile(file);
  const double res = tree->getResolution();
  pf_tracker::MapQueryConfig cfg;  // max_range_m = grid padding
  std::printf("map %s: resolution %.3f m, %zu nodes, max_range (padding) %.1f m\n", file.c_str(), res, tree->size(),
              cfg.max_range_m);

  // ---- build: ours vs DynamicEDT3D, same map, same box (map bbox + padding), same max distance ----
  std::vector<double> build_ours, build_ours_cpu;
  ObstacleMap map(cfg);
  for (int i = 0; i < 3; ++i) {
    ObstacleMap m(cfg);
    const double c0 = cpuMs();
    const auto t0 = Clock::now();
    m.addOctree(tree, "geb079", Eigen::Isometry3d::Identity());
    build_ours.push_back(us(Clock::now() - t0) / 1e3);
    build_ours_cpu.push_back(cpuMs() - c0);
    if (i == 0) map = std::move(m);
  }
  const auto& field = map.layers().front().field;
  const Eigen::Vector3d lo = field.origin();
  const Eigen::Vector3d hi = lo + field.size().cast<double>() * res;
  double edt_ms = 0.0, edt_cpu_ms = 0.0;
  std::unique_ptr<DynamicEDTOctomap> edt;
  {
    const double c0 = cpuMs();
    const auto t0 = Clock::now();
    edt = std::make_unique<DynamicEDTOctomap>(static_cast<float>(cfg.max_range_m), tree.get(),
                                              octomap::point3d(lo.x(), lo.y(), lo.z()),
                                              octomap::point3d(hi.x(), hi.y(), hi.z()), false);
    edt->update();
    edt_ms = us(Clock::now() - t0) / 1e3;
    edt_cpu_ms = cpuMs() - c0;
  }
  std::printf("grid %d x %d x %d = %.1f M cells, %zu occupied voxels\n", field.size().x(), field.size().y(),
              field.size().z(), field.cellCount() / 1e6, field.occupiedCount());

  // ---- random free points (known-free octree cells, at least 0.1 m from any voxel) ----
  double x0, y0, z0, x1, y1, z1;
  tree->getMetricMin(x0, y0, z0);
  tree->getMetricMax(x1, y1, z1);
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(z0, z1);
  std::vector<Eigen::Vector3d> points;
  while (points.size() < 2000) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    const auto* n = tree->search(p.x(), p.y(), p.z());
    ObstacleInfo o;
    if (!n || tree->isNodeOccupied(n) || !map.nearestVoxel(p, &o) || o.clearance_m < 0.1) continue;
    points.push_back(p);
  }

  // ---- queries ----
  const Shape hull = Shape::sphere(0.3);
  const double influence = 1.5;
  std::vector<double> t_nearest, t_query, t_fcl, t_edt, n_obstacles;
  for (const auto& p : points) {  // warm-up
    ObstacleInfo o;
    map.nearestVoxel(p, &o);
    g_sink = g_sink + o.clearance_m;
  }
  for (const auto& p : points) {
    ObstacleInfo o;
    const auto t0 = Clock::now();
    map.nearestVoxel(p, &o);
    t_nearest.push_back(us(Clock::now() - t0));
    g_sink = g_sink + o.clearance_m;
  }
  for (const auto& p : points) {
    const Eigen::Isometry3d T{Eigen::Translation3d(p)};
    const auto t0 = Clock::now();
    const auto q = map.query(T, hull, influence);
    t_query.push_back(us(Clock::now() - t0));
    n_obstacles.push_back(static_cast<double>(q.size()));
  }
  // Along a flight path (a random walk in 1 cm steps, like a drone's odom at 100 Hz): warm caches.
  std::vector<double> t_path;
  {
    std::normal_distribution<double> step(0.0, 0.01);
    Eigen::Vector3d p = points[0];
    for (int i = 0; i < 5000; ++i) {
      const Eigen::Vector3d next = p + Eigen::Vector3d(step(rng), step(rng), step(rng));
      ObstacleInfo o;
      if (map.nearestVoxel(next, &o) && o.clearance_m > 0.1) p = next;
      const Eigen::Isometry3d T{Eigen::Translation3d(p)};
      const auto t0 = Clock::now();
      const auto q = map.query(T, hull, influence);
      t_path.push_back(us(Clock::now() - t0));
      g_sink = g_sink + static_cast<double>(q.size());
    }
  }
  for (const auto& p : points) {
    float d = 0.0f;
    octomap::point3d closest;
    const auto t0 = Clock::now();
    edt->getDistanceAndClosestObstacle(octomap::point3d(p.x(), p.y(), p.z()), d, closest);
    t_edt.push_back(us(Clock::now() - t0));
    g_sink = g_sink + d;
  }
  fcl::CollisionObjectd fcl_map(std::make_shared<fcl::OcTreed>(tree), Eigen::Isometry3d::Identity());
  auto ball_geom = std::make_shared<fcl::Sphered>(hull.size.x());
  double worst_err = 0.0;
  const std::size_t n_fcl = std::min<std::size_t>(points.size(), 500);
  for (std::size_t i = 0; i < n_fcl; ++i) {
    fcl::CollisionObjectd ball(ball_geom, Eigen::Isometry3d(Eigen::Translation3d(points[i])));
    fcl::DistanceRequestd req;
    fcl::DistanceResultd result;
    const auto t0 = Clock::now();
    fcl::distance(&fcl_map, &ball, req, result);
    t_fcl.push_back(us(Clock::now() - t0));
    ObstacleInfo o;
    map.nearestVoxel(points[i], &o);
    if (result.min_distance > 0.0) worst_err = std::max(worst_err, std::abs(o.clearance_m - hull.size.x() - result.min_distance));
  }

  // ---- adding a 0.4 m box ----
  std::vector<double> t_add_prim, t_add_voxels;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d c = points[static_cast<std::size_t>(i)];
    pf_tracker::PrimitiveObstacle box{"box" + std::to_string(i), Shape::box(0.4, 0.4, 0.4),
                                      Eigen::Isometry3d(Eigen::Translation3d(c)), Eigen::Vector3d::Zero()};
    const auto t0 = Clock::now();
    map.addPrimitive(box);
    t_add_prim.push_back(us(Clock::now() - t0));
  }
  for (int i = 0; i < 200; ++i) map.removePrimitive("box" + std::to_string(i));
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d c = points[static_cast<std::size_t>(1000 + i)];
    std::vector<Eigen::Vector3d> cloud;
    for (double dx = -0.2 + 0.5 * res; dx < 0.2; dx += res)
      for (double dy = -0.2 + 0.5 * res; dy < 0.2; dy += res)
        for (double dz = -0.2 + 0.5 * res; dz < 0.2; dz += res) cloud.push_back(c + Eigen::Vector3d(dx, dy, dz));
    const auto t0 = Clock::now();
    map.insertPointCloud(cloud);
    t_add_voxels.push_back(us(Clock::now() - t0));
  }

  const double ours50 = percentile(t_nearest, 0.5), ours99 = percentile(t_nearest, 0.99);
  const double q50 = percentile(t_query, 0.5), q99 = percentile(t_query, 0.99);
  const double fcl50 = percentile(t_fcl, 0.5), fcl99 = percentile(t_fcl, 0.99);
  std::printf("\nnearest-obstacle query at %zu random free points (FCL: first %zu), microseconds:\n", points.size(),
              n_fcl);
  std::printf("  %-44s p50 %9.3f  p99 %9.3f\n", "ours: nearest voxel (distance field)", ours50, ours99);
  std::printf("  %-44s p50 %9.3f  p99 %9.3f  (mean %.2f obstacles)\n", "ours: full query, distinct obstacles, R=1.5", q50,
              q99, [&] {
                double s = 0;
                for (double n : n_obstacles) s += n;
                return s / n_obstacles.size();
              }());
  std::printf("  %-44s p50 %9.3f  p99 %9.3f\n", "ours: full query along a flight path (warm)", percentile(t_path, 0.5),
              percentile(t_path, 0.99));
  std::printf("  %-44s p50 %9.3f  p99 %9.3f\n", "DynamicEDT3D getDistanceAndClosestObstacle", percentile(t_edt, 0.5),
              percentile(t_edt, 0.99));
  std::printf("  %-44s p50 %9.3f  p99 %9.3f\n", "FCL OcTree distance (sphere 0.3 m)", fcl50, fcl99);
  std::printf("  ratio FCL/ours p50: nearest %.0fx, full query %.0fx   (goal >= 100x)\n", fcl50 / ours50, fcl50 / q50);
  std::printf("  ratio FCL/ours p99: nearest %.0fx, full query %.0fx\n", fcl99 / ours99, fcl99 / q99);
  std::printf("  p99 goal <= 5 us: nearest %s, full query %s\n", ours99 <= 5.0 ? "met" : "NOT met",
              q99 <= 5.0 ? "met" : "NOT met");
  std::printf("  worst |ours - FCL| distance: %.4f m (half voxel %.3f m)\n", worst_err, 0.5 * res);
  std::printf("\nbuild (from the in-memory octree), milliseconds:\n");
  std::printf("  ours (exact EDT + nearest-voxel index + components, up to 2 threads): wall min %.1f median %.1f,"
              " cpu %.1f   (goal <= 300 ms)\n",
              *std::min_element(build_ours.begin(), build_ours.end()), percentile(build_ours, 0.5),
              percentile(build_ours_cpu, 0.5));
  std::printf("  DynamicEDT3D (construct + update, same box, maxdist %.1f m, 1 thread): wall %.1f, cpu %.1f\n",
              cfg.max_range_m, edt_ms, edt_cpu_ms);
  std::printf("  ratio DynamicEDT3D/ours: wall %.1fx, cpu %.1fx\n", edt_ms / percentile(build_ours, 0.5),
              edt_cpu_ms / percentile(build_ours_cpu, 0.5));
  std::printf("\nadd a 0.4 m box, microseconds:\n");
  std::printf("  as a primitive (exact, O(1)):            p50 %8.2f  p99 %8.2f   (goal <= 500 us)\n",
              percentile(t_add_prim, 0.5), percentile(t_add_prim, 0.99));
  std::printf("  as 125 voxels into the distance field:   p50 %8.2f  max %8.2f   (incremental wavefront)\n",
              percentile(t_add_voxels, 0.5), *std::max_element(t_add_voxels.begin(), t_add_voxels.end()));
  double load[3] = {0, 0, 0};
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = -1;
    std::fclose(f);
  }
  std::printf("\nmachine load average during the run: %.2f (on %u cores): wall times scale with it\n", load[0],
              std::thread::hardware_concurrency());
  return g_sink > -1.0 ? 0 : 1;
}
