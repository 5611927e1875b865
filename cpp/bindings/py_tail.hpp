// The object behind usrt.Tail: a constant model, a scratchpad for the short calls
// (made with the GIL held) and a static solver used under its own lock with the GIL
// released.
#pragma once

#include <memory>
#include <mutex>

#include "usrt/model.hpp"
#include "usrt/statics.hpp"

namespace usrt {

struct PyTail {
  explicit PyTail(const Parameters& p)
      : model(std::make_shared<const TailModel>(p)), data(*model), solver(*model) {}

  std::shared_ptr<const TailModel> model;
  TailData data;
  std::mutex solver_mutex;
  StaticSolver solver;
};

// pair code (12, 13, 23: the tensioned cables, 1-based) <-> follower (0-based slack cable)
inline int pair_code(int follower) {
  int a, b;
  tensioned_pair(follower, a, b);
  return 10 * (a + 1) + (b + 1);
}
int follower_of_pair(int code, const char* name);

}  // namespace usrt
