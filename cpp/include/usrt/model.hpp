// TailModel: the constant description of a tail, derived once from Parameters.
// TailData: the scratchpad every algorithm writes into, sized from a model, so that
// no evaluation allocates (the model/data split of Pinocchio and MuJoCo).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "usrt/parameters.hpp"
#include "usrt/subsegment.hpp"

namespace usrt {

constexpr int kCablesPerSegment = 3;

struct TailModel {
  explicit TailModel(const Parameters& params);  // validates params

  Parameters params;
  int n = 0;          // number of links (and joints)
  int nq = 0;         // 2n generalised coordinates (phi_1..phi_n, theta_1..theta_n)
  int n_segments = 0;
  std::vector<int> seg_end;               // last subsegment (= tie-off disk) of each segment, 1-based
  std::vector<SubsegmentGeometry> sub;    // [1..n], index 0 unused: frame-(i-1) geometry of subsegment i
  std::array<Eigen::Vector3d, kCablesPerSegment> hole_dir;  // (cos a_j, sin a_j, 0)
  std::vector<Eigen::Matrix3d> inertia_body;                 // [1..n] diag(Ixx, Iyy, Izz)

  int phi(int i) const { return i - 1; }        // q index of phi_i, i = 1..n
  int theta(int i) const { return n + i - 1; }  // q index of theta_i
  // number of segments whose cables run through subsegment i
  int segments_through(int i) const {
    int c = 0;
    for (int e : seg_end) c += (e >= i);
    return c;
  }
};

// Sizes and filling stage of every field; index 0 is body 0 (the module) where a
// per-body array has n+1 entries.
struct TailData {
  explicit TailData(const TailModel& model);

  // forward_kinematics
  std::vector<Eigen::Matrix3d> R;    // [0..n] body rotations
  std::vector<Eigen::Vector3d> o;    // [1..n] joint centres (o[0] unused)
  std::vector<Eigen::Vector3d> d;    // [0..n] disk centres
  std::vector<Eigen::Vector3d> c;    // [1..n] centres of mass
  std::vector<Eigen::Vector3d> rho;  // [1..n] pitch axes R_{i-1} e_y
  std::vector<Eigen::Vector3d> gam;  // [1..n] yaw axes R_i e_x
  std::vector<JointTrig> trig;       // [1..n] cos, sin of phi_i, theta_i

  // evaluate_subsegments: per subsegment i in [1..n]
  std::vector<SubsegmentState> sub;

  // composite quantities (gravity_hessian, mass_matrix): per joint i, of bodies i..n
  std::vector<double> comp_mass;            // [1..n]
  std::vector<Eigen::Vector3d> comp_first;  // [1..n] sum m c
  std::vector<Eigen::Matrix3d> comp_second; // [1..n] sum m c c^T
  std::vector<Eigen::Matrix3d> comp_rot;    // [1..n] sum R I R^T

  // inertia_forces: velocities and accelerations of the recursion
  std::vector<Eigen::Vector3d> omega;  // [0..n]
  std::vector<Eigen::Vector3d> alpha;  // [0..n]
  std::vector<Eigen::Vector3d> acc_o;  // [1..n] joint-centre accelerations
};

}  // namespace usrt
