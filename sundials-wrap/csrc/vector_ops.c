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

/* Each operation is written once, over a range [lo, hi) of the elements;
 * below GS_PAR_MIN elements it runs over all of them, from GS_PAR_MIN on in
 * two halves split at gs_half(n) (gs_split, pool.c: on two threads where
 * the integrator has a pool, else one after the other). The element-wise
 * operations give the same bits either way; a sum from GS_PAR_MIN on is
 * the sum of its two halves' sums, whether or not they ran on two threads. */
typedef struct VJob VJob;
struct VJob {
  void (*range)(VJob *j, sunindextype lo, sunindextype hi, int half);
  sunindextype n;
  realtype a, b;
  const realtype *x, *y, *w;
  realtype *z;
  int nv;
  const realtype *c;
  N_Vector *X, *Y, *Z;
  realtype part[2]; /* the halves' sums (or maxima) */
};

static void vjob_range(void *p, sunindextype lo, sunindextype hi, int half) {
  VJob *j = p;
  j->range(j, lo, hi, half);
}

/* Runs the job over all elements (gs_split); returns whether it ran in
 * two halves. */
static int run(VJob *j) { return gs_split(j->n, vjob_range, j); }

/* The job's sum: of the two halves' sums, or the one. */
static realtype run_sum(VJob *j) {
  j->part[0] = j->part[1] = 0.0;
  return run(j) ? j->part[0] + j->part[1] : j->part[0];
}

VEC static void r_linearsum(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype a = j->a, b = j->b, *xd = j->x, *yd = j->y;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = a * xd[i] + b * yd[i];
}

VEC static void r_scale(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype c = j->a, *xd = j->x;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = c * xd[i];
}

VEC static void r_const(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype c = j->a;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = c;
}

VEC static void r_prod(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype *xd = j->x, *yd = j->y;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = xd[i] * yd[i];
}

VEC static void r_div(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype *xd = j->x, *yd = j->y;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = xd[i] / yd[i];
}

VEC static void r_abs(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype *xd = j->x;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = fabs(xd[i]);
}

VEC static void r_inv(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype *xd = j->x;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = 1.0 / xd[i];
}

VEC static void r_addconst(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype b = j->a, *xd = j->x;
  realtype *zd = j->z;
  for (sunindextype i = lo; i < hi; i++) zd[i] = xd[i] + b;
}

/* Four partial sums (element lo + i goes to sum i mod 4), added at the end:
 * SUNDIALS' sum in another order (it differs in the last bits), without
 * one long chain of dependent additions. */
VEC static void r_wsqrsum(VJob *j, sunindextype lo, sunindextype hi, int half) {
  const realtype *xd = j->x, *wd = j->w;
  sunindextype n4 = hi - (hi - lo) % 4;
  realtype s[4] = {0.0, 0.0, 0.0, 0.0};
  for (sunindextype i = lo; i < n4; i += 4)
    for (int k = 0; k < 4; k++) {
      realtype p = xd[i + k] * wd[i + k];
      s[k] += p * p;
    }
  for (sunindextype i = n4; i < hi; i++) {
    realtype p = xd[i] * wd[i];
    s[0] += p * p;
  }
  j->part[half] = (s[0] + s[1]) + (s[2] + s[3]);
}

static void r_maxnorm(VJob *j, sunindextype lo, sunindextype hi, int half) {
  const realtype *xd = j->x;
  realtype m = 0.0;
  for (sunindextype i = lo; i < hi; i++) {
    realtype a = fabs(xd[i]);
    if (a > m) m = a;
  }
  j->part[half] = m;
}

static void r_dotprod(VJob *j, sunindextype lo, sunindextype hi, int half) {
  const realtype *xd = j->x, *yd = j->y;
  realtype s = 0.0;
  for (sunindextype i = lo; i < hi; i++) s += xd[i] * yd[i];
  j->part[half] = s;
}

/* z = sum_k c[k] X[k]; z may be X[0]. */
VEC static void r_linearcombination(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  realtype *zd = j->z;
  const realtype *x0 = DAT(j->X[0]), c0 = j->c[0];
  for (sunindextype i = lo; i < hi; i++) zd[i] = c0 * x0[i];
  for (int k = 1; k < j->nv; k++) {
    const realtype *xk = DAT(j->X[k]);
    realtype ck = j->c[k];
    for (sunindextype i = lo; i < hi; i++) zd[i] += ck * xk[i];
  }
}

/* Z[k] = a[k] x + Y[k]. */
VEC static void r_scaleaddmulti(VJob *j, sunindextype lo, sunindextype hi, int half) {
  (void)half;
  const realtype *xd = j->x;
  for (int k = 0; k < j->nv; k++) {
    const realtype *yk = DAT(j->Y[k]);
    realtype *zk = DAT(j->Z[k]);
    realtype ak = j->c[k];
    for (sunindextype i = lo; i < hi; i++) zk[i] = ak * xd[i] + yk[i];
  }
}

static void fast_linearsum(realtype a, N_Vector x, realtype b, N_Vector y, N_Vector z) {
  VJob j = {.range = r_linearsum, .n = LEN(x), .a = a, .b = b, .x = DAT(x), .y = DAT(y), .z = DAT(z)};
  run(&j);
}

static void fast_scale(realtype c, N_Vector x, N_Vector z) {
  VJob j = {.range = r_scale, .n = LEN(x), .a = c, .x = DAT(x), .z = DAT(z)};
  run(&j);
}

static void fast_const(realtype c, N_Vector z) {
  VJob j = {.range = r_const, .n = LEN(z), .a = c, .z = DAT(z)};
  run(&j);
}

static void fast_prod(N_Vector x, N_Vector y, N_Vector z) {
  VJob j = {.range = r_prod, .n = LEN(x), .x = DAT(x), .y = DAT(y), .z = DAT(z)};
  run(&j);
}

static void fast_div(N_Vector x, N_Vector y, N_Vector z) {
  VJob j = {.range = r_div, .n = LEN(x), .x = DAT(x), .y = DAT(y), .z = DAT(z)};
  run(&j);
}

static void fast_abs(N_Vector x, N_Vector z) {
  VJob j = {.range = r_abs, .n = LEN(x), .x = DAT(x), .z = DAT(z)};
  run(&j);
}

static void fast_inv(N_Vector x, N_Vector z) {
  VJob j = {.range = r_inv, .n = LEN(x), .x = DAT(x), .z = DAT(z)};
  run(&j);
}

static void fast_addconst(N_Vector x, realtype b, N_Vector z) {
  VJob j = {.range = r_addconst, .n = LEN(x), .a = b, .x = DAT(x), .z = DAT(z)};
  run(&j);
}

static realtype fast_wsqrsumlocal(N_Vector x, N_Vector w) {
  VJob j = {.range = r_wsqrsum, .n = LEN(x), .x = DAT(x), .w = DAT(w)};
  return run_sum(&j);
}

static realtype fast_wrmsnorm(N_Vector x, N_Vector w) {
  return sqrt(fast_wsqrsumlocal(x, w) / (realtype)LEN(x));
}

static realtype fast_maxnorm(N_Vector x) {
  VJob j = {.range = r_maxnorm, .n = LEN(x), .x = DAT(x)};
  j.part[0] = j.part[1] = 0.0;
  run(&j);
  return j.part[1] > j.part[0] ? j.part[1] : j.part[0];
}

static realtype fast_dotprod(N_Vector x, N_Vector y) {
  VJob j = {.range = r_dotprod, .n = LEN(x), .x = DAT(x), .y = DAT(y)};
  return run_sum(&j);
}

static int fast_linearcombination(int nv, realtype *c, N_Vector *X, N_Vector z) {
  if (nv < 1) return -1;
  VJob j = {.range = r_linearcombination, .n = LEN(z), .z = DAT(z), .nv = nv, .c = c, .X = X};
  run(&j);
  return 0;
}

static int fast_scaleaddmulti(int nv, realtype *a, N_Vector x, N_Vector *Y, N_Vector *Z) {
  if (nv < 1) return -1;
  VJob j = {.range = r_scaleaddmulti, .n = LEN(x), .x = DAT(x), .nv = nv, .c = a, .Y = Y, .Z = Z};
  run(&j);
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
