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

// taut-set code <-> mask: the taut cables' numbers in ascending order (12, 13, 23 for
// the usual pairs, 1, 2, 3 for one cable, 123 for all three), 0 for none
int taut_code(int mask);
int taut_mask(int code, const char* name);

}  // namespace usrt
