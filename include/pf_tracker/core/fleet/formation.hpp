// A formation around a moving target: slots on the standoff ring (bearing, optional radius and
// height), the ring turning with the target's heading or fixed in the world, and the fleet's
// membership with the slot assignment (slot_assignment.hpp) redone whenever a drone joins or leaves.
// Pure C++ + Eigen, no ROS: the FormationNodelet and the core fleet simulation both run this class.
//
// Every drone follows its slot's position AND velocity (ControllerCore::setSlot) and faces the target.
// The slot's velocity is the target's horizontal velocity plus the ring's turn (omega x r), so the
// field's velocity term matches the slot, not the target.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pf_tracker {

/// One slot of the ring.
struct FormationSlotSpec {
  double bearing_rad = 0.0;  ///< from the ring's reference direction (the target's heading, or world +x), CCW [rad]
  double radius_m = -1.0;    ///< horizontal distance to the target; <= 0: FormationConfig.radius_m [m]
  double height_m = -1.0;    ///< world z of the slot; <= 0: FormationConfig.height_m [m]
};

enum class FormationFrame {
  Heading,  ///< the ring turns with the target's heading (its direction of walking)
  World,    ///< the ring keeps its bearings in the world frame
};

/// Parses "heading" / "world"; throws std::invalid_argument naming the bad value.
FormationFrame parseFormationFrame(const std::string& text);
const char* toString(FormationFrame frame);

struct FormationConfig {
  std::string name = "formation";
  std::string target;                     ///< the mocap body the ring is around
  std::vector<FormationSlotSpec> slots;   ///< explicit slots (even_spacing: ignored except slots[0].bearing)
  /// true: the ring has exactly one slot per member, spaced 360/N deg from slots[0]'s bearing (0 if no
  /// slots), so a leave or join re-spaces the ring; false: the members take `slots` (at most that many).
  bool even_spacing = false;
  double radius_m = 1.5;                  ///< default ring radius [m]
  double height_m = 1.2;                  ///< default slot height (world z) [m]
  FormationFrame frame = FormationFrame::Heading;
  /// Heading frame: below this horizontal target speed the heading is held (a standing person has none) [m/s].
  double heading_min_speed_mps = 0.2;
  /// Heading frame: the ring turns at most this fast, so a slot on radius r moves at most r * limit
  /// faster than the target (the drones can follow a person who turns on the spot) [rad/s].
  double heading_rate_limit_radps = 0.3;
  /// > 0: every this often the assignment is checked against the minimum-travel one for the drones'
  /// positions now, and redone when that saves more than reassign_saving_m2 (the ring turned under
  /// the drones: a drone takes the slot that came to it instead of flying half way round). 0: the
  /// assignment changes only when a drone joins or leaves [s].
  double reassign_period_s = 0.0;
  /// The hysteresis of that check: total squared travel saved [m^2].
  double reassign_saving_m2 = 1.0;
  /// A member further round the ring from its slot than this (bearing seen from the target) is given a
  /// point on the ring this far round from itself instead of the slot, so it flies around the target
  /// and never straight across it (the keep-out would stop it there) [rad].
  double max_arc_step_rad = 0.7;
  /// Every two slots at least this far apart (centre to centre): rejected in validate() otherwise [m].
  double min_slot_spacing_m = 1.0;
  /// The drones of this formation, in YAML order (the first members; join/leave change them at run time).
  std::vector<std::string> drones;

  /// Throws std::invalid_argument naming the bad field ("formations[f].slots[1].radius_m ...").
  void validate() const;
};

/// A slot at one instant.
struct SlotState {
  int index = -1;                                        ///< slot number in the ring
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();  ///< [m]
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s], z = 0
  double bearing_W_rad = 0.0;                            ///< world bearing from the target [rad]
};

/// The ring's geometry: slot positions/velocities from the target's state and the ring's heading.
class FormationGeometry {
 public:
  explicit FormationGeometry(const FormationConfig& config);  ///< throws on an invalid config

  /// Advances the ring heading to the target's (rate-limited). Throws on non-finite input.
  void update(const Eigen::Vector3d& target_position_W, const Eigen::Vector3d& target_velocity_W, double stamp_s);
  bool valid() const { return have_target_; }
  const Eigen::Vector3d& targetPositionW() const { return target_position_W_; }
  const Eigen::Vector3d& targetVelocityW() const { return target_velocity_W_; }
  double headingRad() const { return heading_rad_; }
  double headingRateRadps() const { return heading_rate_radps_; }

  /// The slot specs in use for `member_count` members (even spacing: member_count slots).
  std::vector<FormationSlotSpec> slotSpecs(std::size_t member_count) const;
  /// The slots' states now (requires valid()).
  std::vector<SlotState> slots(std::size_t member_count) const;

 private:
  FormationConfig config_;
  bool have_target_ = false;
  Eigen::Vector3d target_position_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d target_velocity_W_ = Eigen::Vector3d::Zero();
  double stamp_s_ = 0.0;
  double heading_rad_ = 0.0;
  double heading_rate_radps_ = 0.0;
};

/// The fleet's side of a formation: members, their slots, re-assignment on join/leave.
class Formation {
 public:
  explicit Formation(const FormationConfig& config);  ///< members = config.drones

  /// Adds a member (it gets a slot at the next update()). Throws if already a member or the ring is full.
  void join(const std::string& drone);
  /// Removes a member (its slot is given up; the others are re-assigned). Throws if not a member.
  void leave(const std::string& drone);
  bool isMember(const std::string& drone) const;
  const std::vector<std::string>& members() const { return members_; }

  /// One update: the target's state, and every member's position (same order as members(); a
  /// member without a position yet is passed as NaN and the assignment waits for it). Re-assigns
  /// (minimum squared travel) when the membership changed since the last assignment, or never ran.
  /// Returns true when an assignment was made in this call.
  bool update(const Eigen::Vector3d& target_position_W, const Eigen::Vector3d& target_velocity_W, double stamp_s,
              const std::vector<Eigen::Vector3d>& member_positions_W);

  bool assigned() const { return assigned_; }
  /// The slot of member i now (requires assigned()).
  SlotState slotOf(std::size_t member) const;
  /// slot index per member (-1 before the first assignment).
  const std::vector<int>& assignment() const { return assignment_; }
  /// What member i should fly to now, at drone_position_W: its slot, or (more than max_arc_step_rad
  /// round the ring from it) a point on the ring between, moving with the ring (requires assigned()).
  SlotState referenceFor(std::size_t member, const Eigen::Vector3d& drone_position_W) const;
  /// All slots of the ring now (including empty ones: explicit slots with fewer members).
  std::vector<SlotState> allSlots() const;
  /// Assignments made: the first, one per join/leave, and the periodic ones (reassign_period_s).
  int assignmentCount() const { return assignment_count_; }
  const FormationConfig& config() const { return config_; }
  const FormationGeometry& geometry() const { return geometry_; }

 private:
  FormationConfig config_;
  FormationGeometry geometry_;
  std::vector<std::string> members_;
  std::vector<int> assignment_;
  bool assigned_ = false;
  bool membership_changed_ = true;
  int assignment_count_ = 0;
  double last_check_s_ = 0.0;
};

}  // namespace pf_tracker
