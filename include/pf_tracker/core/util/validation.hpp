// Input checks shared by every core component: reject NaN/Inf and out-of-range values with an
// error that names the offending field, so a bad input never turns into a command.
#pragma once

#include <Eigen/Core>

#include <stdexcept>
#include <string>

namespace pf_tracker {

/// Throws std::invalid_argument("<field> must be finite, got <value>") unless value is finite.
void requireFinite(const std::string& field, double value);

/// Same for each component of a vector; the message names the component (field.x, field.y, ...).
void requireFinite(const std::string& field, const Eigen::Vector3d& value);

/// Throws std::invalid_argument naming field unless value > 0 (and finite).
void requirePositive(const std::string& field, double value);

/// Throws std::invalid_argument naming field unless value >= 0 (and finite).
void requireNonNegative(const std::string& field, double value);

/// Throws std::invalid_argument naming field unless lo <= value <= hi (and finite).
void requireInRange(const std::string& field, double value, double lo, double hi);

}  // namespace pf_tracker
