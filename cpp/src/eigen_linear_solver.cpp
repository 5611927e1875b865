#include "usrt/eigen_linear_solver.hpp"

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/LU>

namespace usrt {

namespace {

struct Content {
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  int n = 0;
  sunindextype last_flag = 0;
};

Content* content(SUNLinearSolver S) { return static_cast<Content*>(S->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int initialize(SUNLinearSolver) { return SUNLS_SUCCESS; }

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content* c = content(S);
  const Eigen::Map<const Eigen::MatrixXd> a(SUNDenseMatrix_Data(A), c->n, c->n);  // column-major
  c->lu.compute(a);
  // a zero pivot: tell IDA the matrix is singular (it retries with a smaller step)
  const double smallest = c->lu.matrixLU().diagonal().cwiseAbs().minCoeff();
  c->last_flag = smallest == 0.0 ? 1 : 0;
  return smallest == 0.0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

int solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, realtype) {
  Content* c = content(S);
  Eigen::Map<Eigen::VectorXd> xv(N_VGetArrayPointer(x), c->n);
  xv = c->lu.solve(Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(b), c->n));
  c->last_flag = xv.allFinite() ? 0 : 1;
  return xv.allFinite() ? SUNLS_SUCCESS : SUNLS_PACKAGE_FAIL_REC;
}

sunindextype last_flag(SUNLinearSolver S) { return content(S)->last_flag; }

int free_solver(SUNLinearSolver S) {
  if (S == nullptr) return SUNLS_SUCCESS;
  delete content(S);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

}  // namespace

SUNLinearSolver eigen_dense_linear_solver(int n, SUNContext ctx) {
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (S == nullptr) return nullptr;
  S->ops->gettype = get_type;
  S->ops->getid = get_id;
  S->ops->initialize = initialize;
  S->ops->setup = setup;
  S->ops->solve = solve;
  S->ops->lastflag = last_flag;
  S->ops->free = free_solver;
  auto* c = new Content;
  c->n = n;
  c->lu = Eigen::PartialPivLU<Eigen::MatrixXd>(n);
  S->content = c;
  return S;
}

}  // namespace usrt
