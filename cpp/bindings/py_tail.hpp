// The object behind usrt.Tail: a constant model, a scratchpad for the short calls
// (made with the GIL held), and a static solver and an inverse-statics solver, each used
// under its own lock with the GIL released.
#pragma once

#include <memory>
#include <mutex>

#include "usrt/model.hpp"
#include "usrt/statics.hpp"
#include "usrt/task_statics.hpp"

namespace usrt {

struct PyTail {
  explicit PyTail(const Parameters& p)
      : model(std::make_shared<const TailModel>(p)), data(*model), solver(*model), task_solver(*model) {}

  std::shared_ptr<const TailModel> model;
  TailData data;
  std::mutex solver_mutex;
  StaticSolver solver;
  std::mutex task_mutex;
  TaskSolver task_solver;
};

}  // namespace usrt
