// The tail on a floating body (docs/model.md section 8): a free rigid body -- mass m_b, inertia
// I_b about its COM, COM at r_b, both in base axes -- that carries the tail, in flight (no
// contact). The body's six degrees of freedom join the tail's DAE (dynamics.hpp) after
// y = (q, v, T):
//   orientation    quaternion w, x, y, z of R_b (world <- base)   4, differential
//   Omega          the body's angular velocity, base axes          3, differential
//   position       p_b, o_1 in the world                           3, differential
//   velocity       u = p_b', world axes                            3, differential
//   acceleration   A - g_b, o_1's acceleration less gravity's,     3, algebraic
//                  base axes
// The rows are written in the frame that falls freely with gravity, where gravity leaves
// every load: the tail's rows see g_b = 0 and the base's spatial motion V_0 = [Omega; 0],
// A_0 = [Omega'; A - g_b]; the body's Newton-Euler rows balance its own inertia against the
// tail's wrench (body_wrench.hpp, less its weight, which falls with it):
//   q' - 1/2 q (x) (0, Omega) + kappa (|q|^2 - 1) q = 0       (norm kept at 1: |q|^2 - 1 decays at 2 kappa)
//   [inertia_moment; inertia_force] - (I_0 A_0 + V_0 x* I_0 V_0) = 0     (I_0: the body about o_1)
//   p' - u = 0,   u' - R_b(q / |q|) (A - g_b) - g_world = 0.
// The orientation is the quaternion, used normalised, so no attitude is singular; the
// stabilising term holds its norm at 1 to the integration error, and each restart
// normalises it. The Jacobian is analytic: the tail's base columns come from
// inertia_derivatives.hpp.
#pragma once

#include "usrt/inertia_derivatives.hpp"
#include "usrt/model.hpp"
#include "usrt/spatial.hpp"

namespace usrt {

struct Body {
  double mass = 0;                                      // kg
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();    // kg m^2, about the body's COM, base axes
  Eigen::Vector3d com = Eigen::Vector3d::Zero();        // m, base axes, from o_1
  // Throws std::invalid_argument unless mass > 0 and inertia is symmetric positive definite
  // (the triangle inequality of a rigid body's principal moments included), all finite.
  void validate() const;
};

// The body's pose and twist: those of the base frame.
struct BodyState {
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // R_b, world <- base
  Eigen::Vector3d position = Eigen::Vector3d::Zero();                // m, o_1 in the world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();                // m/s, of o_1, world axes
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();        // rad/s, base axes
};

class FloatingBody {
 public:
  static constexpr int kStates = 16;
  static constexpr double kNormRate = 10.0;  // kappa, 1/s
  // the unknowns' offsets within the body's block
  static constexpr int kOrientation = 0, kOmega = 4, kPosition = 7, kVelocity = 10, kAcceleration = 13;
  // the rows': quaternion (4), Newton-Euler [moment; force] (6), position (3), velocity (3)
  static constexpr int kRowOrientation = 0, kRowMotion = 4, kRowPosition = 10, kRowVelocity = 13;

  // the body's block starts at y[offset]
  FloatingBody(const TailModel& model, const Body& body, int offset);

  int offset() const { return offset_; }
  const Body& body() const { return body_; }

  // the body's state written into y (the acceleration left as it is)
  void put(const BodyState& s, Eigen::Ref<VectorX> y) const;
  BodyState get(const Eigen::Ref<const VectorX>& y) const;

  // the tail's view of the base, from y and y': Omega, Omega', A - g_b, and g_b = 0
  void set_base(const VectorX& y, const VectorX& yp, BaseState& base) const;

  // The rates of the orientation, position and velocity that their rows give, into y', from
  // y (Omega, u, A - g_b).
  void rates(const VectorX& y, Eigen::Ref<VectorX> yp) const;

  // The body's rows of F; needs the tail's rows evaluated (forward_acceleration) at (y, y').
  void residual(const TailData& data, const VectorX& y, const VectorX& yp, Eigen::Ref<VectorX> F) const;

  // Its part of dF/dy + cj dF/dy': the tail's joint rows (from row nq) in Omega, Omega' and
  // A - g_b, and the body's rows; d_dyp receives dF/dy' of the same entries.
  void jacobian(const TailModel& model, const BaseDerivatives& d, const VectorX& y, double cj,
                Eigen::Ref<MatrixX> jac, Eigen::Ref<MatrixX> d_dyp) const;

  // The mass matrix of the tail and body in (v, A_0) (nq + 6): [M, C^T; C, Ic + I_0] with C
  // the coupling; and the bias of the body's rows at zero accelerations, I_0 A_0 = 0:
  // V_0 x* I_0 V_0 - [inertia_moment; inertia_force].
  void mass_matrix(const MatrixX& M, const BaseDerivatives& d, MatrixX& out) const;
  spatial::Vector6 bias(const TailData& data) const;

 private:
  Body body_;
  spatial::Matrix6 inertia_;  // I_0, about o_1
  double g_ = 0;
  int offset_ = 0;
};

}  // namespace usrt
