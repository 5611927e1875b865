#include "usrt/model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace usrt {

TailModel::TailModel(const Parameters& p) : params(p) {
  params.validate();
  n = params.n_links();
  nq = 2 * n;
  n_segments = params.n_segments();
  seg_end = params.tie_off;

  const double pi = 3.14159265358979323846;
  for (int j = 0; j < kCablesPerSegment; ++j) {
    const double a = pi + 2.0 * pi / 3.0 * j;  // alpha_j = 180 deg + 120 deg (j - 1)
    hole_dir[j] = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  }

  const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
  sub.resize(n + 1);
  inertia_body.resize(n + 1, Eigen::Matrix3d::Zero());
  for (int i = 1; i <= n; ++i) {
    // disk i-1 lies below joint i: by l_d2j0 for the module, by l_j2j - l_j2d for a link
    const double below = (i == 1) ? params.l_d2j0 : params.l_j2j - params.l_j2d;
    SubsegmentGeometry& g = sub[i];
    for (int j = 0; j < kCablesPerSegment; ++j) {
      g.hole_lower[j] = -below * ez + params.r_hl * hole_dir[j];
      g.hole_upper[j] = params.l_j2d * ez + params.r_hl * hole_dir[j];
    }
    g.anchor_lower = -below * ez + params.p1;
    g.anchor_upper = params.l_j2d * ez + params.p2;
    g.k_ex = params.k_ex[i - 1];
    g.l_spg0 = params.l_spg0;
    g.f_spg0 = params.f_spg0;
    g.k_cp = params.k_cp[i - 1];
    g.beta_lim = params.beta_lim;
    g.k0 = params.k0;
    g.c1 = params.c1;
    inertia_body[i] = params.inertia[i - 1].asDiagonal();
  }
}

BaseState level_base(const TailModel& model) {
  BaseState b;
  b.gravity = -model.params.g * Eigen::Vector3d::UnitX();
  return b;
}

TailData::TailData(const TailModel& m)
    : base(level_base(m)),
      q(VectorX::Zero(m.nq)),
      trig(m.n + 1),
      R(m.n + 1, Eigen::Matrix3d::Identity()),
      o(m.n + 1, Eigen::Vector3d::Zero()),
      d(m.n + 1, Eigen::Vector3d::Zero()),
      c(m.n + 1, Eigen::Vector3d::Zero()),
      rho(m.n + 1, Eigen::Vector3d::Zero()),
      gam(m.n + 1, Eigen::Vector3d::Zero()),
      subtree_mass(m.n + 2, 0.0),
      subtree_first(m.n + 2, Eigen::Vector3d::Zero()),
      sub(m.n + 1),
      qd(VectorX::Zero(m.nq)),
      omega(m.n + 1, Eigen::Vector3d::Zero()),
      qdd(VectorX::Zero(m.nq)),
      alpha(m.n + 1, Eigen::Vector3d::Zero()),
      acc_o(m.n + 1, Eigen::Vector3d::Zero()),
      inertia(VectorX::Zero(m.nq)),
      inertia_force(Eigen::Vector3d::Zero()),
      inertia_moment(Eigen::Vector3d::Zero()),
      subtree_second(m.n + 2, Eigen::Matrix3d::Zero()),
      subtree_rot(m.n + 2, Eigen::Matrix3d::Zero()) {
  CableFrictionState& f = friction;
  f.psi.assign(m.n, {0.0, 0.0, 0.0});
  f.dpsi_below.assign(m.n, {Vector2::Zero(), Vector2::Zero(), Vector2::Zero()});
  f.dpsi_above = f.dpsi_below;
  f.rate = f.sliding = f.dsliding = MatrixX::Zero(kCablesPerSegment, m.n_segments);
  // the sliding directions at rate 0, as forward_cable_friction would set them (it keeps them
  // while the rates stay)
  f.sliding.setConstant(-std::tanh(0.0));
  f.dsliding.setConstant(-1.0 / m.params.v_eps);
  f.wrap = MatrixX::Zero(kCablesPerSegment * m.n_segments, m.n + 1);
  f.gain = MatrixX::Ones(kCablesPerSegment * m.n_segments, m.n + 1);
  f.cables.assign(m.n_segments, (1 << kCablesPerSegment) - 1);
}

void stage_error(const TailData& data, unsigned needed, const char* who) {
  static const char* const names[] = {"joint_trig",       "forward_kinematics", "forward_position",
                                      "forward_position with derivatives", "forward_velocity",
                                      "forward_acceleration", "forward_cable_friction"};
  std::string missing;
  for (int b = 0; b < 7; ++b)
    if ((needed >> b & 1) && !(data.valid >> b & 1)) missing += std::string(missing.empty() ? "" : ", ") + names[b];
  throw std::logic_error(std::string(who) + ": needs " + missing + " first");
}

}  // namespace usrt
