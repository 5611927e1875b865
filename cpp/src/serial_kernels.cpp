#include "usrt/serial_kernels.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "usrt/sundials_version.hpp"

namespace usrt {

namespace {

inline sunindextype len(N_Vector v) { return NV_LENGTH_S(v); }
inline sunrealtype* data(N_Vector v) { return NV_DATA_S(v); }

void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  const sunrealtype *xd = data(x), *yd = data(y);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

void constant(sunrealtype c, N_Vector z) { std::fill_n(data(z), len(z), c); }

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype *xd = data(x), *yd = data(y);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = xd[i] * yd[i];
}

void div(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype *xd = data(x), *yd = data(y);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(sunrealtype c, N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = c * xd[i];
}

void absolute(N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = std::abs(xd[i]);
}

void inverse(N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, sunrealtype b, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  for (sunindextype i = 0, n = len(z); i < n; ++i) zd[i] = xd[i] + b;
}

sunrealtype dot(N_Vector x, N_Vector y) {
  const sunrealtype *xd = data(x), *yd = data(y);
  sunrealtype s = 0.0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) s += xd[i] * yd[i];
  return s;
}

sunrealtype max_norm(N_Vector x) {
  const sunrealtype* xd = data(x);
  sunrealtype m = 0.0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) m = std::max(m, std::abs(xd[i]));
  return m;
}

sunrealtype wsqr_sum(N_Vector x, N_Vector w) {
  const sunrealtype *xd = data(x), *wd = data(w);
  sunrealtype s = 0.0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) {
    const sunrealtype p = xd[i] * wd[i];
    s += p * p;
  }
  return s;
}

sunrealtype wsqr_sum_mask(N_Vector x, N_Vector w, N_Vector id) {
  const sunrealtype *xd = data(x), *wd = data(w), *md = data(id);
  sunrealtype s = 0.0;
  for (sunindextype i = 0, n = len(x); i < n; ++i) {
    const sunrealtype p = md[i] > 0.0 ? xd[i] * wd[i] : 0.0;
    s += p * p;
  }
  return s;
}

sunrealtype wrms_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqr_sum(x, w) / len(x)); }

sunrealtype wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id) { return std::sqrt(wsqr_sum_mask(x, w, id) / len(x)); }

sunrealtype minimum(N_Vector x) {
  const sunrealtype* xd = data(x);
  sunrealtype m = xd[0];
  for (sunindextype i = 1, n = len(x); i < n; ++i) m = std::min(m, xd[i]);
  return m;
}

// z = sum_i c_i X_i; z may be X_0
int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  const sunindextype n = len(z);
  sunrealtype* zd = data(z);
  int first = 0;
  if (X[0] == z) {
    if (c[0] != 1.0)
      for (sunindextype j = 0; j < n; ++j) zd[j] *= c[0];
    first = 1;
  } else {
    const sunrealtype* xd = data(X[0]);
    for (sunindextype j = 0; j < n; ++j) zd[j] = c[0] * xd[j];
    first = 1;
  }
  for (int i = first; i < nvec; ++i) {
    const sunrealtype* xd = data(X[i]);
    const sunrealtype ci = c[i];
    for (sunindextype j = 0; j < n; ++j) zd[j] += ci * xd[j];
  }
  return 0;
}

// Z_i = a_i x + Y_i
int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const sunrealtype* xd = data(x);
  for (int i = 0; i < nvec; ++i) {
    const sunrealtype* yd = data(Y[i]);
    sunrealtype* zd = data(Z[i]);
    for (sunindextype j = 0, n = len(x); j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int dot_multi(int nvec, N_Vector x, N_Vector* Y, sunrealtype* out) {
  for (int i = 0; i < nvec; ++i) out[i] = dot(x, Y[i]);
  return 0;
}

int linear_sum_array(int nvec, sunrealtype a, N_Vector* X, sunrealtype b, N_Vector* Y, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) linear_sum(a, X[i], b, Y[i], Z[i]);
  return 0;
}

int scale_array(int nvec, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

int const_array(int nvec, sunrealtype c, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) constant(c, Z[i]);
  return 0;
}

int wrms_norm_array(int nvec, N_Vector* X, N_Vector* W, sunrealtype* out) {
  for (int i = 0; i < nvec; ++i) out[i] = wrms_norm(X[i], W[i]);
  return 0;
}

int wrms_norm_mask_array(int nvec, N_Vector* X, N_Vector* W, N_Vector id, sunrealtype* out) {
  for (int i = 0; i < nvec; ++i) out[i] = wrms_norm_mask(X[i], W[i], id);
  return 0;
}

int dense_zero(SUNMatrix A) {
  std::memset(SM_DATA_D(A), 0, sizeof(sunrealtype) * SM_LDATA_D(A));
  return sun::success;
}

}  // namespace

void install_serial_kernels(N_Vector v) {
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = absolute;
  o->nvinv = inverse;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvmaxnorm = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvwrmsnormmask = wrms_norm_mask;
  o->nvmin = minimum;
  o->nvwsqrsumlocal = wsqr_sum;
  o->nvwsqrsummasklocal = wsqr_sum_mask;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
  o->nvdotprodmulti = dot_multi;
  o->nvlinearsumvectorarray = linear_sum_array;
  o->nvscalevectorarray = scale_array;
  o->nvconstvectorarray = const_array;
  o->nvwrmsnormvectorarray = wrms_norm_array;
  o->nvwrmsnormmaskvectorarray = wrms_norm_mask_array;
}

void install_dense_zero(SUNMatrix A) { A->ops->zero = dense_zero; }

}  // namespace usrt
