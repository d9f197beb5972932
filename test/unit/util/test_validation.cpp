#include "pf_tracker/core/util/validation.hpp"

#include <gtest/gtest.h>

#include <limits>

using pf_tracker::requireFinite;
using pf_tracker::requireInRange;
using pf_tracker::requirePositive;

TEST(Validation, NamesTheFieldAndComponent) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  try {
    requireFinite("target.velocity_W", Eigen::Vector3d(0.0, nan, 0.0));
    FAIL() << "NaN accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("target.velocity_W.y"), std::string::npos) << e.what();
  }
}

TEST(Validation, RangesAndSigns) {
  EXPECT_NO_THROW(requirePositive("lambda1", 0.5));
  EXPECT_THROW(requirePositive("lambda1", 0.0), std::invalid_argument);
  EXPECT_THROW(requirePositive("lambda1", std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_NO_THROW(requireInRange("u", 1.0, -1.0, 1.0));
  EXPECT_THROW(requireInRange("u", 1.0001, -1.0, 1.0), std::invalid_argument);
}
