// Capstan friction of the cables in their routing holes (docs/model.md section 10). Cable j bends
// through the hole of disk i by the wrap angle psi_{i,j} between its chords on either side,
// both pointing towards the motor (at disk 0 the cable leaves along -e_z to its motor). From
// the tie-off, where the chord carries the cable's tension T_{j,k}, the tension grows (or
// falls) by exp(s mu psi) across each hole:
//   T_{i,j,k} = T_{j,k} exp(s_{j,k} mu Psi_{i,j,k}),  Psi_{i,j,k} = sum_{m=i}^{end_k - 1} psi_{m,j},
// with i = 0 the motor's tension and s_{j,k} = -tanh(rate_{j,k} / v_eps) the sliding direction:
// a cable pulled in (rate < 0) is hardest to pull at the motor. Each subsegment's cable
// moment uses its chord tension, so the joint rows are -J_f^T T with J_f's row 3k + j holding
// gain_i d ell_{i,j} / dq_i: the frictionless -J^T T when every gain is 1.
//
// The wrap angles depend on the two joints beside their disk, so the rows' derivative in q
// couples joint i to the joints above it; with rates J(q) v (dynamics) the gains also depend
// on v and, through J, on q. The wrap angle is a cone at psi = 0 (a straight cable), where
// its gradient is taken as 0.
//
// mu_cable = 0 leaves every caller on the frictionless functions of cables.hpp: the same
// arithmetic, bit for bit.
#pragma once

#include "usrt/model.hpp"

namespace usrt {

inline bool has_cable_friction(const TailModel& model) { return model.params.mu_cable > 0.0; }

// delta' = J qd (3 x n_segments) from the chords; needs forward_position.
void cable_rates(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                 Eigen::Ref<MatrixX> rate);

// [friction]: wrap angles, the gains at the cable rates `rate` (3 x n_segments) and, with
// gradients, the wrap angles' gradients (what the derivatives below need); needs
// forward_position. Without the motor, the wrap angles at disk 0 and the gains' column 0 (what
// only the motor's tension needs, no joint row) are left for forward_motor_gains: the
// residuals' passes skip them. With tie-off tensions (3 x n_segments) and without gradients,
// only the cables that pull (T != 0) get their gains, and only the holes they run through
// their wrap angles (data.friction.cables says which); the functions below then take those
// tensions, or others zero where these are.
void forward_cable_friction(const TailModel& model, TailData& data, const Eigen::Ref<const MatrixX>& rate,
                            bool with_gradients = false, bool with_motor = true,
                            const Eigen::Ref<const MatrixX>* tensions = nullptr);

// The motor's gains (disk 0's wrap angles, column 0) after a [friction] without them, for the
// cables that have gains.
void forward_motor_gains(const TailModel& model, TailData& data);

// Joint rows of the chord tensions of tie-off tensions T (3 x n_segments) added to out;
// needs [friction].
void add_friction_cable_forces(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                               Eigen::Ref<VectorX> out);

// Their derivative in q at fixed T and fixed rates added to out (nq x nq); needs [friction]
// with gradients and forward_position with derivatives.
void add_friction_cable_stiffness(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                                  Eigen::Ref<MatrixX> out);

// With rates J(q) v (those of [friction] at data.qd): the rows' derivatives through the
// sliding directions added to dq and dv (nq x nq each); needs [friction], forward_position
// with derivatives and forward_velocity.
void add_friction_rate_derivatives(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                                   Eigen::Ref<MatrixX> dq, Eigen::Ref<MatrixX> dv);

// J_f (3 n_segments x nq): minus the rows' derivative in T, transposed; needs [friction] with
// every cable's gains.
void friction_cable_jacobian(const TailModel& model, const TailData& data, Eigen::Ref<MatrixX> Jf);

// T_mot (3 x n_segments), the motors' tensions; needs [friction] with the motor's gains.
void motor_tensions(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                    Eigen::Ref<MatrixX> out);

// T_mot at qd straight from the joints' trig values (joint_trig, or a later stage, at q) and
// the chords, for outputs: each motor's gain exp(s mu Psi_0) in one exponential, for the
// cables that pull (neither the rest of forward_position nor [friction] is run). With delta
// (3 x n_segments), every cable's displacement from the same chords too: those of
// cable_displacements_from_trig, bit for bit, so that an output sample walks its chords once.
void motor_tensions_from_trig(const TailModel& model, const TailData& data, const Eigen::Ref<const VectorX>& qd,
                              const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out, MatrixX* delta = nullptr);

// joint_trig at q, then motor_tensions_from_trig (data holds [angles] after it).
void motor_tensions_at(const TailModel& model, TailData& data, const Eigen::Ref<const VectorX>& q,
                       const Eigen::Ref<const VectorX>& qd, const Eigen::Ref<const MatrixX>& T, Eigen::Ref<MatrixX> out);

// Chord tensions ((3 n_segments) x n, row 3k + j, column i - 1: subsegment i; NaN beyond the
// cable's tie-off); needs [friction].
void chord_tensions(const TailModel& model, const TailData& data, const Eigen::Ref<const MatrixX>& T,
                    Eigen::Ref<MatrixX> out);

}  // namespace usrt
