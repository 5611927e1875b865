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

}  // namespace usrt
