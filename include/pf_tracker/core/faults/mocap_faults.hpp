// Motion-capture faults on purpose, PX4's `failure` vocabulary applied to mocap bodies: off, stuck,
// garbage (NaN), wrong (pose jump, axis flip, Y-up frame, two bodies' names swapped), slow (rate drop),
// delayed, intermittent. Each fault is scheduled on one body for a time window. Pure logic, no ROS:
// the mocap_fault_injector node sits between the mocap driver's tf and the MocapNodelet.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace pf_tracker {
namespace faults {

enum class MocapFaultType : std::uint8_t {
  kOff,           ///< the body's samples are dropped
  kStuck,         ///< the pose freezes at the first faulty sample, stamps keep advancing
  kGarbage,       ///< position NaN (orientation kept)
  kJump,          ///< position offset by `offset_m` (a wrong marker-set match)
  kAxisFlip,      ///< one position axis negated (`axis`: x, y or z)
  kYUp,           ///< the mocap's Y-up convention: (x, y, z) -> (x, z, -y), orientation rotated too
  kSwap,          ///< the body and `other_body` trade names (a mislabelled rigid body)
  kSlow,          ///< only every `keep_every`-th sample passes (a rate drop)
  kDelayed,       ///< samples released `delay_s` later than they arrive, stamps unchanged
  kIntermittent,  ///< on for `on_s`, off for `off_s`, repeating from the fault's start
};

/// Parses "off", "stuck", "garbage", "jump", "axis_flip", "y_up", "swap", "slow", "delayed",
/// "intermittent"; throws std::invalid_argument naming `where` and the text.
MocapFaultType parseMocapFaultType(const std::string& text, const std::string& where);
const char* toString(MocapFaultType t);

struct MocapFault {
  MocapFaultType type = MocapFaultType::kOff;
  std::string body;        ///< tf child frame of the body
  double start_s = 0.0;    ///< on the injector's clock [s]
  double end_s = std::numeric_limits<double>::infinity();
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();  ///< kJump [m]
  char axis = 'x';         ///< kAxisFlip
  std::string other_body;  ///< kSwap
  int keep_every = 4;      ///< kSlow, >= 2
  double delay_s = 0.1;    ///< kDelayed [s], > 0
  double on_s = 0.5;       ///< kIntermittent [s], > 0
  double off_s = 0.5;      ///< kIntermittent [s], > 0
  /// Throws std::invalid_argument("<where>.<field> ...").
  void validate(const std::string& where) const;
  bool activeAt(double t_s) const { return t_s >= start_s && t_s < end_s; }
};

/// Parses a YAML list: [{body: drone1, type: off, start_s: 10, end_s: 12}, {body: person, type: jump,
/// offset_m: [0.5, 0, 0], start_s: 5}, ...]. Unknown keys and bad values throw std::invalid_argument.
std::vector<MocapFault> parseMocapFaults(const std::string& yaml_text, const std::string& where);

/// One body's pose in one mocap frame, in the world frame.
struct MocapSample {
  std::string body;
  double stamp_s = 0.0;  ///< capture time (the tf stamp) [s]
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation_W = Eigen::Quaterniond::Identity();
};

struct MocapFaultCounters {
  std::uint64_t samples_in = 0, samples_out = 0, dropped = 0, altered = 0, delayed = 0;
};

class MocapFaultInjector {
 public:
  /// Validates every fault (std::invalid_argument naming faults[i]).
  explicit MocapFaultInjector(std::vector<MocapFault> faults);

  /// Applies the faults active at now_s to one arriving frame and queues the result.
  void onFrame(double now_s, const std::vector<MocapSample>& frame);
  /// Samples due at now_s, grouped by release time (each group is one outgoing frame), in order.
  std::vector<std::vector<MocapSample>> popDue(double now_s);
  const MocapFaultCounters& counters() const { return counters_; }
  const std::vector<MocapFault>& faults() const { return faults_; }

 private:
  std::vector<MocapFault> faults_;
  std::map<std::size_t, MocapSample> stuck_pose_;      // fault index -> frozen sample
  std::map<std::size_t, std::uint64_t> slow_counter_;  // fault index -> samples seen
  std::multimap<double, MocapSample> queue_;           // release time -> sample
  MocapFaultCounters counters_;
};

}  // namespace faults
}  // namespace pf_tracker
