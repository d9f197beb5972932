#include "pf_tracker/core/fleet/formation.hpp"

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/fleet/slot_assignment.hpp"
#include "pf_tracker/core/util/validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pf_tracker {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string slotField(std::size_t i, const char* what) {
  return "slots[" + std::to_string(i) + "]." + what;
}

Eigen::Vector3d slotOffset(const FormationSlotSpec& s, const FormationConfig& c, double heading_rad,
                           double* bearing_W) {
  const double r = s.radius_m > 0.0 ? s.radius_m : c.radius_m;
  const double b = heading_rad + s.bearing_rad;
  if (bearing_W) *bearing_W = wrapAngle(b);
  return Eigen::Vector3d(r * std::cos(b), r * std::sin(b), 0.0);
}

// member_count slots 360/N deg apart, starting at slots[0]'s bearing (radius and height from it too).
std::vector<FormationSlotSpec> evenSpecs(const FormationConfig& c, std::size_t member_count) {
  std::vector<FormationSlotSpec> specs;
  const FormationSlotSpec base = c.slots.empty() ? FormationSlotSpec() : c.slots.front();
  for (std::size_t i = 0; i < member_count; ++i) {
    FormationSlotSpec s = base;
    s.bearing_rad = base.bearing_rad + 2.0 * kPi * static_cast<double>(i) / static_cast<double>(member_count);
    specs.push_back(s);
  }
  return specs;
}

double slotHeight(const FormationSlotSpec& s, const FormationConfig& c) {
  return s.height_m > 0.0 ? s.height_m : c.height_m;
}

// The smallest centre distance between two slots of the ring (heading 0; the ring is rigid).
double minSpacing(const std::vector<FormationSlotSpec>& specs, const FormationConfig& c) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    for (std::size_t j = i + 1; j < specs.size(); ++j) {
      Eigen::Vector3d a = slotOffset(specs[i], c, 0.0, nullptr);
      Eigen::Vector3d b = slotOffset(specs[j], c, 0.0, nullptr);
      a.z() = slotHeight(specs[i], c);
      b.z() = slotHeight(specs[j], c);
      best = std::min(best, (a - b).norm());
    }
  }
  return best;
}
}  // namespace

FormationFrame parseFormationFrame(const std::string& text) {
  if (text == "heading") return FormationFrame::Heading;
  if (text == "world") return FormationFrame::World;
  throw std::invalid_argument("frame must be 'heading' or 'world', got '" + text + "'");
}

const char* toString(FormationFrame frame) { return frame == FormationFrame::Heading ? "heading" : "world"; }

void FormationConfig::validate() const {
  if (name.empty()) throw std::invalid_argument("name must not be empty");
  if (target.empty()) throw std::invalid_argument("target must not be empty (formation '" + name + "')");
  requirePositive("radius_m", radius_m);
  requirePositive("height_m", height_m);
  requireNonNegative("heading_min_speed_mps", heading_min_speed_mps);
  requirePositive("heading_rate_limit_radps", heading_rate_limit_radps);
  requireNonNegative("min_slot_spacing_m", min_slot_spacing_m);
  requireNonNegative("reassign_period_s", reassign_period_s);
  requireInRange("max_arc_step_rad", max_arc_step_rad, 0.05, kPi);
  requireNonNegative("reassign_saving_m2", reassign_saving_m2);
  if (!even_spacing && slots.empty()) {
    throw std::invalid_argument("slots must not be empty unless even_spacing is true (formation '" + name + "')");
  }
  for (std::size_t i = 0; i < slots.size(); ++i) {
    requireFinite(slotField(i, "bearing_rad"), slots[i].bearing_rad);
    requireFinite(slotField(i, "radius_m"), slots[i].radius_m);
    requireFinite(slotField(i, "height_m"), slots[i].height_m);
  }
  for (std::size_t i = 0; i < drones.size(); ++i) {
    if (drones[i].empty()) throw std::invalid_argument("drones[" + std::to_string(i) + "] must not be empty");
    for (std::size_t j = 0; j < i; ++j) {
      if (drones[i] == drones[j]) throw std::invalid_argument("drones lists '" + drones[i] + "' twice");
    }
  }
  if (!even_spacing) {
    if (drones.size() > slots.size()) {
      throw std::invalid_argument("drones: " + std::to_string(drones.size()) + " drones but only " +
                                  std::to_string(slots.size()) + " slots (formation '" + name + "')");
    }
    const double s = minSpacing(slots, *this);
    if (s < min_slot_spacing_m) {
      throw std::invalid_argument("slots: two slots only " + std::to_string(s) + " m apart < min_slot_spacing_m " +
                                  std::to_string(min_slot_spacing_m) + " (formation '" + name + "')");
    }
  } else if (drones.size() > 1) {
    const double s = minSpacing(evenSpecs(*this, drones.size()), *this);
    if (s < min_slot_spacing_m) {
      throw std::invalid_argument("drones: " + std::to_string(drones.size()) + " evenly spaced slots only " +
                                  std::to_string(s) + " m apart < min_slot_spacing_m " +
                                  std::to_string(min_slot_spacing_m) + " (formation '" + name + "')");
    }
  }
}

FormationGeometry::FormationGeometry(const FormationConfig& config) : config_(config) { config_.validate(); }

void FormationGeometry::update(const Eigen::Vector3d& target_position_W, const Eigen::Vector3d& target_velocity_W,
                               double stamp_s) {
  requireFinite("target position_W", target_position_W);
  requireFinite("target velocity_W", target_velocity_W);
  requireFinite("stamp_s", stamp_s);
  const double speed = target_velocity_W.head<2>().norm();
  double heading = heading_rad_;
  if (config_.frame == FormationFrame::Heading && speed >= config_.heading_min_speed_mps) {
    heading = std::atan2(target_velocity_W.y(), target_velocity_W.x());
  }
  if (config_.frame == FormationFrame::World) heading = 0.0;
  if (!have_target_) {
    heading_rad_ = heading;
    heading_rate_radps_ = 0.0;
  } else {
    const double dt = stamp_s - stamp_s_;
    if (dt > 0.0) {
      // The ring turns toward the target's heading at most at the rate limit (a slot moves at most
      // radius * limit faster than the target).
      const double max_step = config_.heading_rate_limit_radps * dt;
      const double step = std::clamp(wrapAngle(heading - heading_rad_), -max_step, max_step);
      heading_rad_ = wrapAngle(heading_rad_ + step);
      heading_rate_radps_ = step / dt;
    }
  }
  target_position_W_ = target_position_W;
  target_velocity_W_ = target_velocity_W;
  stamp_s_ = stamp_s;
  have_target_ = true;
}

std::vector<FormationSlotSpec> FormationGeometry::slotSpecs(std::size_t member_count) const {
  if (!config_.even_spacing) return config_.slots;
  return evenSpecs(config_, member_count);
}

std::vector<SlotState> FormationGeometry::slots(std::size_t member_count) const {
  if (!have_target_) throw std::logic_error("FormationGeometry::slots before the first update()");
  const std::vector<FormationSlotSpec> specs = slotSpecs(member_count);
  std::vector<SlotState> out;
  out.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    SlotState s;
    s.index = static_cast<int>(i);
    const Eigen::Vector3d r = slotOffset(specs[i], config_, heading_rad_, &s.bearing_W_rad);
    s.position_W = target_position_W_ + r;
    s.position_W.z() = slotHeight(specs[i], config_);
    // the slot moves with the target (horizontally) and with the ring's turn: v_t + omega z x r
    s.velocity_W = Eigen::Vector3d(target_velocity_W_.x() - heading_rate_radps_ * r.y(),
                                   target_velocity_W_.y() + heading_rate_radps_ * r.x(), 0.0);
    out.push_back(s);
  }
  return out;
}

Formation::Formation(const FormationConfig& config) : config_(config), geometry_(config), members_(config.drones) {
  assignment_.assign(members_.size(), -1);
}

bool Formation::isMember(const std::string& drone) const {
  return std::find(members_.begin(), members_.end(), drone) != members_.end();
}

void Formation::join(const std::string& drone) {
  if (drone.empty()) throw std::invalid_argument("join: drone name must not be empty");
  if (isMember(drone)) throw std::invalid_argument("join: " + drone + " is already in formation " + config_.name);
  if (!config_.even_spacing && members_.size() >= config_.slots.size()) {
    throw std::invalid_argument("join: formation " + config_.name + " is full (" + std::to_string(config_.slots.size()) +
                                " slots)");
  }
  if (config_.even_spacing) {
    const double s = minSpacing(geometry_.slotSpecs(members_.size() + 1), config_);
    if (s < config_.min_slot_spacing_m) {
      throw std::invalid_argument("join: with " + std::to_string(members_.size() + 1) + " drones the slots of " +
                                  config_.name + " would be " + std::to_string(s) + " m apart < min_slot_spacing_m " +
                                  std::to_string(config_.min_slot_spacing_m));
    }
  }
  members_.push_back(drone);
  assignment_.assign(members_.size(), -1);
  membership_changed_ = true;
  assigned_ = false;  // nobody holds a slot of the old ring until the re-assignment
}

void Formation::leave(const std::string& drone) {
  const auto it = std::find(members_.begin(), members_.end(), drone);
  if (it == members_.end()) throw std::invalid_argument("leave: " + drone + " is not in formation " + config_.name);
  members_.erase(it);
  assignment_.assign(members_.size(), -1);
  membership_changed_ = true;
  assigned_ = false;  // nobody holds a slot of the old ring until the re-assignment
}

bool Formation::update(const Eigen::Vector3d& target_position_W, const Eigen::Vector3d& target_velocity_W,
                       double stamp_s, const std::vector<Eigen::Vector3d>& member_positions_W) {
  if (member_positions_W.size() != members_.size()) {
    throw std::invalid_argument("member_positions_W: " + std::to_string(member_positions_W.size()) +
                                " positions for " + std::to_string(members_.size()) + " members");
  }
  geometry_.update(target_position_W, target_velocity_W, stamp_s);
  const bool periodic = assigned_ && !membership_changed_ && config_.reassign_period_s > 0.0 &&
                        stamp_s - last_check_s_ >= config_.reassign_period_s;
  if (!membership_changed_ && assigned_ && !periodic) return false;
  for (const Eigen::Vector3d& p : member_positions_W) {
    if (!p.allFinite()) return false;  // wait for every member's position
  }
  std::vector<Eigen::Vector3d> slot_positions;
  for (const SlotState& s : geometry_.slots(members_.size())) slot_positions.push_back(s.position_W);
  std::vector<int> best = assignSlotsMinSquaredTravel(member_positions_W, slot_positions);
  last_check_s_ = stamp_s;
  if (periodic) {
    const double saving = totalSquaredTravel(member_positions_W, slot_positions, assignment_) -
                          totalSquaredTravel(member_positions_W, slot_positions, best);
    if (saving <= config_.reassign_saving_m2 || best == assignment_) return false;
  }
  assignment_ = std::move(best);
  assigned_ = true;
  membership_changed_ = false;
  ++assignment_count_;
  return true;
}

SlotState Formation::slotOf(std::size_t member) const {
  if (!assigned_ || member >= assignment_.size() || assignment_[member] < 0) {
    throw std::logic_error("Formation::slotOf: member " + std::to_string(member) + " has no slot");
  }
  return geometry_.slots(members_.size()).at(static_cast<std::size_t>(assignment_[member]));
}

SlotState Formation::referenceFor(std::size_t member, const Eigen::Vector3d& drone_position_W) const {
  const SlotState slot = slotOf(member);
  const Eigen::Vector3d& target = geometry_.targetPositionW();
  const Eigen::Vector2d d = (drone_position_W - target).head<2>();
  if (!drone_position_W.allFinite() || d.norm() < 0.3) return slot;  // no bearing to speak of
  const double own_bearing = std::atan2(d.y(), d.x());
  const double to_slot = wrapAngle(slot.bearing_W_rad - own_bearing);
  if (std::abs(to_slot) <= config_.max_arc_step_rad) return slot;
  // the ring point max_arc_step round from the drone, the short way, at the slot's radius and height
  SlotState ref = slot;
  const double radius = (slot.position_W - target).head<2>().norm();
  const double b = own_bearing + (to_slot > 0.0 ? 1.0 : -1.0) * config_.max_arc_step_rad;
  const Eigen::Vector3d r(radius * std::cos(b), radius * std::sin(b), 0.0);
  ref.position_W = Eigen::Vector3d(target.x() + r.x(), target.y() + r.y(), slot.position_W.z());
  const double w = geometry_.headingRateRadps();
  ref.velocity_W = Eigen::Vector3d(geometry_.targetVelocityW().x() - w * r.y(), geometry_.targetVelocityW().y() + w * r.x(), 0.0);
  ref.bearing_W_rad = wrapAngle(b);
  return ref;
}

std::vector<SlotState> Formation::allSlots() const { return geometry_.slots(members_.size()); }

}  // namespace pf_tracker
