#include <gtest/gtest.h>

#include "teflow/core/suggest.hpp"

namespace teflow {

TEST(Suggest, EditDistanceCountsInsertDeleteSubstitute) {
  EXPECT_EQ(EditDistance("", ""), 0u);
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("deltaflow", "deltaflw"), 1u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("trian", "train"), 1u);  // adjacent swap
}

TEST(Suggest, ClosestMatchOnlySuggestsPlausibleTypos) {
  const std::vector<std::string> names = {"deltaflow", "flow4d", "flow_magnitude"};
  EXPECT_EQ(ClosestMatch("detlaflow", names), "deltaflow");
  EXPECT_EQ(ClosestMatch("flow4", names), "flow4d");  // prefix
  EXPECT_EQ(ClosestMatch("completely_else", names), "");
  EXPECT_EQ(DidYouMean("flow_magnitud", names), " (did you mean 'flow_magnitude'?)");
  EXPECT_EQ(DidYouMean("zzz", names), "");
  EXPECT_EQ(JoinNames({}), "(none)");
  EXPECT_EQ(JoinNames({"a", "b"}), "a, b");
}

}  // namespace teflow
