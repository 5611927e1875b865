#include "usrt/taut_sets.hpp"

#include <algorithm>
#include <utility>

namespace usrt {

std::vector<TautSets> in_search_order(const std::vector<std::vector<int>>& candidates) {
  const int S = static_cast<int>(candidates.size());
  int total = 1;
  for (const std::vector<int>& c : candidates) total *= static_cast<int>(c.size());
  // combination c has place (c mod size_0) in segment 0, the next digit in segment 1, ...:
  // counting up c is the tie order, so a stable sort by the sum of places gives the search order
  std::vector<std::pair<int, int>> order;  // (sum of places, c)
  order.reserve(total);
  for (int c = 0; c < total; ++c) {
    int sum = 0;
    for (int k = 0, x = c; k < S; ++k) {
      const int size = static_cast<int>(candidates[k].size());
      sum += x % size;
      x /= size;
    }
    order.emplace_back(sum, c);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const std::pair<int, int>& a, const std::pair<int, int>& b) { return a.first < b.first; });
  std::vector<TautSets> out;
  out.reserve(total);
  for (const auto& entry : order) {
    TautSets taut(S);
    for (int k = 0, x = entry.second; k < S; ++k) {
      const int size = static_cast<int>(candidates[k].size());
      taut[k] = candidates[k][x % size];
      x /= size;
    }
    out.push_back(std::move(taut));
  }
  return out;
}

std::vector<TautSets> every_taut_set(int n_segments) {
  const std::vector<int> each(std::begin(kSegmentTautSets), std::end(kSegmentTautSets));
  return in_search_order(std::vector<std::vector<int>>(n_segments, each));
}

int taut_cables(const TautSets& taut) {
  int n = 0;
  for (int m : taut) n += taut_count(m);
  return n;
}

bool all_pairs(const TautSets& taut) {
  for (int m : taut)
    if (taut_count(m) != 2) return false;
  return true;
}

int changed_cables(const TautSets& a, const TautSets& b) {
  int d = 0;
  for (std::size_t k = 0; k < a.size(); ++k) d += taut_count(a[k] ^ b[k]);
  return d;
}

int release(int mask, int j) {
  const int out = mask & ~(1 << j);
  return taut_count(mask) == 2 ? out | (~mask & 0b111) : out;
}

int taut_set_index(const TautSets& taut) {
  int index = 0;
  for (int k = static_cast<int>(taut.size()) - 1; k >= 0; --k) index = index * 8 + taut[k];
  return index;
}

int taut_set_count(int n_segments) {
  int count = 1;
  for (int k = 0; k < n_segments; ++k) count *= 8;
  return count;
}

}  // namespace usrt
