// In-place LU with partial pivoting of a small column-major matrix, and its solve.
// For the 10-40 unknowns of IDA's Newton systems a plain right-looking loop is about
// twice as fast as Eigen's PartialPivLU, whose blocked path is tuned for large matrices.
#pragma once

#include <cmath>
#include <utility>

namespace usrt {

// a (n x n, leading dimension n) becomes L (unit diagonal, below) and U; piv[k] is the
// row swapped with row k at step k. False at an exactly zero pivot (a left partly factored).
inline bool dense_lu_factor(int n, double* a, int* piv) {
  for (int k = 0; k < n; ++k) {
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
    for (int j = k + 1; j < n; ++j) {
      double* cj = a + static_cast<long>(j) * n;
      const double f = cj[k];
      if (f != 0.0)
        for (int i = k + 1; i < n; ++i) cj[i] -= f * col[i];
    }
  }
  return true;
}

// b becomes the solution of A x = b, from dense_lu_factor's a and piv
inline void dense_lu_solve(int n, const double* lu, const int* piv, double* b) {
  for (int k = 0; k < n; ++k)
    if (piv[k] != k) std::swap(b[k], b[piv[k]]);
  for (int j = 0; j < n; ++j) {
    const double x = b[j];
    const double* col = lu + static_cast<long>(j) * n;
    for (int i = j + 1; i < n; ++i) b[i] -= x * col[i];
  }
  for (int j = n - 1; j >= 0; --j) {
    const double* col = lu + static_cast<long>(j) * n;
    b[j] /= col[j];
    const double x = b[j];
    for (int i = 0; i < j; ++i) b[i] -= x * col[i];
  }
}

}  // namespace usrt
