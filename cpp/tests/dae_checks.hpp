// Shared checks of the DAE's Jacobian: against central differences of its residual, and
// re-formed for another cj against the one formed directly.
#pragma once

#include <string>
#include <vector>

#include "fixture.hpp"
#include "usrt/dynamics.hpp"

namespace usrt::test {

// dF/dy + cj dF/dy' of the DAE at (y, y') against central differences of its residual
inline void expect_jacobian_matches_differences(DaeModel& dae, const CableTargets& targets,
                                                const std::vector<int>& taut, const VectorX& y, const VectorX& yp,
                                                double cj, const std::string& what) {
  const int n = dae.size();
  MatrixX jac(n, n);
  dae.jacobian(taut, y, yp, cj, jac);
  auto F = [&](const VectorX& yy, const VectorX& ypp) {
    VectorX out(n);
    dae.residual(&targets, taut, yy, ypp, out);
    return out;
  };
  const MatrixX dy = central_difference([&](const VectorX& x) { return F(x, yp); }, y);
  const MatrixX dyp = central_difference([&](const VectorX& x) { return F(y, x); }, yp);
  EXPECT_TRUE(near(jac, dy + cj * dyp, 1e-6)) << what;
}

// the matrix re-formed for ``cj`` from the last Jacobian (at y, y') is the one jacobian() forms there
inline void expect_reformed_jacobian_is_direct(DaeModel& dae, const std::vector<int>& taut, const VectorX& y,
                                               const VectorX& yp, double cj, const std::string& what) {
  const int n = dae.size();
  MatrixX reformed(n, n), direct(n, n);
  dae.reform_jacobian(cj, reformed);
  dae.jacobian(taut, y, yp, cj, direct);
  EXPECT_TRUE(near(reformed, direct, 1e-9)) << what;
}

}  // namespace usrt::test
