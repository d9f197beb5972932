#include "pf_tracker/core/util/validation.hpp"

#include <cmath>
#include <sstream>

namespace pf_tracker {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& rule, double value) {
  std::ostringstream msg;
  msg << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(msg.str());
}

}  // namespace

void requireFinite(const std::string& field, double value) {
  if (!std::isfinite(value)) fail(field, "finite", value);
}

void requireFinite(const std::string& field, const Eigen::Vector3d& value) {
  static const char* const kAxis[] = {".x", ".y", ".z"};
  for (int i = 0; i < 3; ++i) requireFinite(field + kAxis[i], value[i]);
}

void requirePositive(const std::string& field, double value) {
  requireFinite(field, value);
  if (!(value > 0.0)) fail(field, "> 0", value);
}

void requireNonNegative(const std::string& field, double value) {
  requireFinite(field, value);
  if (!(value >= 0.0)) fail(field, ">= 0", value);
}

void requireInRange(const std::string& field, double value, double lo, double hi) {
  requireFinite(field, value);
  if (value < lo || value > hi) {
    std::ostringstream rule;
    rule << "in [" << lo << ", " << hi << "]";
    fail(field, rule.str(), value);
  }
}

}  // namespace pf_tracker
