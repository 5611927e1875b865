// The tail's DAE in y = (q, v, T) (docs/model.md section 5): T holds all 3 n_segments tensions,
// [segment][cable]. This class holds the rows both cable models share -- the kinematic rows
// q' - v and the 2n joint equations with qdd = v' and the tensions of y -- and their
// Jacobian. The tension rows are the cable model's: the displacement constraints of the
// dynamic model (dynamics.hpp) or the elastic cables of the plant (elastic_plant.hpp), which
// read the stages these calls leave in data().
#pragma once

#include <vector>

#include "usrt/ida_integrator.hpp"
#include "usrt/inertia_derivatives.hpp"
#include "usrt/model.hpp"

namespace usrt {

class TailDae {
 public:
  explicit TailDae(const TailModel& model);

  int size() const { return 2 * model_.nq + cables(); }
  int cables() const { return kCablesPerSegment * model_.n_segments; }
  const TailModel& model() const { return model_; }

  // Rows [0, 2 nq) of F. Leaves data() at (q, v, v'): position, velocity and acceleration.
  void residual(const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F);

  // dF/dy + cj dF/dy' in rows [0, 2 nq); the rest of jac is zeroed for the cable model (and
  // a floating body) to fill. Leaves data() at (q, v): position with derivatives and
  // velocity; mass_matrix() and cable_jacobian() at q; with base, the derivatives a floating
  // base needs (inertia_derivatives.hpp).
  void jacobian(const VectorX& y, const VectorX& yp, double cj, Eigen::Ref<MatrixX> jac,
                BaseDerivatives* base = nullptr);

  const TailData& data() const { return data_; }
  TailData& data() { return data_; }
  const MatrixX& mass_matrix() const { return M_; }     // nq x nq, at the last jacobian()
  const MatrixX& cable_jacobian() const { return J_; }  // 3 n_segments x nq, at the last jacobian()

 private:
  const TailModel& model_;
  TailData data_;
  VectorX rows_;
  MatrixX K_, M_, J_, Jf_, d_dq_, d_dv_;
};

// IDA's settings for the DAE of `model`: its size, q and v differential and the tensions
// algebraic, the kinematic rows q' - v for the Newton solver.
IdaSettings tail_ida_settings(const TailModel& model, double rtol, double atol, long max_steps);

// The block system of the taut cables `rows` (indices 3k + j into J's rows)
//   [M J_t^T; J_t 0] [x; lambda] = [top; bottom]
// (no rows: M x = top). With J_top, its rows in the top right block (the chord tensions'
// J_f of cable friction). False if singular or not finite.
bool solve_constrained(const MatrixX& M, const MatrixX& J, const std::vector<int>& rows, const VectorX& top,
                       const VectorX& bottom, VectorX& x, VectorX& lambda, const MatrixX* J_top = nullptr);

}  // namespace usrt
