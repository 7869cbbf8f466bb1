#include <gtest/gtest.h>

#include <cmath>

#include "sphx/stats.hpp"

namespace sphx {
namespace {

TEST(Stats, QuantilesInterpolateBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_DOUBLE_EQ(median({4.0, 1.0, 2.0, 3.0}), 2.5);
  EXPECT_DOUBLE_EQ(quantile({0.0, 10.0}, 0.9), 9.0);
  EXPECT_DOUBLE_EQ(quantile({5.0, std::nan(""), 1.0}, 0.0), 1.0);  // NaN skipped
  EXPECT_TRUE(std::isnan(median({std::nan("")})));
  EXPECT_TRUE(std::isnan(median({})));
}

}  // namespace
}  // namespace sphx
