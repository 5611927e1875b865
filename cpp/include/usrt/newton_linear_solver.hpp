// A SUNDIALS direct linear solver for IDA's dense Newton systems
//   (dF/dy + cj dF/dy') x = b
// of a mechanical DAE whose first nk residuals are the kinematic rows q' - v = 0 of
// y = (q, v, rest). Those rows read cj x_q - x_v = b_q, so x_q = (b_q + x_v) / cj and
// the rest of the system shrinks to n - nk unknowns:
//   (A_v + A_q / cj) x_v + A_rest x_rest = b_rest - A_q b_q / cj,
// where A_q, A_v, A_rest are the lower rows' columns for q, v and the rest. On the tail
// (n = 30, nk = 12) that is an 18 x 18 factorisation instead of 30 x 30, a fifth of the
// work. A matrix whose leading rows do not have that form is factored whole.
#pragma once

#include "usrt/sundials_version.hpp"

namespace usrt {

// A new solver for n x n SUNDenseMatrix systems with `kinematic` leading rows (0: none);
// free with SUNLinSolFree.
SUNLinearSolver newton_linear_solver(int n, int kinematic, SUNContext ctx);

// whether the last setup eliminated the kinematic rows (for tests)
bool newton_linear_solver_reduced(SUNLinearSolver S);

}  // namespace usrt
