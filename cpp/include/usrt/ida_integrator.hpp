// One IDA integration of a DAE F(t, y, y') = 0 (BDF; the dense Newton systems solved by
// newton_linear_solver.hpp with the system's analytic Jacobian), shared by the dynamic model
// (simulator.hpp) and the elastic-cable plant (elastic_plant.hpp). Every SUNDIALS handle is
// owned here, made together and released together; every SUNDIALS flag is checked, and a
// failed call throws IdaError naming it. The system's callbacks run behind shells that let
// no exception into IDA's C code: a result with a NaN asks IDA for a smaller step
// (recoverable, 1), an exception stops the step (-1) and its message joins the IdaError of
// the call that was running.
#pragma once

#include <exception>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "usrt/model.hpp"
#include "usrt/sundials_version.hpp"

namespace usrt {

// What the integrator asks of a DAE. y and y' are copies of IDA's vectors.
class DaeSystem {
 public:
  virtual ~DaeSystem() = default;
  virtual void residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) = 0;
  // dF/dy + cj dF/dy' (size x size)
  virtual void jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> J) = 0;
  // The last jacobian() for a new cj, its dF/dy kept (a modified-Newton matrix); asked for
  // only when IdaSettings::jacobian_reuse_steps > 0.
  virtual void reform_jacobian(double cj, Eigen::Ref<MatrixX> J);
  // The IdaSettings::roots root functions at (t, y), into g.
  virtual void roots(double t, const Eigen::Ref<const VectorX>& y, double* g);
};

struct IdaSettings {
  int size = 0;            // unknowns
  // [begin, end) ranges of the algebraic unknowns (no error test); the others are differential
  std::vector<std::pair<int, int>> algebraic;
  int kinematic = 0;       // leading rows q' - v, eliminated from the Newton systems (newton_linear_solver.hpp)
  double rtol = 1e-6, atol = 1e-8;
  long max_steps = 500;    // IDA steps to one output (IDASetMaxNumSteps)
  int roots = 0;           // root functions; they are looked for as they fall (IDASetRootDirection -1)
  double stop_time = std::numeric_limits<double>::infinity();  // IDASetStopTime where finite
  // dF/dy kept for up to this many steps and re-formed for each new cj in between (0: a
  // fresh Jacobian whenever IDA asks); a re-formed matrix asked for again in the same step
  // (its Newton iteration failed) is replaced by a fresh one
  long jacobian_reuse_steps = 0;
};

// IDA's counters over an integration.
struct IntegratorStats {
  long steps = 0, residual_evals = 0, jacobian_evals = 0, nonlinear_iterations = 0, error_test_failures = 0,
       nonlinear_failures = 0;
  long matrix_setups = 0;  // Newton matrices factored: fresh Jacobians and ones re-formed for a new cj
};

// A SUNDIALS call that failed: its name, the flag's name and the time reached.
class IdaError : public std::runtime_error {
 public:
  IdaError(const std::string& what, std::string call, std::string flag, double t)
      : std::runtime_error(what), call(std::move(call)), flag(std::move(flag)), t(t) {}
  std::string call, flag;
  double t;
};

// Whether every entry is finite, for the callbacks' return codes: x * 0 is 0 for finite x
// and NaN otherwise, so sums decide (four of them, to pipeline: a fifth of the time of
// Eigen's allFinite on IDA's matrices).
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

class IdaIntegrator {
 public:
  // IDA ready at t0 from (y0, y0'), which must be consistent.
  IdaIntegrator(DaeSystem& system, const IdaSettings& settings, double t0, const VectorX& y0, const VectorX& yp0);
  ~IdaIntegrator();
  IdaIntegrator(const IdaIntegrator&) = delete;
  IdaIntegrator& operator=(const IdaIntegrator&) = delete;

  // One IDA step towards t_out (IDA_ONE_STEP); t_reached is where it ended. True at a root.
  bool step(double t_out, double& t_reached);
  // Integrate to t_out (IDA_NORMAL, within IdaSettings::max_steps steps); returns the time reached.
  double advance(double t_out);
  void set_stop_time(double t);

  // y at t within the last step, from IDA's interpolating polynomial (valid until the next call).
  Eigen::Map<const VectorX> interpolate(double t);
  // y' at t from the same polynomial (valid until the next call of this).
  Eigen::Map<const VectorX> interpolate_rate(double t);
  // After a root: which root functions reached zero (one entry each, nonzero: this one).
  const std::vector<int>& roots_found();
  // The state IDA holds: after a root the caller may change it, then restart().
  Eigen::Map<VectorX> y();
  Eigen::Map<VectorX> yp();
  // Continue from t with y(), yp() (IDAReInit), the first step first_step where > 0; the
  // counters start over.
  void restart(double t, double first_step);

  double last_step() const;
  // IDA's counters since the start or the last restart.
  IntegratorStats stats() const;

 private:
  struct Shells;
  template <class T>
  using Owned = std::unique_ptr<std::remove_pointer_t<T>, void (*)(T)>;
  [[noreturn]] void fail(const char* call, const std::string& flag, double t) const;
  void check(const char* call, int flag, double t) const;  // throws at a negative flag
  void check(const char* call, int flag) const { check(call, flag, t_); }
  long steps() const;

  DaeSystem& system_;
  IdaSettings settings_;
  double t_ = 0;  // where the last call left IDA
  Owned<SUNContext> ctx_;
  Owned<N_Vector> y_, yp_, id_, dense_, dense_rate_;
  Owned<SUNMatrix> A_;
  Owned<SUNLinearSolver> solver_;
  Owned<void*> mem_;
  VectorX y_copy_, yp_copy_;  // IDA's vectors as given to the system
  std::vector<int> found_;
  mutable std::exception_ptr callback_error_;  // what a callback threw, until a failure reports it
  long jacobian_step_ = -1, reformed_step_ = -1;  // IDA's step count at the last fresh and re-formed matrix
  long reformed_ = 0;                              // re-formed matrices since the start or restart
};

}  // namespace usrt
