// The tail behind elastic cables: the plant of the closed-loop hardware-in-the-loop runs.
//
// A model variant of the engine: the cables are elastic, unilateral elements instead of
// the displacement constraints of docs/model.md section 5. For cable j of segment k, with
// u_jk(t) the length its motor has paid out (m; the same sign as delta: paying out
// lengthens the cable) and delta_jk(q) the displacement the shape asks for:
//
//   e_jk = delta_jk(q) - u_jk(t)                    elongation (m)
//   e'_jk = J_jk(q) v - u'_jk(t)
//   T_jk = max(0, k f(e) + c f'(e) e')              (a cable only pulls)
//   f(e) = 0 for e <= 0, e^2 / 2b for 0 < e < b, e - b/2 beyond; b = 2 T_toe / k
//
// f is the toe of a fibre rope: the tension grows from zero smoothly (C1) and reaches
// the linear law at T_toe, so that a cable that is just taut -- the follower of a pair,
// exactly at its length -- does not switch the force on and off at every step.
//
// and the tail obeys the joint equations with these tensions (the passive dynamics plus
// -J^T T, every cable of both segments). With cable friction (mu_cable > 0,
// cable_friction.hpp) T is the tie-off tension: the joint rows carry the chord tensions at
// the cables' rates J(q) v, and the motor pulls T through the holes' capstan gain
// (motor_tensions(), what a drive's torque holds). As a DAE in the y = (q, v, T) of tail_dae.hpp,
// with the tension rows T - T_elastic(q, v, t) = 0 (index 1), integrated by IDA
// (ida_integrator.hpp) with the analytic Jacobian. As k grows, delta(q) -> u(t) on every
// taut cable: the displacement-constrained model with delta_des = u.
//
// advance() integrates to t1 with u(t) between given knots: cubic Hermite when the rates
// u' at the knots are given, else linear; continued past the ends at their rates. IDA
// keeps its history from one call to the next, so with the rates given (u and u'
// continuous across calls) a co-simulation loop pays a few IDA steps a cycle.
#pragma once

#include <stdexcept>
#include <string>

#include "usrt/ida_integrator.hpp"
#include "usrt/simulator.hpp"
#include "usrt/tail_dae.hpp"

namespace usrt {

struct PlantOptions {
  double stiffness = 2.0e4;  // N/m, each cable (assumed: ~1 mm Dyneema over 0.3 m)
  double damping = 50.0;     // N s/m, each cable (assumed: near critical for a link on a cable)
  double toe_tension = 1.0;  // N where the toe ends (assumed; 0: a sharp kink)
  double toe_band() const { return 2.0 * toe_tension / stiffness; }  // m
  double rtol = 1e-6;
  double atol = 1e-8;
  long max_steps = 100000;   // IDA steps in one advance()
  void validate() const;
};

class ElasticCablePlant : private DaeSystem {
 public:
  ElasticCablePlant(const TailModel& model, PlantOptions options = {});
  ~ElasticCablePlant() override;
  ElasticCablePlant(const ElasticCablePlant&) = delete;
  ElasticCablePlant& operator=(const ElasticCablePlant&) = delete;

  // Start at t0 from (q0, v0) with the motors' paid-out lengths u0 (3 x n_segments, m)
  // held still.
  void reset(double t0, const VectorX& q0, const VectorX& v0, const MatrixX& u0);

  // Integrate to t1 > t(). knots (m, increasing, knots[0] <= t(), knots[m-1] >= t1) and
  // u (m x 3 n_segments, [segment][cable] per row): the paid-out lengths; du (the same
  // shape, m/s, or empty): their rates. Throws SimulationError (with an empty partial)
  // when IDA fails.
  void advance(double t1, const VectorX& knots, const MatrixX& u, const MatrixX& du = MatrixX());

  double t() const { return t_; }
  VectorX q() const;
  VectorX v() const;
  MatrixX tensions() const;  // 3 x n_segments, N, at the tie-offs
  // 3 x n_segments, N: what each motor pulls, the tie-off tension through the holes'
  // friction at the cables' rates J(q) v; tensions() itself without friction
  MatrixX motor_tensions();
  MatrixX elongations();     // 3 x n_segments, m (negative: slack)
  double elastic_energy();   // J stored in the cables: k times the integral of f(e)
  const IntegratorStats& stats() const { return stats_; }
  const PlantOptions& options() const { return options_; }

  // The DAE at t with the current knots: y = (q, v, T) of tail_dae.hpp, size dae_size()
  int dae_size() const { return dae_.size(); }
  void residual(double t, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) override;
  // dF/dy + cj dF/dy'; exact but where a cable is exactly at the kink of max(0, .)
  void jacobian(double t, const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac) override;

 private:
  // u and u' at t from the knots
  void inputs(double t);
  // T_elastic at data.qd with u_, du_ set, from the chords of forward_position (with their
  // derivatives when dT_dq and dT_dv, rows [segment][cable], are asked for)
  void elastic(const TailData& data, MatrixX& T, MatrixX* dT_dq, MatrixX* dT_dv);

  const TailModel& model_;
  PlantOptions options_;
  TailDae dae_;
  TailData data_;  // the plant's state between calls (elongations)
  VectorX knots_;
  MatrixX u_knots_, du_knots_;  // du_knots_ empty: linear
  int cursor_ = 0;
  MatrixX u_, du_, T_, delta_, J_;
  MatrixX dT_dq_, dT_dv_;
  double t_ = 0.0;
  IntegratorStats stats_;
  std::unique_ptr<IdaIntegrator> ida_;
};

}  // namespace usrt
