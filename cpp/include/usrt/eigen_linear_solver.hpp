// A SUNDIALS direct linear solver backed by Eigen's partial-pivoting LU, for IDA's
// dense Newton systems: the same factorisation as SUNDIALS' dense solver, with Eigen's
// vectorised kernels (the 36 x 36 solves of the tail are most of an IDA step otherwise).
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

namespace usrt {

// A new solver for n x n SUNDenseMatrix systems; free with SUNLinSolFree.
SUNLinearSolver eigen_dense_linear_solver(int n, SUNContext ctx);

}  // namespace usrt
