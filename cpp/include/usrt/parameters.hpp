// Physical parameters of a USRT (docs/model.md section 4). Plain value type: every
// quantity is settable, per link where the spec says per link; validate() is the
// single place that decides what a usable parameter set is.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace usrt {

struct Parameters {
  // geometry (docs/model.md section 2), metres
  double l_j2j = 0.080;   // joint i to joint i+1
  double l_h2h0 = 0.080;  // hole-to-hole distance at q = 0 (reference of delta)
  double l_j2d = 0.075;   // joint i to disk i centre
  double l_j2c = 0.072;   // joint i to link i centre of mass
  double l_d2j0 = 0.005;  // disk 0 centre to joint 1
  double r_hl = 0.0325;   // cable routing-hole radius

  // links: one entry per link; their common length is the number of links
  std::vector<double> mass = std::vector<double>(6, 0.075);  // kg
  std::vector<Eigen::Vector3d> inertia =                     // (Ixx, Iyy, Izz) about the COM, body frame, kg m^2
      std::vector<Eigen::Vector3d>(6, Eigen::Vector3d(43.021e-6, 44.337e-6, 28.548e-6));
  double g = 9.81;  // m/s^2, along -e_x

  // extension springs
  Eigen::Vector3d p1 = Eigen::Vector3d(0.030, 0.0, 0.005);    // anchor on disk i-1, disk i-1 frame
  Eigen::Vector3d p2 = Eigen::Vector3d(0.020, 0.0, -0.010);   // anchor on disk i, disk i frame
  double l_spg0 = 0.0381;  // unloaded length, m
  double f_spg0 = 0.0;     // pretension, N
  std::vector<double> k_ex{700.8, 527.7, 342.4, 279.6, 115.1, 0.0};  // N/m (negative: spring below the joint)

  // compression springs, damping, joint stops
  std::vector<double> k_cp = std::vector<double>(6, default_k_cp());  // N m/rad
  std::vector<double> c_dmp = std::vector<double>(6, 0.1);             // N m s/rad
  double beta_lim = 35.0 * 3.14159265358979323846 / 180.0;          // rad
  double k0 = 50.0;  // stop stiffness, N m/rad (assumed)
  double c1 = 5.0;   // stop damping slope, N m s/rad^2 (assumed)

  // constraint stabilisation of the dynamic model (assumed)
  double kp = 1e4;  // 1/s^2
  double kv = 200.0;  // 1/s

  // cable routing: segment k's three cables end at disk tie_off[k] (1-based, increasing)
  std::vector<int> tie_off{3, 6};

  // capstan friction of the cables in their routing holes (docs/model.md section 10)
  double mu_cable = 0.0;  // friction coefficient; 0: the frictionless cables of section 3
  double v_eps = 1e-3;    // m/s, cable speed over which the sliding direction turns (tanh)

  int n_links() const { return static_cast<int>(mass.size()); }
  int n_segments() const { return static_cast<int>(tie_off.size()); }

  // Throws std::invalid_argument naming the first offending field.
  void validate() const;

  // k_cp = 2 E G I_w / (pi n r (E + 2G)) for the spec's wire spring.
  static double default_k_cp();
};

}  // namespace usrt
