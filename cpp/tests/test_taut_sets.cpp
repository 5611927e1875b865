// The one search order of taut sets, shared by statics and dynamics: every combination once,
// by the sum of each segment's place, ties with the first segment changing first; the
// switching rule.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "usrt/taut_sets.hpp"

using namespace usrt;

namespace {
int place(int mask) {
  return static_cast<int>(std::find(std::begin(kSegmentTautSets), std::end(kSegmentTautSets), mask) -
                          std::begin(kSegmentTautSets));
}
}  // namespace

TEST(TautSets, EveryCombinationOnceInOrderOfSummedPlace) {
  for (int segments : {1, 2, 3}) {
    const std::vector<TautSets> order = every_taut_set(segments);
    int expected = 1;
    for (int k = 0; k < segments; ++k) expected *= 7;
    ASSERT_EQ(static_cast<int>(order.size()), expected);
    std::set<int> seen;
    int last_sum = -1;
    for (const TautSets& t : order) {
      ASSERT_EQ(static_cast<int>(t.size()), segments);
      EXPECT_TRUE(seen.insert(taut_set_index(t)).second) << "a combination twice";
      int sum = 0;
      for (int m : t) {
        ASSERT_LT(place(m), 7) << "mask " << m << " is not searched";
        sum += place(m);
      }
      EXPECT_GE(sum, last_sum);
      last_sum = sum;
    }
    EXPECT_EQ(order.front(), TautSets(segments, 0b011));  // both on the first pair
    EXPECT_EQ(order.back(), TautSets(segments, 0b000));   // none taut anywhere
  }
}

TEST(TautSets, TiesChangeTheFirstSegmentFirst) {
  const std::vector<TautSets> order = in_search_order({{1, 2, 3}, {10, 20}});
  const std::vector<TautSets> expected{{1, 10}, {2, 10}, {1, 20}, {3, 10}, {2, 20}, {3, 20}};
  EXPECT_EQ(order, expected);
}

TEST(TautSets, PairsHandOverToTheFollower) {
  EXPECT_EQ(release(0b011, 0), 0b110);  // 1+2 loses 1: 2+3
  EXPECT_EQ(release(0b011, 1), 0b101);  // 1+2 loses 2: 1+3
  EXPECT_EQ(release(0b110, 2), 0b011);  // 2+3 loses 3: 1+2
  EXPECT_EQ(release(0b010, 1), 0b000);  // a single cable goes slack: none
  EXPECT_EQ(taut_cables({0b011, 0b001}), 3);
  EXPECT_TRUE(all_pairs({0b011, 0b101}));
  EXPECT_FALSE(all_pairs({0b011, 0b100}));
  EXPECT_EQ(changed_cables({0b011, 0b101}, {0b110, 0b101}), 2);
  EXPECT_EQ(taut_set_count(2), 64);
  EXPECT_EQ(taut_set_index({0b011, 0b101}), 3 + 8 * 5);
}
