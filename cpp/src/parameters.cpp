#include "usrt/parameters.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace usrt {
namespace {

[[noreturn]] void fail(const std::string& field, const std::string& why) {
  throw std::invalid_argument("Parameters." + field + ": " + why);
}

std::string show(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

void check_finite(const std::string& field, double v) {
  if (!std::isfinite(v)) fail(field, "value " + show(v) + " is not finite");
}

void check_positive(const std::string& field, double v) {
  check_finite(field, v);
  if (!(v > 0.0)) fail(field, "must be > 0, got " + show(v));
}

void check_nonnegative(const std::string& field, double v) {
  check_finite(field, v);
  if (v < 0.0) fail(field, "must be >= 0, got " + show(v));
}

std::string at(const std::string& field, std::size_t i) { return field + "[" + std::to_string(i) + "]"; }

template <class Check>
void check_per_link(const std::string& field, const std::vector<double>& v, std::size_t n, Check check) {
  if (v.size() != n)
    fail(field, "expected " + std::to_string(n) + " values (one per link; mass gives the number of links), got " +
                    std::to_string(v.size()));
  for (std::size_t i = 0; i < n; ++i) check(at(field, i), v[i]);
}

}  // namespace

double Parameters::default_k_cp() {
  const double E = 210e9, G = 80e9, I_w = 2.13e-12, n_turns = 2.7, r = 8.06e-3;
  return 2.0 * E * G * I_w / (3.14159265358979323846 * n_turns * r * (E + 2.0 * G));
}

void Parameters::validate() const {
  check_positive("l_j2j", l_j2j);
  check_positive("l_h2h0", l_h2h0);
  check_positive("l_j2d", l_j2d);
  check_positive("l_j2c", l_j2c);
  check_nonnegative("l_d2j0", l_d2j0);
  check_positive("r_hl", r_hl);

  if (mass.empty()) fail("mass", "needs at least one link");
  const std::size_t n = mass.size();
  check_per_link("mass", mass, n, check_positive);
  if (inertia.size() != n)
    fail("inertia", "expected " + std::to_string(n) + " rows (one per link; mass gives the number of links), got " +
                        std::to_string(inertia.size()));
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) check_positive(at("inertia", i) + "[" + std::to_string(a) + "]", inertia[i][a]);
  check_nonnegative("g", g);

  for (int a = 0; a < 3; ++a) {
    check_finite("p1[" + std::to_string(a) + "]", p1[a]);
    check_finite("p2[" + std::to_string(a) + "]", p2[a]);
  }
  check_positive("l_spg0", l_spg0);
  check_finite("f_spg0", f_spg0);
  check_per_link("k_ex", k_ex, n, check_finite);
  check_per_link("k_cp", k_cp, n, check_nonnegative);
  check_per_link("c_dmp", c_dmp, n, check_nonnegative);

  check_finite("beta_lim", beta_lim);
  if (!(beta_lim > 0.0 && beta_lim < 0.5 * 3.14159265358979323846))
    fail("beta_lim", "must lie in (0, pi/2) rad, got " + show(beta_lim));
  check_nonnegative("k0", k0);
  check_nonnegative("c1", c1);
  check_nonnegative("kp", kp);
  check_nonnegative("kv", kv);

  check_nonnegative("mu_cable", mu_cable);
  check_positive("v_eps", v_eps);

  if (tie_off.empty()) fail("tie_off", "needs at least one segment");
  for (std::size_t k = 0; k < tie_off.size(); ++k) {
    const int prev = k == 0 ? 0 : tie_off[k - 1];
    if (tie_off[k] <= prev || tie_off[k] > static_cast<int>(n))
      fail(at("tie_off", k), "disk indices must increase within 1.." + std::to_string(n) + ", got " +
                                 std::to_string(tie_off[k]));
  }
}

}  // namespace usrt
