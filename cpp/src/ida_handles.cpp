#include "usrt/ida_handles.hpp"

#include <stdexcept>
#include <string>

#include "usrt/integrator.hpp"
#include "usrt/newton_linear_solver.hpp"
#include "usrt/serial_kernels.hpp"

namespace usrt {

void ida_fail(const char* call, int flag) {
  throw std::runtime_error(std::string(call) + " failed: " + IDAGetReturnFlagName(flag));
}

IdaHandles::IdaHandles(int size, int kinematic) : n(size) {
  ida_check("SUNContext_Create", SUNContext_Create(nullptr, &ctx));
  y = N_VNew_Serial(n, ctx);
  yp = N_VNew_Serial(n, ctx);
  id = N_VNew_Serial(n, ctx);
  dense = N_VNew_Serial(n, ctx);
  A = SUNDenseMatrix(n, n, ctx);
  if (!y || !yp || !id || !dense || !A) {
    this->~IdaHandles();
    throw std::runtime_error("SUNDIALS: out of memory");
  }
  // IDA's vector arithmetic, fused, with the engine's own compiled loops; its clones inherit them
  for (N_Vector v : {y, yp, id, dense}) install_serial_kernels(v);
  install_dense_zero(A);
  LS = newton_linear_solver(n, kinematic, ctx);
  mem = IDACreate(ctx);
  if (!LS || !mem) {
    this->~IdaHandles();
    throw std::runtime_error("SUNDIALS: out of memory");
  }
}

IdaHandles::~IdaHandles() {
  if (mem) IDAFree(&mem);
  if (LS) SUNLinSolFree(LS);
  if (A) SUNMatDestroy(A);
  if (dense) N_VDestroy(dense);
  if (id) N_VDestroy(id);
  if (yp) N_VDestroy(yp);
  if (y) N_VDestroy(y);
  if (ctx) SUNContext_Free(&ctx);
  mem = nullptr, LS = nullptr, A = nullptr, dense = id = yp = y = nullptr, ctx = nullptr;
}

void IdaHandles::init(IDAResFn residual, IDALsJacFn jac, void* user, double t0, const VectorX& y0,
                      const VectorX& yp0, int differential, double rtol, double atol, long max_steps) {
  Eigen::Map<VectorX>(y_data(), n) = y0;
  Eigen::Map<VectorX>(yp_data(), n) = yp0;
  Eigen::Map<VectorX> idv(N_VGetArrayPointer(id), n);
  idv.head(differential).setOnes();
  idv.tail(n - differential).setZero();
  ida_check("IDAInit", IDAInit(mem, residual, t0, y, yp));
  ida_check("IDASStolerances", IDASStolerances(mem, rtol, atol));
  ida_check("IDASetUserData", IDASetUserData(mem, user));
  ida_check("IDASetId", IDASetId(mem, id));
  ida_check("IDASetSuppressAlg", IDASetSuppressAlg(mem, SUNTRUE));
  ida_check("IDASetLinearSolver", IDASetLinearSolver(mem, LS, A));
  ida_check("IDASetJacFn", IDASetJacFn(mem, jac));
  ida_check("IDASetMaxNumSteps", IDASetMaxNumSteps(mem, max_steps));
  // a fresh Jacobian once cj (the BDF coefficient over the step) has moved 10 %, not
  // IDA's 25 %: through the tail's stiff transients after a switch the fresher Newton
  // matrix saves more iterations and error-test failures than its cost (reference sweep:
  // 1489 residuals and 1185 steps against 1761 and 1243)
  ida_check("IDASetDeltaCjLSetup", IDASetDeltaCjLSetup(mem, 0.1));
}

void IdaHandles::add_counters(SimulationStats& stats) const {
  long x = 0;
  IDAGetNumSteps(mem, &x), stats.steps += x;
  IDAGetNumResEvals(mem, &x), stats.residual_evals += x;
  IDAGetNumJacEvals(mem, &x), stats.jacobian_evals += x, stats.matrix_setups += x;
  IDAGetNumNonlinSolvIters(mem, &x), stats.nonlinear_iterations += x;
  IDAGetNumErrTestFails(mem, &x), stats.error_test_failures += x;
  IDAGetNumNonlinSolvConvFails(mem, &x), stats.nonlinear_failures += x;
}

}  // namespace usrt
