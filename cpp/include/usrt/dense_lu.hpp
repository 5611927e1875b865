// In-place LU with partial pivoting of a small column-major matrix, and its solve.
// For the 10-40 unknowns of IDA's Newton systems a plain right-looking loop is about
// twice as fast as Eigen's PartialPivLU, whose blocked path is tuned for large matrices;
// columns are taken two at a time so that each pass over the trailing ones does twice
// the work.
#pragma once

#include <cmath>
#include <utility>

namespace usrt {

namespace detail {
// step k of the factorisation once column k is up to date: the pivot (rows swapped
// across the whole matrix), then the multipliers below it. False at a zero pivot.
inline bool lu_pivot(int n, double* a, int* piv, int k) {
  double* col = a + static_cast<long>(k) * n;
  int p = k;
  double best = std::abs(col[k]);
  for (int i = k + 1; i < n; ++i)
    if (std::abs(col[i]) > best) best = std::abs(col[i]), p = i;
  piv[k] = p;
  if (best == 0.0) return false;
  if (p != k)
    for (int j = 0; j < n; ++j) std::swap(a[static_cast<long>(j) * n + k], a[static_cast<long>(j) * n + p]);
  const double inv = 1.0 / col[k];
  for (int i = k + 1; i < n; ++i) col[i] *= inv;
  return true;
}
}  // namespace detail

// a (n x n, leading dimension n) becomes L (unit diagonal, below) and U; piv[k] is the
// row swapped with row k at step k. False at an exactly zero pivot (a left partly factored).
inline bool dense_lu_factor(int n, double* a, int* piv) {
  int k = 0;
  for (; k + 1 < n; k += 2) {
    double* c0 = a + static_cast<long>(k) * n;
    double* c1 = c0 + n;
    if (!detail::lu_pivot(n, a, piv, k)) return false;
    const double f = c1[k];
    for (int i = k + 1; i < n; ++i) c1[i] -= f * c0[i];
    if (!detail::lu_pivot(n, a, piv, k + 1)) return false;
    for (int j = k + 2; j < n; ++j) {  // rank-2 update of the trailing columns
      double* cj = a + static_cast<long>(j) * n;
      const double f0 = cj[k];
      const double f1 = cj[k + 1] - f0 * c0[k + 1];
      cj[k + 1] = f1;
      for (int i = k + 2; i < n; ++i) cj[i] -= f0 * c0[i] + f1 * c1[i];
    }
  }
  return k == n || detail::lu_pivot(n, a, piv, k);
}

// b becomes the solution of A x = b, from dense_lu_factor's a and piv
inline void dense_lu_solve(int n, const double* lu, const int* piv, double* b) {
  for (int k = 0; k < n; ++k)
    if (piv[k] != k) std::swap(b[k], b[piv[k]]);
  // L y = b, two columns at a time
  int j = 0;
  for (; j + 1 < n; j += 2) {
    const double* c0 = lu + static_cast<long>(j) * n;
    const double* c1 = c0 + n;
    const double x0 = b[j], x1 = b[j + 1] - x0 * c0[j + 1];
    b[j + 1] = x1;
    for (int i = j + 2; i < n; ++i) b[i] -= x0 * c0[i] + x1 * c1[i];
  }
  // U x = y, two columns at a time from the last
  j = n - 1;
  for (; j >= 1; j -= 2) {
    const double* c1 = lu + static_cast<long>(j) * n;
    const double* c0 = c1 - n;
    const double x1 = b[j] / c1[j];
    const double x0 = (b[j - 1] - x1 * c1[j - 1]) / c0[j - 1];
    b[j] = x1;
    b[j - 1] = x0;
    for (int i = 0; i < j - 1; ++i) b[i] -= x1 * c1[i] + x0 * c0[i];
  }
  if (j == 0) b[0] /= lu[0];
}

}  // namespace usrt
