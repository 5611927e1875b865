#include "usrt/ida_integrator.hpp"

#include <cmath>
#include <cstdlib>

#include "usrt/newton_linear_solver.hpp"
#include "usrt/serial_kernels.hpp"

namespace usrt {

void DaeSystem::reform_jacobian(double, Eigen::Ref<MatrixX>) {
  throw std::logic_error("reform_jacobian: this system keeps no Jacobian");
}

void DaeSystem::roots(double, const Eigen::Ref<const VectorX>&, double*) {
  throw std::logic_error("roots: this system has no root functions");
}

namespace {
// IDAGetReturnFlagName's name, whose string the caller frees
std::string flag_name(int flag) {
  char* name = IDAGetReturnFlagName(flag);
  std::string out = name != nullptr ? name : "IDA flag " + std::to_string(flag);
  std::free(name);
  return out;
}
void free_context(SUNContext c) { SUNContext_Free(&c); }
void free_solver(SUNLinearSolver s) { SUNLinSolFree(s); }
void free_memory(void* mem) { IDAFree(&mem); }
}  // namespace

// IDA's callbacks
struct IdaIntegrator::Shells {
  static IdaIntegrator& of(void* user) { return *static_cast<IdaIntegrator*>(user); }
  static void load(IdaIntegrator& s, N_Vector yy, N_Vector yp) {
    const int n = s.settings_.size;
    s.y_copy_ = Eigen::Map<const VectorX>(N_VGetArrayPointer(yy), n);
    s.yp_copy_ = Eigen::Map<const VectorX>(N_VGetArrayPointer(yp), n);
  }
  static int residual(sunrealtype t, N_Vector yy, N_Vector yp, N_Vector rr, void* user) {
    IdaIntegrator& s = of(user);
    try {
      load(s, yy, yp);
      Eigen::Map<VectorX> F(N_VGetArrayPointer(rr), s.settings_.size);
      s.system_.residual(t, s.y_copy_, s.yp_copy_, F);
      return all_finite(F.data(), F.size()) ? 0 : 1;
    } catch (...) {
      s.callback_error_ = std::current_exception();
      return -1;
    }
  }
  static int jacobian(sunrealtype t, sunrealtype cj, N_Vector yy, N_Vector yp, N_Vector, SUNMatrix J, void* user,
                      N_Vector, N_Vector, N_Vector) {
    IdaIntegrator& s = of(user);
    try {
      load(s, yy, yp);
      const int n = s.settings_.size;
      Eigen::Map<MatrixX> jac(SUNDenseMatrix_Data(J), n, n);  // column-major, like Eigen
      // IDA asks for a new matrix whenever cj has moved; dF/dy is re-evaluated only every
      // few steps, and at once when the last re-formed matrix was asked for again in the
      // same step (its Newton iteration failed)
      const long step = s.steps();
      const long reuse = s.settings_.jacobian_reuse_steps;
      if (reuse > 0 && s.jacobian_step_ >= 0 && step > s.reformed_step_ && step - s.jacobian_step_ < reuse) {
        s.system_.reform_jacobian(cj, jac);
        s.reformed_step_ = step;
        ++s.reformed_;
      } else {
        s.system_.jacobian(t, s.y_copy_, s.yp_copy_, cj, jac);
        s.jacobian_step_ = step;
        s.reformed_step_ = -1;
      }
      return all_finite(jac.data(), jac.size()) ? 0 : 1;
    } catch (...) {
      s.callback_error_ = std::current_exception();
      return -1;
    }
  }
  static int roots(sunrealtype t, N_Vector yy, N_Vector, sunrealtype* g, void* user) {
    IdaIntegrator& s = of(user);
    try {
      s.system_.roots(t, Eigen::Map<const VectorX>(N_VGetArrayPointer(yy), s.settings_.size), g);
      return 0;
    } catch (...) {
      s.callback_error_ = std::current_exception();
      return -1;
    }
  }
};

IdaIntegrator::IdaIntegrator(DaeSystem& system, const IdaSettings& settings, double t0, const VectorX& y0,
                             const VectorX& yp0)
    : system_(system),
      settings_(settings),
      t_(t0),
      ctx_(nullptr, free_context),
      y_(nullptr, N_VDestroy),
      yp_(nullptr, N_VDestroy),
      id_(nullptr, N_VDestroy),
      dense_(nullptr, N_VDestroy),
      dense_rate_(nullptr, N_VDestroy),
      A_(nullptr, SUNMatDestroy),
      solver_(nullptr, free_solver),
      mem_(nullptr, free_memory) {
  const int n = settings.size;
  if (y0.size() != n || yp0.size() != n) throw std::invalid_argument("IdaIntegrator: y0 and yp0 must have size entries");
  SUNContext ctx = nullptr;
  const int made = SUNContext_Create(sun::no_communicator, &ctx);
  if (made != 0 || ctx == nullptr) fail("SUNContext_Create", "error " + std::to_string(made), t0);
  ctx_.reset(ctx);
  const std::string no_memory = "NULL (out of memory)";
  auto vector = [&](Owned<N_Vector>& v) {
    v.reset(N_VNew_Serial(n, ctx));
    if (!v) fail("N_VNew_Serial", no_memory, t0);
    // IDA's vector arithmetic, fused, with the engine's own compiled loops; its clones inherit them
    install_serial_kernels(v.get());
  };
  vector(y_);
  vector(yp_);
  vector(id_);
  vector(dense_);
  vector(dense_rate_);
  A_.reset(SUNDenseMatrix(n, n, ctx));
  if (!A_) fail("SUNDenseMatrix", no_memory, t0);
  install_dense_zero(A_.get());
  solver_.reset(newton_linear_solver(n, settings.kinematic, ctx));
  if (!solver_) fail("newton_linear_solver", no_memory, t0);
  mem_.reset(IDACreate(ctx));
  if (!mem_) fail("IDACreate", no_memory, t0);

  y() = y0;
  yp() = yp0;
  Eigen::Map<VectorX> id(N_VGetArrayPointer(id_.get()), n);
  id.setOnes();
  for (const auto& [begin, end] : settings.algebraic) {
    if (begin < 0 || end > n || begin > end) throw std::invalid_argument("IdaIntegrator: an algebraic range outside y");
    id.segment(begin, end - begin).setZero();
  }
  void* mem = mem_.get();
  check("IDAInit", IDAInit(mem, &Shells::residual, t0, y_.get(), yp_.get()));
  check("IDASStolerances", IDASStolerances(mem, settings.rtol, settings.atol));
  check("IDASetUserData", IDASetUserData(mem, this));
  check("IDASetId", IDASetId(mem, id_.get()));
  check("IDASetSuppressAlg", IDASetSuppressAlg(mem, SUNTRUE));
  check("IDASetLinearSolver", IDASetLinearSolver(mem, solver_.get(), A_.get()));
  check("IDASetJacFn", IDASetJacFn(mem, &Shells::jacobian));
  check("IDASetMaxNumSteps", IDASetMaxNumSteps(mem, settings.max_steps));
  // a fresh Jacobian once cj (the BDF coefficient over the step) has moved 10 %, not IDA's
  // 25 %: through the tail's stiff transients after a switch the fresher Newton matrix saves
  // more iterations and error-test failures than its cost (benchmarks/run.py, the sweep)
  check("IDASetDeltaCjLSetup", IDASetDeltaCjLSetup(mem, 0.1));
  if (std::isfinite(settings.stop_time)) set_stop_time(settings.stop_time);
  if (settings.roots > 0) {
    check("IDARootInit", IDARootInit(mem, settings.roots, &Shells::roots));
    std::vector<int> direction(settings.roots, -1);
    check("IDASetRootDirection", IDASetRootDirection(mem, direction.data()));
    found_.assign(settings.roots, 0);
  }
}

IdaIntegrator::~IdaIntegrator() = default;

void IdaIntegrator::check(const char* call, int flag, double t) const {
  if (flag < 0) fail(call, flag_name(flag), t);
}

void IdaIntegrator::fail(const char* call, const std::string& name, double t) const {
  std::string what = std::string(call) + " failed at t = " + std::to_string(t) + ": " + name;
  if (callback_error_) {
    try {
      std::rethrow_exception(callback_error_);
    } catch (const std::exception& e) {
      what += " (" + std::string(e.what()) + ")";
    } catch (...) {
      what += " (a callback failed)";
    }
    callback_error_ = nullptr;
  }
  throw IdaError(what, call, name, t);
}

bool IdaIntegrator::step(double t_out, double& t_reached) {
  t_reached = t_;
  const int flag = IDASolve(mem_.get(), t_out, &t_reached, y_.get(), yp_.get(), IDA_ONE_STEP);
  check("IDASolve", flag, t_reached);
  t_ = t_reached;
  return flag == IDA_ROOT_RETURN;
}

double IdaIntegrator::advance(double t_out) {
  double reached = t_;
  const int flag = IDASolve(mem_.get(), t_out, &reached, y_.get(), yp_.get(), IDA_NORMAL);
  check("IDASolve", flag, reached);
  t_ = reached;
  return reached;
}

void IdaIntegrator::set_stop_time(double t) { check("IDASetStopTime", IDASetStopTime(mem_.get(), t)); }

Eigen::Map<const VectorX> IdaIntegrator::interpolate(double t) {
  check("IDAGetDky", IDAGetDky(mem_.get(), t, 0, dense_.get()));
  return Eigen::Map<const VectorX>(N_VGetArrayPointer(dense_.get()), settings_.size);
}

Eigen::Map<const VectorX> IdaIntegrator::interpolate_rate(double t) {
  check("IDAGetDky", IDAGetDky(mem_.get(), t, 1, dense_rate_.get()));
  return Eigen::Map<const VectorX>(N_VGetArrayPointer(dense_rate_.get()), settings_.size);
}

const std::vector<int>& IdaIntegrator::roots_found() {
  check("IDAGetRootInfo", IDAGetRootInfo(mem_.get(), found_.data()));
  return found_;
}

Eigen::Map<VectorX> IdaIntegrator::y() { return Eigen::Map<VectorX>(N_VGetArrayPointer(y_.get()), settings_.size); }
Eigen::Map<VectorX> IdaIntegrator::yp() { return Eigen::Map<VectorX>(N_VGetArrayPointer(yp_.get()), settings_.size); }

void IdaIntegrator::restart(double t, double first_step) {
  check("IDAReInit", IDAReInit(mem_.get(), t, y_.get(), yp_.get()));
  t_ = t;
  jacobian_step_ = reformed_step_ = -1;  // a new Jacobian after the restart
  reformed_ = 0;
  if (first_step > 0.0) check("IDASetInitStep", IDASetInitStep(mem_.get(), first_step));
}

double IdaIntegrator::last_step() const {
  double h = 0.0;
  check("IDAGetLastStep", IDAGetLastStep(mem_.get(), &h));
  return h;
}

long IdaIntegrator::steps() const {
  long n = 0;
  check("IDAGetNumSteps", IDAGetNumSteps(mem_.get(), &n));
  return n;
}

IntegratorStats IdaIntegrator::stats() const {
  IntegratorStats s;
  void* mem = mem_.get();
  auto counter = [&](const char* call, int (*get)(void*, long*), long& into) { check(call, get(mem, &into)); };
  counter("IDAGetNumSteps", IDAGetNumSteps, s.steps);
  counter("IDAGetNumResEvals", IDAGetNumResEvals, s.residual_evals);
  counter("IDAGetNumJacEvals", IDAGetNumJacEvals, s.matrix_setups);
  counter("IDAGetNumNonlinSolvIters", IDAGetNumNonlinSolvIters, s.nonlinear_iterations);
  counter("IDAGetNumErrTestFails", IDAGetNumErrTestFails, s.error_test_failures);
  counter("IDAGetNumNonlinSolvConvFails", IDAGetNumNonlinSolvConvFails, s.nonlinear_failures);
  s.jacobian_evals = s.matrix_setups - reformed_;  // IDA counts every matrix; the fresh ones are the rest
  return s;
}

}  // namespace usrt
