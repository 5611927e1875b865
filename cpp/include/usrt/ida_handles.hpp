// Every SUNDIALS handle of one IDA integration (context, state vectors, the dense matrix,
// the Newton linear solver, IDA's memory), created together and released together,
// and the flag check that turns a failed call into an exception naming it.
#pragma once

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "usrt/kinematics.hpp"

namespace usrt {

struct SimulationStats;

// throws std::runtime_error "<call> failed: <IDA flag name>"
[[noreturn]] void ida_fail(const char* call, int flag);
inline void ida_check(const char* call, int flag) {
  if (flag < 0) ida_fail(call, flag);
}

// whether every entry is finite, for the callbacks' return codes: x * 0 is 0 for finite x
// and NaN otherwise, so sums decide (four of them, to pipeline: a fifth of the time of
// Eigen's allFinite on IDA's matrices)
inline bool all_finite(const double* x, long n) {
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  const long blocks = n / 4;
  for (long k = 0; k < blocks; ++k, x += 4) {
    a += x[0] * 0.0;
    b += x[1] * 0.0;
    c += x[2] * 0.0;
    d += x[3] * 0.0;
  }
  for (long r = 0; r < n % 4; ++r) a += x[r] * 0.0;
  return a + b + c + d == 0.0;
}

struct IdaHandles {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, yp = nullptr, id = nullptr;
  N_Vector dense = nullptr;  // y at an output time, from IDAGetDky
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  int n = 0;

  // y of `size` whose first `kinematic` residuals are q' - v = 0 (newton_linear_solver.hpp)
  IdaHandles(int size, int kinematic);
  ~IdaHandles();
  IdaHandles(const IdaHandles&) = delete;
  IdaHandles& operator=(const IdaHandles&) = delete;
  double* y_data() { return N_VGetArrayPointer(y); }
  double* yp_data() { return N_VGetArrayPointer(yp); }

  // IDAInit from (y, y') at t0 with the first `differential` components differential and
  // the rest algebraic (excluded from the error test), the dense Newton solver with `jac`,
  // and `user` passed to both callbacks.
  void init(IDAResFn residual, IDALsJacFn jac, void* user, double t0, const VectorX& y0, const VectorX& yp0,
            int differential, double rtol, double atol, long max_steps);

  // IDA's counters since the last IDAInit / IDAReInit, added to stats
  void add_counters(SimulationStats& stats) const;
};

}  // namespace usrt
