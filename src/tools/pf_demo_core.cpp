// pf_demo_core: the core-only closed loop (identified AR.Drone dynamics + potential field + command
// mapping, 100 ms command latency, 40 Hz control) on the paper's experiments 1 and 2, for both
// command mappings. Prints settling time, overshoot, closest approach and obstacle clearance.
// No ROS master needed. Usage: pf_demo_core [--csv DIR]   (DIR: one trajectory CSV per run)
#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

namespace {

void writeCsv(const std::string& path, const pf_tracker::ClosedLoopResult& r) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << "t_s,x_m,y_m,z_m,vx_mps,vy_mps,yaw_rad,target_distance_m,min_clearance_m,linear_x,linear_y,linear_z,angular_z\n";
  for (const auto& s : r.samples) {
    out << s.t_s << ',' << s.position_W.x() << ',' << s.position_W.y() << ',' << s.position_W.z() << ','
        << s.velocity_W.x() << ',' << s.velocity_W.y() << ',' << s.yaw_rad << ',' << s.target_distance_m << ','
        << s.min_clearance_m << ',' << s.command.linear_x << ',' << s.command.linear_y << ','
        << s.command.linear_z << ',' << s.command.angular_z << '\n';
  }
}

std::string fmt(double v, const char* f = "%.2f") {
  char buf[32];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace pf_tracker;
  std::string csv_dir;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--csv") == 0 && i + 1 < argc) {
      csv_dir = argv[++i];
    } else {
      std::cerr << "usage: pf_demo_core [--csv DIR]\n";
      return 2;
    }
  }
  try {
    std::printf("pf_tracker core-only closed loop (no ROS): identified AR.Drone 2.0 dynamics, 100 ms command\n"
                "latency, 40 Hz control. Clearance = drone hull (0.3 m radius) to obstacle surface; 'centre'\n"
                "adds the hull radius. Paper: ~5 s to settle from 4.2 m, closest approach 0.75 m, 1 m from the obstacle.\n\n");
    std::printf("%-6s %-4s %-9s %-10s %-11s %-10s %-12s %-12s %-7s\n", "map", "exp", "settle_s", "overshoot_m",
                "closest_m", "final_m", "clearance_m", "centre_m", "margin");
    bool all_ok = true;
    for (MappingKind kind : {MappingKind::Paper, MappingKind::Model}) {
      for (int e = 1; e <= 2; ++e) {
        const ClosedLoopConfig config = e == 1 ? experiment1(kind) : experiment2(kind);
        const ClosedLoopResult r = runClosedLoop(config);
        const bool has_obstacle = !config.obstacles.empty();
        std::printf("%-6s %-4d %-9s %-11s %-11s %-10s %-12s %-12s %-7s\n", toString(kind), e,
                    r.reached ? fmt(r.settling_time_s).c_str() : "never", fmt(r.overshoot_m, "%.3f").c_str(),
                    fmt(r.closest_approach_m, "%.3f").c_str(), fmt(r.final_error_m, "%.3f").c_str(),
                    has_obstacle ? fmt(r.min_clearance_m, "%.3f").c_str() : "-",
                    has_obstacle ? fmt(r.min_center_distance_m, "%.3f").c_str() : "-",
                    r.entered_safety_margin ? "ENTERED" : "kept");
        all_ok = all_ok && r.reached && !r.entered_safety_margin;
        if (!csv_dir.empty()) {
          writeCsv(csv_dir + "/exp" + std::to_string(e) + "_" + toString(kind) + ".csv", r);
        }
      }
    }
    std::printf("\n%s\n", all_ok ? "all runs reached the goal without entering the safety margin"
                                 : "SOME RUN FAILED (see table)");
    return all_ok ? 0 : 1;
  } catch (const std::exception& ex) {
    std::cerr << "pf_demo_core: " << ex.what() << "\n";
    return 1;
  }
}
