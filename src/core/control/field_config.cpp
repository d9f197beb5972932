#include "pf_tracker/core/control/field_config.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <sstream>
#include <stdexcept>

namespace pf_tracker {

void FieldConfig::validate() const {
  requirePositive("FieldConfig.lambda1_per_s", lambda1_per_s);
  requirePositive("FieldConfig.lambda1_lagged_per_s", lambda1_lagged_per_s);
  requireNonNegative("FieldConfig.lambda1_full_until_s", lambda1_full_until_s);
  if (!(lambda1_lagged_from_s > lambda1_full_until_s)) {
    std::ostringstream msg;
    msg << "FieldConfig.lambda1_lagged_from_s must be > lambda1_full_until_s (" << lambda1_full_until_s << "), got "
        << lambda1_lagged_from_s;
    throw std::invalid_argument(msg.str());
  }
  requireNonNegative("FieldConfig.lambda2", lambda2);
  requireNonNegative("FieldConfig.approach_accel_mps2", approach_accel_mps2);
  requireNonNegative("FieldConfig.eta1_m4ps", eta1_m4ps);
  requireNonNegative("FieldConfig.eta2", eta2);
  requirePositive("FieldConfig.influence_distance_m", influence_distance_m);
  requireNonNegative("FieldConfig.safety_margin_m", safety_margin_m);
  requirePositive("FieldConfig.min_clearance_m", min_clearance_m);
  requireNonNegative("FieldConfig.repulsion_stiffness_max_per_s", repulsion_stiffness_max_per_s);
  if (!(min_clearance_m < influence_distance_m)) {
    std::ostringstream msg;
    msg << "FieldConfig.min_clearance_m must be < influence_distance_m (" << influence_distance_m
        << "), got " << min_clearance_m;
    throw std::invalid_argument(msg.str());
  }
  requireNonNegative("FieldConfig.standoff_radius_m", standoff_radius_m);
  requirePositive("FieldConfig.speed_limit_mps", speed_limit_mps);
  requireNonNegative("FieldConfig.yaw_gain_per_s", yaw_gain_per_s);
  requirePositive("FieldConfig.yaw_rate_limit_radps", yaw_rate_limit_radps);
  requireFinite("FieldConfig.tracking_altitude_m", tracking_altitude_m);
  requireNonNegative("FieldConfig.escape_gain", escape_gain);
  requireInRange("FieldConfig.collinear_tolerance", collinear_tolerance, 0.0, 0.99);
  requireInRange("FieldConfig.ring_restoring_gain", ring_restoring_gain, 0.0, 1.0);
  requireInRange("FieldConfig.ring_restoring_max_rad", ring_restoring_max_rad, 0.0, 1.6);
  requirePositive("FieldConfig.ring_restoring_fade_speed_mps", ring_restoring_fade_speed_mps);
}

FieldConfig recommendedFieldConfig(MappingKind mapping) {
  FieldConfig field;
  if (mapping == MappingKind::Paper) {
    // Tilt proportional to the field velocity has no velocity loop: the lambda2 (relative velocity)
    // term is the damping, as in the paper.
    field.lambda1_per_s = 2.0;
    field.lambda1_lagged_per_s = 2.0;  // no prediction to lose: the paper's gain at any delay
    field.lambda2 = 2.0;
    field.approach_accel_mps2 = 0.0;
  }
  return field;
}

}  // namespace pf_tracker
