// TailModel: the constant description of a tail, derived once from Parameters.
// TailData: the scratchpad the pipeline (forward.hpp) writes into, sized from a model (the
// model/data split of Pinocchio and MuJoCo). Every field says its shape, its units and the
// stage that fills it; `valid` records which stages hold for the data's current state, and
// each consumer checks the stages it reads (require). Per-body arrays have n+1 entries with
// index 0 body 0 (the module); per-joint and per-subsegment arrays have n+1 entries with
// index 0 unused. Global frame = the base frame (docs/model.md section 1); its own motion, when
// the base moves, is TailData::base (docs/model.md section 8).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "usrt/parameters.hpp"
#include "usrt/subsegment.hpp"

namespace usrt {

using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;

constexpr int kCablesPerSegment = 3;

struct TailModel {
  explicit TailModel(const Parameters& params);  // validates params

  Parameters params;
  int n = 0;          // number of links (and joints)
  int nq = 0;         // 2n generalised coordinates (phi_1..phi_n, theta_1..theta_n)
  int n_segments = 0;
  std::vector<int> seg_end;               // last subsegment (= tie-off disk) of each segment, 1-based
  std::vector<SubsegmentGeometry> sub;    // [1..n] frame-(i-1) geometry of subsegment i
  std::array<Eigen::Vector3d, kCablesPerSegment> hole_dir;  // (cos a_j, sin a_j, 0)
  std::vector<Eigen::Matrix3d> inertia_body;                 // [1..n] diag(Ixx, Iyy, Izz), kg m^2

  int phi(int i) const { return i - 1; }        // q index of phi_i, i = 1..n
  int theta(int i) const { return n + i - 1; }  // q index of theta_i
};

// The stages of the pipeline, as bits of TailData::valid. A stage function sets its bit and
// clears those of the stages after it.
namespace stage {
constexpr unsigned angles = 1u << 0;        // joint_trig: q and trig
constexpr unsigned kinematics = 1u << 1;    // forward_kinematics: the chain and its subtree sums
constexpr unsigned position = 1u << 2;      // forward_position: the subsegments (chords, springs, stop)
constexpr unsigned derivatives = 1u << 3;   // forward_position with derivatives: their 2 x 2 Hessians
constexpr unsigned velocity = 1u << 4;      // forward_velocity: qd and the body angular velocities
constexpr unsigned acceleration = 1u << 5;  // forward_acceleration: qdd, Newton-Euler, the inertia rows
constexpr unsigned friction = 1u << 6;      // forward_cable_friction: wrap angles and chord-tension gains
}  // namespace stage

// The three cable chords of a subsegment (cables.hpp), cable j = 0..2.
struct ChordState {
  std::array<double, 3> ell{};                  // m, chord length ell_{i,j}              [position]
  std::array<Vector2, 3> dell;                  // m/rad, d ell / d(phi_i, theta_i)        [position]
  std::array<Matrix2, 3> hell;                  // m/rad^2, d^2 ell / d(phi_i, theta_i)^2  [derivatives]
  std::array<Eigen::Vector3d, 3> hole_rotated;  // m, Q_i p_j: disk i's holes in frame i-1, from o_i [position]
};

// A load local to joint i, as its generalised force on (phi_i, theta_i).
struct LocalLoad {
  Vector2 force = Vector2::Zero();      // N m                                    [position]
  Matrix2 stiffness = Matrix2::Zero();  // N m/rad, d force / d(phi_i, theta_i)   [derivatives]
};

// The extension spring of a subsegment (extension_spring.hpp).
struct ExtensionSpringState : LocalLoad {
  double length = 0;                  // m, anchor distance L_i     [position]
  Vector2 dlength = Vector2::Zero();  // m/rad, d L_i / d(phi_i, theta_i) [position]
};

// Everything internal to subsegment i, at (phi_i, theta_i).
struct SubsegmentState {
  ChordState chords;
  double beta = 0;                  // rad, bend angle beta_i          [position]
  ExtensionSpringState extension;   // extension_spring.hpp
  LocalLoad compression;            // compression_spring.hpp
  LocalLoad stop;                   // joint_stop.hpp, the elastic part (its damping is in damping.hpp)
};

// The capstan friction of the cables (cable_friction.hpp), at a shape and the cables' rates.
// A chord's gain is its tension over the cable's tie-off tension.
struct CableFrictionState {
  std::vector<std::array<double, 3>> psi;          // [0..n-1] rad, wrap angle of cable j at disk i
  std::vector<std::array<Vector2, 3>> dpsi_below;  // [0..n-1] d psi_{i,j} / d(phi_i, theta_i) (0 at disk 0) [gradients]
  std::vector<std::array<Vector2, 3>> dpsi_above;  // [0..n-1] d psi_{i,j} / d(phi_{i+1}, theta_{i+1})
  MatrixX rate;      // 3 x n_segments, m/s, the cable rates the sliding directions come from
  MatrixX sliding;   // 3 x n_segments, s_{j,k} = -tanh(rate / v_eps)
  MatrixX dsliding;  // 3 x n_segments, s/m, d s / d rate
  MatrixX wrap;      // (3 n_segments) x (n+1), rad, column i: sum of the wrap angles from disk i to the tie-off
  MatrixX gain;      // (3 n_segments) x (n+1), column i >= 1: subsegment i's chord, column 0: the motor
  std::vector<int> cables;  // per segment, bit j: cable j's wrap and gain rows hold (slack ones' may not)
  bool gradients = false;  // dpsi_below and dpsi_above hold for psi
  bool motor = true;       // psi at disk 0, wrap and gain column 0 hold (the motor's; disk 0's gradients with them)
};

// The base's motion as the links see it (docs/model.md section 8), base axes: an input of the
// pipeline like q, kept until changed; the level, still base by default.
struct BaseState {
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();               // m/s^2, g_b = R_b^T (-g e_x)
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();      // rad/s, Omega
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();  // rad/s^2, Omega'
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();          // m/s^2, A = R_b^T p_b'' at o_1
};

// The level, still base: g_b = -g e_x, no motion.
BaseState level_base(const TailModel& model);

struct TailData {
  explicit TailData(const TailModel& model);

  unsigned valid = 0;  // stage bits that hold

  // the base's motion, set before the stages that read it: forward_velocity (Omega),
  // forward_acceleration (the rest), the gravity loads (g_b), inertia_derivatives.hpp
  BaseState base;

  // [angles] joint_trig, forward_kinematics
  VectorX q;                       // nq, rad
  std::vector<JointTrig> trig;     // [1..n] cos, sin of phi_i, theta_i

  // [kinematics] forward_kinematics: global frame, m
  std::vector<Eigen::Matrix3d> R;    // [0..n] rotation of body i (global <- body)
  std::vector<Eigen::Vector3d> o;    // [1..n] joint centres (o[1] = 0)
  std::vector<Eigen::Vector3d> d;    // [0..n] disk centres
  std::vector<Eigen::Vector3d> c;    // [1..n] centres of mass
  std::vector<Eigen::Vector3d> rho;  // [1..n] pitch axes R_{i-1} e_y (unit)
  std::vector<Eigen::Vector3d> gam;  // [1..n] yaw axes R_i e_x (unit)
  std::vector<double> subtree_mass;            // [1..n+1] kg, sum of m_j over j >= i ([n+1] = 0)
  std::vector<Eigen::Vector3d> subtree_first;  // [1..n+1] kg m, sum of m_j c_j over j >= i

  // [position] forward_position
  std::vector<SubsegmentState> sub;  // [1..n]

  // [velocity] forward_velocity
  VectorX qd;                          // nq, rad/s
  std::vector<Eigen::Vector3d> omega;  // [0..n] rad/s, absolute body angular velocities (omega[0]: the base's Omega)

  // [friction] forward_cable_friction (cable_friction.hpp), after [position]
  CableFrictionState friction;

  // [acceleration] forward_acceleration (recursive Newton-Euler, inertia.hpp)
  VectorX qdd;                          // nq, rad/s^2
  std::vector<Eigen::Vector3d> alpha;   // [0..n] rad/s^2, absolute body angular accelerations (alpha[0]: the base's)
  std::vector<Eigen::Vector3d> acc_o;   // [1..n] m/s^2, absolute joint-centre accelerations (acc_o[1]: the base's A)
  VectorX inertia;                      // nq, N m, inertia rows rho_i, gamma_i . M_inr,i = -(M qdd + h)
  Eigen::Vector3d inertia_force;        // N, d'Alembert force of the tail, sum_j -m_j a_j (a_j absolute)
  Eigen::Vector3d inertia_moment;       // N m, its moment about o_1, sum_j N_j + c_j x F_j (body_wrench.hpp)

  // mass_matrix (composite rigid bodies), after [kinematics]
  std::vector<Eigen::Matrix3d> subtree_second;  // [1..n+1] kg m^2, sum of m_j c_j c_j^T over j >= i
  std::vector<Eigen::Matrix3d> subtree_rot;     // [1..n+1] kg m^2, sum of R_j I_j R_j^T over j >= i
};

// A load local to each joint (load(data.sub[i]) is its LocalLoad): its rows added to out
// (nq), and with add_local_stiffness its 2 x 2 blocks of d rows / dq added to out (nq x nq).
template <class Load>
void add_local_forces(const TailModel& model, const TailData& data, Load load, Eigen::Ref<VectorX> out) {
  for (int i = 1; i <= model.n; ++i) {
    const Vector2& f = load(data.sub[i]).force;
    out[model.phi(i)] += f[0];
    out[model.theta(i)] += f[1];
  }
}
template <class Load>
void add_local_stiffness(const TailModel& model, const TailData& data, Load load, Eigen::Ref<MatrixX> out) {
  for (int i = 1; i <= model.n; ++i) {
    const Matrix2& K = load(data.sub[i]).stiffness;
    const int a = model.phi(i), b = model.theta(i);
    out(a, a) += K(0, 0);
    out(a, b) += K(0, 1);
    out(b, a) += K(1, 0);
    out(b, b) += K(1, 1);
  }
}

// Throws std::logic_error naming `who` unless every stage bit of `needed` holds.
[[noreturn]] void stage_error(const TailData& data, unsigned needed, const char* who);
inline void require(const TailData& data, unsigned needed, const char* who) {
  if ((data.valid & needed) != needed) stage_error(data, needed, who);
}

}  // namespace usrt
