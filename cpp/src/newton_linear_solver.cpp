#include "usrt/newton_linear_solver.hpp"

#include <cmath>
#include <vector>

#include "usrt/dense_lu.hpp"
#include "usrt/sundials_version.hpp"

namespace usrt {

namespace {

struct Content {
  int n = 0, nk = 0;
  bool reduced = false;         // the last setup eliminated the kinematic rows
  double cj = 0;                // their diagonal
  int m = 0;                    // unknowns factored: n - nk when reduced, else n
  std::vector<double> lu;       // m x m factors, column-major
  std::vector<int> piv;
  std::vector<double> coupling;  // (n - nk) x nk, A_q / cj, column-major
  std::vector<double> work;      // n
  sunindextype last_flag = 0;
};

Content* content(SUNLinearSolver S) { return static_cast<Content*>(S->content); }

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int initialize(SUNLinearSolver) { return sun::success; }

// rows i < nk equal cj e_i - e_(nk+i), with the same nonzero cj throughout
bool kinematic_rows(const double* a, int n, int nk, double& cj) {
  if (nk == 0 || 2 * nk > n) return false;
  cj = a[0];
  if (!(cj != 0.0) || !std::isfinite(cj)) return false;
  for (int j = 0; j < n; ++j) {
    const double* col = a + static_cast<long>(j) * n;
    for (int i = 0; i < nk; ++i) {
      const double expected = j == i ? cj : j == nk + i ? -1.0 : 0.0;
      if (col[i] != expected) return false;
    }
  }
  return true;
}

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content* c = content(S);
  const int n = c->n, nk = c->nk;
  const double* a = SUNDenseMatrix_Data(A);  // column-major
  c->reduced = kinematic_rows(a, n, nk, c->cj);
  if (c->reduced) {
    const int m = n - nk;
    c->m = m;
    // columns: v (with A_q / cj added), then the rest; rows nk.. of A
    for (int j = 0; j < m; ++j) {
      const double* src = a + static_cast<long>(nk + j) * n + nk;
      double* dst = c->lu.data() + static_cast<long>(j) * m;
      for (int i = 0; i < m; ++i) dst[i] = src[i];
    }
    const double inv_cj = 1.0 / c->cj;
    for (int j = 0; j < nk; ++j) {
      const double* src = a + static_cast<long>(j) * n + nk;
      double* dst = c->lu.data() + static_cast<long>(j) * m;
      double* cpl = c->coupling.data() + static_cast<long>(j) * m;
      for (int i = 0; i < m; ++i) {
        cpl[i] = src[i] * inv_cj;
        dst[i] += cpl[i];
      }
    }
  } else {
    c->m = n;
    for (long k = 0; k < static_cast<long>(n) * n; ++k) c->lu[k] = a[k];
  }
  // an exactly zero pivot: tell IDA the matrix is singular (it retries with a smaller step)
  const bool ok = dense_lu_factor(c->m, c->lu.data(), c->piv.data());
  c->last_flag = ok ? 0 : 1;
  return ok ? sun::success : SUNLS_LUFACT_FAIL;
}

int solve(SUNLinearSolver S, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  Content* c = content(S);
  const int n = c->n, nk = c->nk;
  const double* bv = N_VGetArrayPointer(b);
  double* xv = N_VGetArrayPointer(x);
  double* w = c->work.data();
  for (int i = 0; i < n; ++i) w[i] = bv[i];  // x may alias b
  if (c->reduced) {
    const int m = n - nk;
    double* rest = w + nk;  // b_rest - (A_q / cj) b_q, then (x_v, x_rest)
    for (int j = 0; j < nk; ++j) {
      const double* cpl = c->coupling.data() + static_cast<long>(j) * m;
      const double bq = w[j];
      for (int i = 0; i < m; ++i) rest[i] -= cpl[i] * bq;
    }
    dense_lu_solve(m, c->lu.data(), c->piv.data(), rest);
    const double inv_cj = 1.0 / c->cj;
    for (int i = 0; i < nk; ++i) w[i] = (w[i] + rest[i]) * inv_cj;
  } else {
    dense_lu_solve(n, c->lu.data(), c->piv.data(), w);
  }
  bool finite = true;
  for (int i = 0; i < n; ++i) {
    xv[i] = w[i];
    finite = finite && std::isfinite(w[i]);
  }
  c->last_flag = finite ? 0 : 1;
  return finite ? sun::success : SUNLS_PACKAGE_FAIL_REC;
}

sunindextype last_flag(SUNLinearSolver S) { return content(S)->last_flag; }

int free_solver(SUNLinearSolver S) {
  if (S == nullptr) return sun::success;
  delete content(S);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return sun::success;
}

}  // namespace

SUNLinearSolver newton_linear_solver(int n, int kinematic, SUNContext ctx) {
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
  c->nk = kinematic;
  c->lu.resize(static_cast<size_t>(n) * n);
  c->piv.resize(n);
  c->coupling.resize(static_cast<size_t>(n - kinematic > 0 ? n - kinematic : 0) * kinematic);
  c->work.resize(n);
  S->content = c;
  return S;
}

bool newton_linear_solver_reduced(SUNLinearSolver S) { return content(S)->reduced; }

}  // namespace usrt
