// Every SUNDIALS handle of one IDA integration (context, state vectors, the dense matrix,
// the Eigen-backed linear solver, IDA's memory), created together and released together,
// and the flag check that turns a failed call into an exception naming it.
#pragma once

#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunmatrix/sunmatrix_dense.h>

namespace usrt {

// throws std::runtime_error "<call> failed: <IDA flag name>"
[[noreturn]] void ida_fail(const char* call, int flag);
inline void ida_check(const char* call, int flag) {
  if (flag < 0) ida_fail(call, flag);
}

struct IdaHandles {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr, yp = nullptr, id = nullptr;
  SUNMatrix A = nullptr;
  SUNLinearSolver LS = nullptr;
  void* mem = nullptr;
  int n = 0;

  explicit IdaHandles(int size);
  ~IdaHandles();
  IdaHandles(const IdaHandles&) = delete;
  IdaHandles& operator=(const IdaHandles&) = delete;
  double* y_data() { return N_VGetArrayPointer(y); }
  double* yp_data() { return N_VGetArrayPointer(yp); }
};

}  // namespace usrt
