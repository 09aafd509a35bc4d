/* The serial vector operations, optimised (kernels.h says which SUNDIALS
 * function each replaces and how equal it is). Debian's libsundials 6.4.1
 * is compiled without optimisation (`objdump -d` shows -O0 code: every
 * local spilled to the stack); these are compiled with the crate's
 * optimisation and installed into a serial vector's ops table, which the
 * vectors SUNDIALS clones from it inherit. */
#include <math.h>
#include <stdlib.h>
#include <nvector/nvector_serial.h>

#include "kernels.h"
#include "kernels_internal.h"

/* Element-wise kernels get an AVX2 clone (VEC, kernels_internal.h): the
 * same operations per element (AVX2 alone does not enable FMA, so nothing
 * is contracted), four at a time. */
#define LEN(v) (NV_LENGTH_S(v))
#define DAT(v) (NV_DATA_S(v))

VEC static void fast_linearsum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x), *yd = DAT(y);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = a * xd[i] + b * yd[i];
}

VEC static void fast_scale(realtype c, N_Vector x, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = c * xd[i];
}

VEC static void fast_const(realtype c, N_Vector z) {
  sunindextype n = LEN(z);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = c;
}

VEC static void fast_prod(N_Vector x, N_Vector y, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x), *yd = DAT(y);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] * yd[i];
}

VEC static void fast_div(N_Vector x, N_Vector y, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x), *yd = DAT(y);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] / yd[i];
}

VEC static void fast_abs(N_Vector x, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = fabs(xd[i]);
}

VEC static void fast_inv(N_Vector x, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = 1.0 / xd[i];
}

VEC static void fast_addconst(N_Vector x, realtype b, N_Vector z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  realtype *zd = DAT(z);
  for (sunindextype i = 0; i < n; i++) zd[i] = xd[i] + b;
}

/* Four partial sums (element i goes to sum i mod 4), added at the end:
 * SUNDIALS' sum in another order (it differs in the last bits), without
 * one long chain of dependent additions. */
VEC static realtype fast_wsqrsumlocal(N_Vector x, N_Vector w) {
  sunindextype n = LEN(x), n4 = n - n % 4;
  const realtype *xd = DAT(x), *wd = DAT(w);
  realtype s[4] = {0.0, 0.0, 0.0, 0.0};
  for (sunindextype i = 0; i < n4; i += 4)
    for (int j = 0; j < 4; j++) {
      realtype p = xd[i + j] * wd[i + j];
      s[j] += p * p;
    }
  for (sunindextype i = n4; i < n; i++) {
    realtype p = xd[i] * wd[i];
    s[0] += p * p;
  }
  return (s[0] + s[1]) + (s[2] + s[3]);
}

static realtype fast_wrmsnorm(N_Vector x, N_Vector w) {
  return sqrt(fast_wsqrsumlocal(x, w) / (realtype)LEN(x));
}

static realtype fast_maxnorm(N_Vector x) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  realtype m = 0.0;
  for (sunindextype i = 0; i < n; i++) {
    realtype a = fabs(xd[i]);
    if (a > m) m = a;
  }
  return m;
}

static realtype fast_dotprod(N_Vector x, N_Vector y) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x), *yd = DAT(y);
  realtype s = 0.0;
  for (sunindextype i = 0; i < n; i++) s += xd[i] * yd[i];
  return s;
}

/* z = sum_k c[k] X[k]; z may be X[0]. */
VEC static int fast_linearcombination(int nv, realtype *c, N_Vector *X, N_Vector z) {
  sunindextype n = LEN(z);
  realtype *zd = DAT(z);
  if (nv < 1) return -1;
  const realtype *x0 = DAT(X[0]);
  for (sunindextype i = 0; i < n; i++) zd[i] = c[0] * x0[i];
  for (int k = 1; k < nv; k++) {
    const realtype *xk = DAT(X[k]);
    realtype ck = c[k];
    for (sunindextype i = 0; i < n; i++) zd[i] += ck * xk[i];
  }
  return 0;
}

/* Z[k] = a[k] x + Y[k]. */
VEC static int fast_scaleaddmulti(int nv, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z) {
  sunindextype n = LEN(x);
  const realtype *xd = DAT(x);
  if (nv < 1) return -1;
  for (int k = 0; k < nv; k++) {
    const realtype *yk = DAT(Y[k]);
    realtype *zk = DAT(Z[k]);
    realtype ak = a[k];
    for (sunindextype i = 0; i < n; i++) zk[i] = ak * xd[i] + yk[i];
  }
  return 0;
}

void gs_fast_vector_ops(N_Vector v) {
  if (v == NULL || N_VGetVectorID(v) != SUNDIALS_NVEC_SERIAL) return;
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = fast_linearsum;
  o->nvscale = fast_scale;
  o->nvconst = fast_const;
  o->nvprod = fast_prod;
  o->nvdiv = fast_div;
  o->nvabs = fast_abs;
  o->nvinv = fast_inv;
  o->nvaddconst = fast_addconst;
  o->nvwsqrsumlocal = fast_wsqrsumlocal;
  o->nvwrmsnorm = fast_wrmsnorm;
  o->nvmaxnorm = fast_maxnorm;
  o->nvdotprod = fast_dotprod;
  o->nvlinearcombination = fast_linearcombination;
  o->nvscaleaddmulti = fast_scaleaddmulti;
}
