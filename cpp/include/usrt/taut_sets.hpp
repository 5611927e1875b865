// Taut sets (docs/model.md sections 5 and 5a): the cables of a segment that carry
// tension, as a bit mask per segment (bit j: cable j + 1). Usually two are taut (a pair) and
// the third follows; where no pair can hold without a cable pushing, a segment hangs on one
// cable or none. All three taut is outside the model. Statics and dynamics choose and switch
// taut sets with what this file holds, in one search order.
#pragma once

#include <vector>

namespace usrt {

using TautSets = std::vector<int>;  // one mask per segment

// A segment's taut sets, in the order they are searched: the pairs 1+2, 1+3, 2+3, the single
// cables 1, 2, 3, none.
constexpr int kSegmentTautSets[7] = {0b011, 0b101, 0b110, 0b001, 0b010, 0b100, 0b000};

inline int taut_count(int mask) { return (mask & 1) + ((mask >> 1) & 1) + ((mask >> 2) & 1); }

// The search order of combinations, given each segment's candidates most likely first: by
// the sum of the candidates' places in their lists, ties by the place in the last segment's
// list, then the one before it (the first segment's choice changes first).
std::vector<TautSets> in_search_order(const std::vector<std::vector<int>>& candidates);

// Every combination of kSegmentTautSets, in the search order.
std::vector<TautSets> every_taut_set(int n_segments);

// Taut cables in all segments: the tensions a choice has to solve for.
int taut_cables(const TautSets& taut);
bool all_pairs(const TautSets& taut);
// Cables whose state differs between a and b.
int changed_cables(const TautSets& a, const TautSets& b);

// The switching rule (docs/model.md section 5): cable j of a segment's taut set goes slack, and in
// a pair the follower takes its place.
int release(int mask, int j);

// Combinations as numbers 0..taut_set_count(n_segments) - 1 (the masks in base 8), for
// bookkeeping without allocation.
int taut_set_index(const TautSets& taut);
int taut_set_count(int n_segments);

}  // namespace usrt
