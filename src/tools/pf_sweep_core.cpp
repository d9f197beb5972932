// pf_sweep_core: the core closed loop (DroneDynamics + PotentialField + CommandMapper, no ROS) flown
// on a plant that is not the model, one run per input line. Driven by scripts/sweep.py (make sweep).
//
//   pf_sweep_core SCENARIO_DIR < runs.txt > records.jsonl
//
// Input line: id exp mapping drag_scale gain_scale tilt_s latency_s jitter_s trim_deg gust_mps2 seed
//   exp 1..4 (config/scenarios/exp<exp>_*.yaml, the model copy of the scene: drone drone_m),
//   exp 5 = the ring-drift run: experiment 1's scene for 36 s, drift measured over the last 30 s,
//   mapping model|model_fixed|paper|paper_trim: model = identification flight before TRACK,
//   identification, trim estimate, ring restoring, latency-aware heading and the tilt limit raised
//   from the identified model after the flight (auto_tilt_limit) on (the defaults);
//   model_fixed = the fixed constants, none of those (the same field and position prediction);
//   paper = the paper's law as before; paper_trim = the paper's law plus trim estimate and ring term;
//   model_fixed_tilt = model with auto_tilt_limit off: the tilt limit stays 0.21 rad.
//   drag_scale / gain_scale multiply the identified drag (0.58 /s) and thrust
//   gain (17.8 m/s), tilt_s the roll/pitch lag, latency_s + uniform jitter +-jitter_s the command
//   latency, trim_deg the flat-trim bias on roll and pitch, gust_mps2 the wind gust std dev.
// Output line: one JSON record (parameters and metrics), flushed per run so progress can be shown.
#include "pf_tracker/core/sim/closed_loop_sim.hpp"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

namespace {

using namespace pf_tracker;

const std::map<int, std::string> kScenario = {
    {1, "exp1_static.yaml"}, {2, "exp2_obstacle.yaml"}, {3, "exp3_person.yaml"}, {4, "exp4_rectangle.yaml"},
    {5, "exp1_static.yaml"}};

bool knownMapping(const std::string& m) {
  return m == "paper" || m == "model" || m == "model_fixed" || m == "paper_trim" || m == "model_fixed_tilt";
}

// The variant on top of the scenario's defaults (identification etc. on for `model`).
void applyVariant(const std::string& variant, ClosedLoopConfig* c) {
  MappingConfig& m = c->mapping;
  if (variant == "model" || variant == "model_fixed_tilt") {
    m.heading_prediction = true;  // the default; kept explicit: model_fixed turns it off
    return;
  }
  if (variant == "model_fixed" || variant == "paper") {
    m.identify = false;
    m.trim_compensation = false;
    m.paper_trim = false;
    m.heading_prediction = false;
    c->field.ring_restoring_gain = 0.0;
    return;
  }
  // paper_trim: the paper's law, the bias estimate cancelled, the ring term on
  m.paper_trim = true;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.5g", v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: pf_sweep_core SCENARIO_DIR < runs.txt\n";
    return 2;
  }
  const std::string dir = argv[1];
  const DynamicsParams identified;
  std::string line;
  int line_no = 0;
  while (std::getline(std::cin, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    long id = 0;
    int exp = 0;
    std::string mapping;
    double drag = 1, gain = 1, tilt = 0.1, latency = 0.1, jitter = 0, trim_deg = 0, gust = 0;
    unsigned seed = 1;
    if (!(in >> id >> exp >> mapping >> drag >> gain >> tilt >> latency >> jitter >> trim_deg >> gust >> seed) ||
        !kScenario.count(exp) || !knownMapping(mapping)) {
      std::cerr << "pf_sweep_core: line " << line_no << " malformed: '" << line << "'\n";
      return 2;
    }
    try {
      const MappingKind kind = mapping.rfind("model", 0) == 0 ? MappingKind::Model : MappingKind::Paper;
      ClosedLoopConfig c = experimentFromScenario(dir + "/" + kScenario.at(exp), "drone_m", kind);
      applyVariant(mapping, &c);
      // As the full stack flies the experiments (scripts/metrics_node.py): after takeoff the `model`
      // controller flies its identification manoeuvre (identify_after_takeoff), then 1 s in HOVER, the
      // mapping running, before TRACK; every metric counts from TRACK. The core loop has a fixed
      // hover: the manoeuvre's longest duration plus that second (a drone done early holds longer).
      c.identification_maneuver = mapping == "model" || mapping == "model_fixed_tilt";
      // ... and raises the firmware tilt limit when the identified airframe is weak (auto_tilt_limit).
      c.auto_tilt_limit = mapping == "model";
      // The controller sees what the full stack's does: the mocap filter's estimate of 120 Hz poses
      // with 1 mm noise, 5 ms old (mocap_sim's defaults), not the true state.
      c.mocap_filter = true;
      // ... and steps on each of those frames: the controller nodelet runs on every own-state message,
      // and the driver sends each new command at once. At 40 Hz (the core loop's default until session
      // 11) the identified c1 read up to 12 % off in 6 of 1080 goal-domain runs; at 120 Hz none.
      c.control_rate_hz = c.mocap_rate_hz;
      c.measurement_latency_s = 0.005;
      c.mocap_seed = seed;
      c.hover_before_track_s = 1.0 + (c.identification_maneuver ? c.maneuver.max_duration_s : 0.0);
      if (exp == 5) {
        c.duration_s = 36.0;
        c.tracking_from_s = 6.0;
      }
      c.dynamics.drag_per_s = identified.drag_per_s * drag;
      c.dynamics.thrust_speed_mps = identified.thrust_speed_mps * gain;
      c.dynamics.tilt_time_constant_s = tilt;
      c.dynamics.trim_roll_rad = c.dynamics.trim_pitch_rad = trim_deg * M_PI / 180.0;
      c.command_latency_s = latency;
      c.link.latency_jitter_s = jitter;
      c.link.seed = seed;
      c.wind_gust_mps2 = gust;
      c.wind_seed = seed;
      const ClosedLoopResult r = runClosedLoop(c);
      const bool obstacle = !c.obstacles.empty();
      std::cout << "{\"id\": " << id << ", \"layer\": \"core\", \"experiment\": " << exp << ", \"mapping\": \"" << mapping
                << "\", \"drag_scale\": " << num(drag) << ", \"gain_scale\": " << num(gain) << ", \"tilt_lag_s\": "
                << num(tilt) << ", \"latency_s\": " << num(latency) << ", \"jitter_s\": " << num(jitter)
                << ", \"trim_deg\": " << num(trim_deg) << ", \"euler_angle_max_rad\": " << num(r.tilt_limit_rad) << ", \"gust_mps2\": " << num(gust) << ", \"seed\": " << seed
                << ", \"settling_time_s\": " << num(r.settling_time_s) << ", \"overshoot_m\": " << num(r.overshoot_m)
                << ", \"closest_approach_m\": " << num(r.closest_approach_m)
                << ", \"min_obstacle_distance_m\": " << (obstacle ? num(r.min_center_distance_m) : "null")
                << ", \"reached\": " << (r.reached ? "true" : "false") << ", \"final_error_m\": " << num(r.final_error_m)
                << ", \"tracking_rms_m\": " << num(r.tracking_rms_m) << ", \"tracking_max_m\": " << num(r.tracking_max_m)
                << ", \"yaw_rms_deg\": " << num(r.yaw_rms_rad * 180.0 / M_PI)
                << ", \"target_path_m\": " << num(r.target_path_m) << ", \"ring_drift_m\": " << num(r.ring_drift_m)
                << ", \"ident_valid\": " << (r.final_estimate.valid ? "true" : "false")
                << ", \"ident_drag_per_s\": " << num(r.final_estimate.drag_per_s)
                << ", \"ident_thrust_speed_mps\": " << num(r.final_estimate.thrust_speed_mps)
                << ", \"ident_delay_s\": " << num(r.final_estimate.delay_s)
                << ", \"ident_confidence\": " << num(r.final_estimate.confidence)
                << ", \"ident_bias_x_mps2\": " << num(r.final_estimate.bias_mps2_W.x())
                << ", \"identified_from_s\": " << num(r.identified_from_s)
                << ", \"within_10pct_from_s\": " << num(r.within_10pct_from_s)
                << ", \"used_drag_per_s\": " << num(r.final_model.drag_per_s)
                << ", \"used_thrust_speed_mps\": " << num(r.final_model.thrust_speed_mps)
                << ", \"used_latency_s\": " << num(r.final_model.latency_s)
                << ", \"maneuver_s\": " << (r.maneuver_done_s <= 0.0 ? num(r.maneuver_done_s + c.hover_before_track_s) : "null")
                << ", \"maneuver_identified\": " << (r.maneuver_identified ? "true" : "false")
                << ", \"true_drag_per_s\": " << num(c.dynamics.drag_per_s)
                << ", \"true_thrust_speed_mps\": " << num(c.dynamics.thrust_speed_mps) << "}" << std::endl;
    } catch (const std::exception& e) {
      std::cerr << "pf_sweep_core: line " << line_no << ": " << e.what() << "\n";
      return 1;
    }
  }
  return 0;
}
