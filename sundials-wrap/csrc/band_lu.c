/* The band LU with partial pivoting that replaces SUNLinSol_Band's setup
 * and solve (kernels.h states the contract). For the coupled model's widths
 * (upper = lower = 3) and n >= 64 it factors in two chains: a top block
 * top-down, a bottom block bottom-up (the LU of its reversal), and a 3x3
 * Schur complement for the separator, so that each solve sweeps both blocks
 * in one loop and their chains of dependent multiply-adds overlap. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include "kernels.h"
#include "kernels_internal.h"

/* The factorisation and the solves get an x86-64-v3 clone (FMA,
 * kernels_internal.h): fused multiply-adds shorten their chains. */

/* Band LU with partial pivoting in SUNDIALS' band storage: column j holds
 * rows j - smu .. j + ml at cols[j][i - j + smu]; rows above j - mu are the
 * fill-in space. The factors overwrite A, the row interchanges go to p.
 * Unlike SUNDIALS' band LU (nothing else reads the factors), U is stored as
 * D U' with U' unit upper triangular: the diagonal keeps the pivots'
 * reciprocals 1/d_k and the rest of row k is U's divided by d_k. The solve
 * then scales by 1/d_k once, off its chain of dependent updates, and its
 * backward sweep is multiply-adds only.
 * Returns 0, or k + 1 when the pivot of column k is zero. */
/* A(i, j) for rows j - smu <= i <= j + ml. */
#define AB(i, j) (a[(j)][(i) - (j) + smu])

/* One column k of the elimination: m = rows below the diagonal, jlast = the
 * last column it updates. Returns 0, or k + 1 for a zero pivot. */
static inline __attribute__((always_inline)) sunindextype band_column(realtype **a, sunindextype k, sunindextype m,
                                                                       sunindextype jlast, sunindextype smu,
                                                                       sunindextype *p) {
  sunindextype l = k;
  realtype big = fabs(AB(k, k));
  for (sunindextype i = k + 1; i <= k + m; i++) {
    if (fabs(AB(i, k)) > big) {
      big = fabs(AB(i, k));
      l = i;
    }
  }
  p[k] = l;
  if (AB(l, k) == 0.0) return k + 1;
  if (l != k) {
    for (sunindextype j = k; j <= jlast; j++) {
      realtype t = AB(l, j);
      AB(l, j) = AB(k, j);
      AB(k, j) = t;
    }
  }
  realtype inv = 1.0 / AB(k, k);
  AB(k, k) = inv; /* the pivot's reciprocal */
  realtype *lk = &AB(m > 0 ? k + 1 : k, k); /* the multipliers, contiguous */
  for (sunindextype r = 0; r < m; r++) lk[r] *= inv;
  for (sunindextype j = k + 1; j <= jlast; j++) {
    realtype t = AB(k, j);
    if (t != 0.0) {
      realtype *cj = &AB(k + 1, j);
      for (sunindextype r = 0; r < m; r++) cj[r] -= lk[r] * t;
      AB(k, j) = t * inv; /* row k is final: store U' = U / d_k */
    }
  }
  return 0;
}

/* Columns k < n - smu have the full ml rows below and smu columns right of
 * the diagonal (constants when the caller's bandwidths are); the last smu
 * columns are cut by the matrix's edge. */
static inline __attribute__((always_inline)) sunindextype band_factor_w(realtype **a, sunindextype n, sunindextype mu,
                                                                         sunindextype ml, sunindextype smu,
                                                                         sunindextype *p) {
  /* The fill-in rows start as zeros. */
  for (sunindextype j = 0; j < n; j++) {
    realtype *cj = a[j];
    for (sunindextype r = 0; r < smu - mu; r++) cj[r] = 0.0;
  }
  sunindextype bulk = n - smu > 0 ? n - smu : 0;
  for (sunindextype k = 0; k < bulk; k++) {
    sunindextype e = band_column(a, k, ml, k + smu, smu, p);
    if (e) return e;
  }
  for (sunindextype k = bulk; k < n; k++) {
    sunindextype last = k + ml < n - 1 ? k + ml : n - 1;
    sunindextype jlast = k + smu < n - 1 ? k + smu : n - 1;
    sunindextype e = band_column(a, k, last - k, jlast, smu, p);
    if (e) return e;
  }
  return 0;
}
#undef AB

/* band_factor_w with the bandwidths of the coupled model (mu = ml = 3) and of
 * one field (1) as constants, so that its short loops unroll. */
FMA static sunindextype band_factor(realtype **a, sunindextype n, sunindextype mu, sunindextype ml, sunindextype smu,
                                sunindextype *p) {
  if (mu == 3 && ml == 3 && smu == 6) return band_factor_w(a, n, 3, 3, 6, p);
  if (mu == 1 && ml == 1 && smu == 2) return band_factor_w(a, n, 1, 1, 2, p);
  return band_factor_w(a, n, mu, ml, smu, p);
}

/* Applies the row interchange of column k to b. */
static inline void swap_rows(realtype *b, sunindextype k, sunindextype l) {
  if (l != k) {
    realtype t = b[l];
    b[l] = b[k];
    b[k] = t;
  }
}

/* The forward sweep's rows k0 .. n-1 (the rows above k0 of b already swept,
 * or zero): L y = P b with each y_k scaled by 1/d_k as it is final. p NULL
 * means that the factorisation made no interchanges. */
static inline __attribute__((always_inline)) void sweep_fwd_from(realtype **a, sunindextype n, sunindextype smu,
                                                                  sunindextype ml, const sunindextype *p, realtype *b,
                                                                  sunindextype k0) {
  for (sunindextype k = k0; k < n; k++) {
    if (p) swap_rows(b, k, p[k]);
    realtype bk = b[k];
    sunindextype last = k + ml < n - 1 ? k + ml : n - 1;
    for (sunindextype i = k + 1; i <= last; i++) b[i] -= a[k][i - k + smu] * bk;
    b[k] = bk * a[k][smu];
  }
}

/* One step k of the forward sweep for ml = 3 (k + 3 < n), rows k .. k + 3
 * held in w so that the chain of updates does not pass through memory; the
 * interchange (p[k] - k in 0 .. 3) by selects. The operations of
 * sweep_fwd_from, with row k's three multipliers at lk and 1/d_k in dinv
 * (from the band storage, or packed), reading the right-hand side's rows
 * from src and writing the result's into b (src may be b: row k + 4 is read
 * before it is written). */
static inline __attribute__((always_inline)) void fwd3_rows(const realtype *lk, realtype dinv, const sunindextype *p,
                                                             const realtype *src, realtype *b, sunindextype n,
                                                             sunindextype k, realtype w[4]) {
  sunindextype d = p ? p[k] - k : 0; /* p NULL: no interchanges (the selects fold away) */
  realtype t = d == 1 ? w[1] : d == 2 ? w[2] : d == 3 ? w[3] : w[0];
  w[1] = d == 1 ? w[0] : w[1];
  w[2] = d == 2 ? w[0] : w[2];
  w[3] = d == 3 ? w[0] : w[3];
  w[0] = t;
  w[1] -= lk[0] * w[0];
  w[2] -= lk[1] * w[0];
  w[3] -= lk[2] * w[0];
  b[k] = w[0] * dinv; /* y_k / d_k, for the unit-diagonal U' */
  w[0] = w[1];
  w[1] = w[2];
  w[2] = w[3];
  w[3] = k + 4 < n ? src[k + 4] : 0.0;
}

/* fwd3_rows from the band storage (smu above the diagonal). */
static inline __attribute__((always_inline)) void fwd3_step(realtype **a, sunindextype smu, const sunindextype *p,
                                                             const realtype *src, realtype *b, sunindextype n,
                                                             sunindextype k, realtype w[4]) {
  fwd3_rows(&a[k][smu + 1], a[k][smu], p, src, b, n, k, w);
}

/* One step k >= 6 of the backward sweep for smu = 6, rows k-6 .. k held in
 * w (as fwd3_rows), with column k of U' above the diagonal at uk: its six
 * entries for rows k-6 .. k-1 (wide), or only the three for rows k-3 .. k-1
 * when the LU made no interchanges (the fill-in above them is then zero,
 * and w - 0 w6 = w: the same result). */
static inline __attribute__((always_inline)) void bwd_rows(const realtype *uk, int wide, realtype *b, sunindextype k,
                                                            realtype w[7], realtype scale) {
  b[k] = w[6] * scale; /* stored scaled (x 1.0 is exact); w[6] goes on unscaled */
  if (wide)
    for (int r = 0; r < 6; r++) w[r] -= uk[r] * w[6];
  else
    for (int r = 0; r < 3; r++) w[3 + r] -= uk[r] * w[6];
  for (int r = 6; r > 0; r--) w[r] = w[r - 1];
  w[0] = k >= 7 ? b[k - 7] : 0.0;
}

/* The backward sweep's rows top-1 .. 0 (top = min(smu, n); rows above them
 * done): U' x = y, where column k's entries above the diagonal start at row 0. */
static inline __attribute__((always_inline)) void sweep_bwd_top(realtype **a, sunindextype smu, realtype *b,
                                                                 sunindextype top) {
  for (sunindextype k = top - 1; k >= 0; k--) {
    realtype bk = b[k];
    for (sunindextype i = 0; i < k; i++) b[i] -= a[k][i - k + smu] * bk;
  }
}

/* Solves with the factors of band_factor, in place in b: L y = P b, the
 * scaling y_k / d_k as each y_k is final, then U' x = D^-1 y. Inlined into
 * callers that pass small constant bandwidths, so that the short inner loops
 * unroll; the rows near the end (k + ml >= n) are the general case. */
static inline __attribute__((always_inline)) void band_solve_w(realtype **a, sunindextype n, sunindextype smu,
                                                                sunindextype ml, const sunindextype *p, realtype *b) {
#define AB(i, j) (a[(j)][(i) - (j) + smu])
  sunindextype bulk = n - ml > 0 ? n - ml : 0;
  sunindextype k0 = 0;
  if (ml == 3 && bulk > 0) {
    /* The coupled model: the rows in flight in registers (fwd3_step). */
    realtype w[4] = {b[0], b[1], b[2], b[3]};
    for (sunindextype k = 0; k < bulk; k++) fwd3_step(a, smu, p, b, b, n, k, w);
    for (int r = 0; r < 3; r++) b[bulk + r] = w[r];
    k0 = bulk;
  }
  for (sunindextype k = k0; k < bulk; k++) {
    swap_rows(b, k, p[k]);
    realtype bk = b[k];
    const realtype *lk = &AB(k + 1, k);
    for (sunindextype r = 0; r < ml; r++) b[k + 1 + r] -= lk[r] * bk;
    b[k] = bk * AB(k, k);
  }
  sweep_fwd_from(a, n, smu, ml, p, b, bulk);
  sunindextype k1 = n - 1;
  if (smu == 6 && n > smu) {
    /* The coupled model: rows k - 6 .. k in registers (bwd_rows). */
    realtype w[7];
    for (int r = 0; r < 7; r++) w[r] = b[n - 7 + r];
    for (sunindextype k = n - 1; k >= smu; k--) bwd_rows(a[k], 1, b, k, w, 1.0);
    for (int r = 0; r < 6; r++) b[r] = w[r + 1];
    k1 = smu - 1;
  }
  for (sunindextype k = k1; k >= smu; k--) {
    realtype bk = b[k];
    const realtype *uk = &AB(k - smu, k);
    for (sunindextype r = 0; r < smu; r++) b[k - smu + r] -= uk[r] * bk;
  }
  sweep_bwd_top(a, smu, b, smu < n ? smu : n);
#undef AB
}

FMA static void band_solve(realtype **a, sunindextype n, sunindextype smu, sunindextype ml, const sunindextype *p,
                       realtype *b) {
  if (ml == 3 && smu == 6)
    band_solve_w(a, n, 6, 3, p, b); /* the coupled model */
  else if (ml == 1 && smu == 2)
    band_solve_w(a, n, 2, 1, p, b); /* one field */
  else
    band_solve_w(a, n, smu, ml, p, b);
}

/* The band LU in two chains, for the coupled model's widths (mu = ml = 3,
 * storage smu = 6) and n >= SPLIT_MIN.
 *
 * The factorisation and both triangular sweeps are chains of dependent
 * operations, one row after the other, so the core mostly waits. Split the
 * unknowns into a top block T (0 .. s-1), a separator S of w = 3 unknowns
 * (s .. s+2) and a bottom block B (s+3 .. n-1); within the band, T and B do
 * not touch (A_TB = A_BT = 0). T is factored top-down in A's own storage,
 * B bottom-up (the band LU of its reversal R = J A_BB J, J the reversal
 * permutation, copied into a buffer); the forward and backward sweeps of
 * every solve then run both blocks in one loop, so that their two chains
 * overlap. (Factoring the two blocks in one loop gained nothing: the
 * factorisation is not bound by its chain the way the sweeps are.) The separator's unknowns
 * come from the Schur complement
 *     A_SS - A_ST A_TT^-1 A_TS - A_SB A_BB^-1 A_BS,
 * a 3x3 matrix (LU with partial pivoting), whose terms need only the last
 * rows of T's solves and the first of B's, since A_ST and A_TS touch only
 * T's last three rows and columns (B's first three likewise):
 *   setup: W_T = D^-1 L^-1 P A_TS (nonzero in T's last mu + ml rows only)
 *          and the last ml rows of A_TT^-1 A_TS; the same for R;
 *   solve: the forward sweeps y_T, y_R; the last rows of U'^-1 y (a few
 *          multiply-adds) give the Schur right-hand side and x_S; then
 *          y_T - W_T x_S and y_R - W_R x_S, and the backward sweeps.
 * Pivoting is partial within T, within B and within S. Any zero pivot fails
 * the setup (SUNLS_LUFACT_FAIL: CVODE retries with a smaller step). */
#define SPLIT_MIN 64
#define SPLIT_W 3

typedef struct {
  struct _SUNLinearSolverContent_Band band; /* SUNDIALS' fields, first: N, pivots, last_flag */
  int split;                                /* whether the last setup factored in two chains */
  int swaps_t, swaps_r;                     /* whether T's (R's) LU interchanged any rows */
  sunindextype s, nb, cap;
  realtype *rdata, **rcols; /* R in band storage (widths 3/3, smu 6, ldim 10) */
  sunindextype *rpiv;
  realtype *rb;                       /* the reversed bottom part of b; scratch at setup */
  /* The factors the solves' bulk loops read, packed row after row so that
   * a sweep streams only what it uses (the band storage's columns are ten
   * wide: either sweep would pull in every cache line of them):
   * ft/fr: row k's three multipliers of L and 1/d_k (four per row);
   * ut/ur: row k's entries of U' above the diagonal, six per row when the
   * block's LU interchanged rows, else only the three within the original
   * band (the fill-in rows are then zero). T's first, R's after them. */
  realtype *pdata, *ft, *fr, *ut, *ur;
  realtype wt[SPLIT_W][6], wr[SPLIT_W][6]; /* W_T rows s-6 .. s-1, W_R rows nb-6 .. nb-1 */
  realtype sc[SPLIT_W][SPLIT_W];      /* the Schur complement's LU, sc[row][col] */
  int scp[SPLIT_W];
  realtype gammap; /* gamma at CVODE's last setup of these factors (0: none yet; gs_band_gammap) */
} GsBand;

/* The last len rows of U'^-1 y, in t[0 .. len) (t holds y's last len rows). */
static inline void sweep_bwd_tail(realtype **a, sunindextype n, realtype *t, sunindextype len) {
  const sunindextype smu = 6;
  sunindextype first = n - len;
  for (sunindextype k = n - 1; k >= first; k--) {
    realtype xk = t[k - first];
    sunindextype top = k - smu > first ? k - smu : first;
    for (sunindextype i = top; i < k; i++) t[i - first] -= a[k][i - k + smu] * xk;
  }
}

/* The forward sweeps of T (size n1; right-hand side read from src1, the
 * result written to b1) and R (size n2, in place in b2) in one loop, the
 * bulk from the packed f1, f2, the last rows from the band storage. */
static inline __attribute__((always_inline)) void fwd_two(realtype **a1, const realtype *f1, const sunindextype *p1,
                                                           const realtype *src1, realtype *b1, sunindextype n1,
                                                           realtype **a2, const realtype *f2, const sunindextype *p2,
                                                           realtype *b2, sunindextype n2) {
  sunindextype bulk1 = n1 - 3, bulk2 = n2 - 3, both = bulk1 < bulk2 ? bulk1 : bulk2;
  realtype w1[4] = {src1[0], src1[1], src1[2], src1[3]}, w2[4] = {b2[0], b2[1], b2[2], b2[3]};
  sunindextype k = 0;
  for (; k < both; k++) {
    fwd3_rows(f1 + 4 * k, f1[4 * k + 3], p1, src1, b1, n1, k, w1);
    fwd3_rows(f2 + 4 * k, f2[4 * k + 3], p2, b2, b2, n2, k, w2);
  }
  for (sunindextype j = k; j < bulk1; j++) fwd3_rows(f1 + 4 * j, f1[4 * j + 3], p1, src1, b1, n1, j, w1);
  for (sunindextype j = k; j < bulk2; j++) fwd3_rows(f2 + 4 * j, f2[4 * j + 3], p2, b2, b2, n2, j, w2);
  for (int r = 0; r < 3; r++) {
    b1[bulk1 + r] = w1[r];
    b2[bulk2 + r] = w2[r];
  }
  sweep_fwd_from(a1, n1, 6, 3, p1, b1, bulk1);
  sweep_fwd_from(a2, n2, 6, 3, p2, b2, bulk2);
}

/* The backward sweeps of T and R in one loop, the bulk from the packed u1,
 * u2 (wide1, wide2: six entries per row), the first rows from the band
 * storage; T's rows 6 .. n1-1 are stored times scale (the caller scales
 * the rest). */
static inline __attribute__((always_inline)) void bwd_two(realtype **a1, const realtype *u1, int wide1, realtype *b1,
                                                           sunindextype n1, realtype **a2, const realtype *u2,
                                                           int wide2, realtype *b2, sunindextype n2, realtype scale) {
  realtype w1[7], w2[7];
  for (int r = 0; r < 7; r++) {
    w1[r] = b1[n1 - 7 + r];
    w2[r] = b2[n2 - 7 + r];
  }
  sunindextype k1 = n1 - 1, k2 = n2 - 1;
  for (; k1 >= 6 && k2 >= 6; k1--, k2--) {
    bwd_rows(u1 + (wide1 ? 6 : 3) * k1, wide1, b1, k1, w1, scale);
    bwd_rows(u2 + (wide2 ? 6 : 3) * k2, wide2, b2, k2, w2, 1.0);
  }
  for (; k1 >= 6; k1--) bwd_rows(u1 + (wide1 ? 6 : 3) * k1, wide1, b1, k1, w1, scale);
  for (; k2 >= 6; k2--) bwd_rows(u2 + (wide2 ? 6 : 3) * k2, wide2, b2, k2, w2, 1.0);
  for (int r = 0; r < 6; r++) {
    b1[r] = w1[r + 1];
    b2[r] = w2[r + 1];
  }
  sweep_bwd_top(a1, 6, b1, 6);
  sweep_bwd_top(a2, 6, b2, 6);
}

/* One block's forward sweep (fwd_two's operations for one of its blocks). */
static inline __attribute__((always_inline)) void fwd_one(realtype **a, const realtype *f, const sunindextype *p,
                                                           const realtype *src, realtype *b, sunindextype n) {
  sunindextype bulk = n - 3;
  realtype w[4] = {src[0], src[1], src[2], src[3]};
  for (sunindextype k = 0; k < bulk; k++) fwd3_rows(f + 4 * k, f[4 * k + 3], p, src, b, n, k, w);
  for (int r = 0; r < 3; r++) b[bulk + r] = w[r];
  sweep_fwd_from(a, n, 6, 3, p, b, bulk);
}

/* One block's backward sweep (bwd_two's operations for one of its blocks). */
static inline __attribute__((always_inline)) void bwd_one(realtype **a, const realtype *u, int wide, realtype *b,
                                                           sunindextype n, realtype scale) {
  realtype w[7];
  for (int r = 0; r < 7; r++) w[r] = b[n - 7 + r];
  for (sunindextype k = n - 1; k >= 6; k--) bwd_rows(u + (wide ? 6 : 3) * k, wide, b, k, w, scale);
  for (int r = 0; r < 6; r++) b[r] = w[r + 1];
  sweep_bwd_top(a, 6, b, 6);
}

/* Packs the factors of a block (band storage a, n rows) for the solves'
 * bulk loops: f four per row, u six (wide) or three per row. */
static void pack_factors(realtype **a, sunindextype n, int wide, realtype *f, realtype *u) {
  for (sunindextype k = 0; k < n; k++) {
    const realtype *ak = a[k];
    realtype *fk = f + 4 * k;
    fk[0] = ak[7];
    fk[1] = ak[8];
    fk[2] = ak[9];
    fk[3] = ak[6];
  }
  if (wide)
    for (sunindextype k = 0; k < n; k++)
      for (int r = 0; r < 6; r++) u[6 * k + r] = a[k][r];
  else
    for (sunindextype k = 0; k < n; k++)
      for (int r = 0; r < 3; r++) u[3 * k + r] = a[k][3 + r];
}

/* A(i, j) of the band storage a (smu 6), 0 outside the band (|i - j| > 3). */
static inline realtype band_at(realtype **a, sunindextype i, sunindextype j) {
  return (i - j > 3 || j - i > 3) ? 0.0 : a[j][i - j + 6];
}

static int split_reserve(GsBand *c, sunindextype n) {
  if (c->cap >= n) return 0;
  free(c->rdata);
  free(c->rcols);
  free(c->rpiv);
  free(c->rb);
  free(c->pdata);
  c->pdata = malloc(sizeof(realtype) * 10 * n);
  c->rdata = malloc(sizeof(realtype) * 10 * n);
  c->rcols = malloc(sizeof(realtype *) * n);
  c->rpiv = malloc(sizeof(sunindextype) * n);
  c->rb = malloc(sizeof(realtype) * n);
  c->cap = (c->rdata && c->rcols && c->rpiv && c->rb && c->pdata) ? n : 0;
  if (!c->cap) return -1;
  for (sunindextype j = 0; j < n; j++) c->rcols[j] = c->rdata + 10 * j;
  return 0;
}

/* Whether the pivots p[0 .. n) interchange any rows. */
static int any_interchange(const sunindextype *p, sunindextype n) {
  sunindextype any = 0;
  for (sunindextype k = 0; k < n; k++) any |= p[k] - k;
  return any != 0;
}

/* What the two blocks' setups share, for setup_block. */
typedef struct {
  GsBand *c;
  realtype **a;
  sunindextype n, *p, e[2];
} SetupJob;

/* The setup of one block (half 0: T in A's storage; half 1: B reversed into
 * R): its LU, whether it interchanged rows, and its packed factors. T
 * writes A's columns 0 .. s-1 only, R's copy reads A's columns from s + 3
 * on, so the two may run at once. */
FMA static void setup_block(void *job, int half) {
  SetupJob *j = job;
  GsBand *c = j->c;
  realtype **a = j->a;
  const sunindextype n = j->n, s = c->s, nb = c->nb;
  if (half == 0) {
    j->e[0] = band_factor_w(a, s, 3, 3, 6, j->p);
    if (j->e[0]) return;
    c->swaps_t = any_interchange(j->p, s);
    pack_factors(a, s, c->swaps_t, c->ft, c->ut);
    return;
  }
  realtype **r = c->rcols;
  /* R(i, j) = A(n-1-i, n-1-j): R's column j is A's column n-1-j upside
   * down (storage offset i - j + 6 from 12 - that). Near R's edges this
   * copies storage outside R's rows, which its LU never reads. */
  for (sunindextype k = 0; k < nb; k++) {
    const realtype *ak = a[n - 1 - k];
    realtype *rk = r[k];
    for (int q = 3; q <= 9; q++) rk[q] = ak[12 - q];
  }
  j->e[1] = band_factor_w(r, nb, 3, 3, 6, c->rpiv);
  if (j->e[1]) return;
  c->swaps_r = any_interchange(c->rpiv, nb);
  pack_factors(r, nb, c->swaps_r, c->fr, c->ur);
}

/* Setup in two chains; 0, or k + 1 for a zero pivot, or -1 (no memory).
 * From GS_PAR_MIN unknowns on the two blocks' setups run in two halves
 * (gs_par2: on two threads where the integrator has a pool). */
FMA static sunindextype split_setup(GsBand *c, realtype **a, sunindextype n, sunindextype *p) {
  if (split_reserve(c, n)) return -1;
  const sunindextype w = SPLIT_W, s = (n - w) / 2, nb = n - s - w, o = s + w;
  c->s = s;
  c->nb = nb;
  realtype **r = c->rcols;
  c->ft = c->pdata;
  c->fr = c->ft + 4 * s;
  c->ut = c->fr + 4 * nb;
  c->ur = c->ut + 6 * s;
  SetupJob job = {.c = c, .a = a, .n = n, .p = p, .e = {0, 0}};
  if (n >= GS_PAR_MIN) {
    gs_par2(setup_block, &job);
  } else {
    setup_block(&job, 0);
    if (!job.e[0]) setup_block(&job, 1);
  }
  if (job.e[0]) return job.e[0];
  if (job.e[1]) return job.e[1];
  /* The Schur complement, column by column. */
  realtype xt[SPLIT_W][3], xr[SPLIT_W][3];
  realtype *z = c->rb;
  for (sunindextype col = 0; col < w; col++) {
    sunindextype j = s + col;
    /* T: A_TS's column (rows j-3 .. s-1), swept from row s-6. */
    for (sunindextype i = s - 6; i < s; i++) z[i] = i >= j - 3 ? a[j][i - j + 6] : 0.0;
    sweep_fwd_from(a, s, 6, 3, p, z, s - 6);
    for (int i = 0; i < 6; i++) c->wt[col][i] = z[s - 6 + i];
    for (int i = 0; i < 3; i++) xt[col][i] = z[s - 3 + i];
    sweep_bwd_tail(a, s, xt[col], 3);
    /* R: A_BS's column (B rows o .. j+3, R rows n-1-i), swept from row nb-6. */
    for (sunindextype i = nb - 6; i < nb; i++) {
      sunindextype ia = n - 1 - i;
      z[i] = (ia >= o && ia <= j + 3) ? a[j][ia - j + 6] : 0.0;
    }
    sweep_fwd_from(r, nb, 6, 3, c->rpiv, z, nb - 6);
    for (int i = 0; i < 6; i++) c->wr[col][i] = z[nb - 6 + i];
    for (int i = 0; i < 3; i++) xr[col][i] = z[nb - 3 + i];
    sweep_bwd_tail(r, nb, xr[col], 3);
  }
  /* Sc(row, col) = A_SS - A_ST X_T - A_SB X_B, with X_T's rows s-3 .. s-1 and
   * X_B's B rows o .. o+2 (R rows nb-1 .. nb-3). */
  for (sunindextype row = 0; row < w; row++) {
    sunindextype i = s + row;
    for (sunindextype col = 0; col < w; col++) {
      realtype v = band_at(a, i, s + col);
      for (int t = 0; t < 3; t++) v -= band_at(a, i, s - 3 + t) * xt[col][t];
      for (int b = 0; b < 3; b++) v -= band_at(a, i, o + b) * xr[col][2 - b];
      c->sc[row][col] = v;
    }
  }
  /* Its LU with partial pivoting (rows exchanged in place). */
  for (int k = 0; k < SPLIT_W; k++) {
    int l = k;
    for (int i = k + 1; i < SPLIT_W; i++)
      if (fabs(c->sc[i][k]) > fabs(c->sc[l][k])) l = i;
    c->scp[k] = l;
    if (c->sc[l][k] == 0.0) return n; /* a zero pivot of the separator */
    /* Only the trailing columns are exchanged (as in band_column), so that
     * the solve can apply each interchange just before its elimination. */
    for (int j2 = k; j2 < SPLIT_W; j2++) {
      realtype t = c->sc[k][j2];
      c->sc[k][j2] = c->sc[l][j2];
      c->sc[l][j2] = t;
    }
    for (int i = k + 1; i < SPLIT_W; i++) {
      realtype m = c->sc[i][k] / c->sc[k][k];
      c->sc[i][k] = m;
      for (int j2 = k + 1; j2 < SPLIT_W; j2++) c->sc[i][j2] -= m * c->sc[k][j2];
    }
  }
  return 0;
}

/* One block's sweep of split_solve, for gs_par2: phase 0 the forward
 * sweep (half 0: T from src into b; half 1: B reversed into rb, then R in
 * place), phase 1 the backward sweep and the result's rows (T's rows
 * 0 .. s-1, B's s+3 .. n-1). The halves read and write disjoint rows. */
typedef struct {
  GsBand *c;
  realtype **a;
  sunindextype n;
  const sunindextype *p;
  const realtype *src;
  realtype *b, scale;
  int phase;
} SolveJob;

FMA static void solve_block(void *job, int half) {
  SolveJob *j = job;
  GsBand *c = j->c;
  const sunindextype s = c->s, nb = c->nb, n = j->n;
  realtype *rb = c->rb, *b = j->b;
  if (j->phase == 0) {
    if (half == 0) {
      if (c->swaps_t)
        fwd_one(j->a, c->ft, j->p, j->src, b, s);
      else
        fwd_one(j->a, c->ft, NULL, j->src, b, s);
    } else {
      for (sunindextype k = 0; k < nb; k++) rb[k] = j->src[n - 1 - k];
      if (c->swaps_r)
        fwd_one(c->rcols, c->fr, c->rpiv, rb, rb, nb);
      else
        fwd_one(c->rcols, c->fr, NULL, rb, rb, nb);
    }
    return;
  }
  if (half == 0) {
    if (c->swaps_t)
      bwd_one(j->a, c->ut, 1, b, s, j->scale);
    else
      bwd_one(j->a, c->ut, 0, b, s, j->scale);
    for (int k = 0; k < 6; k++) b[k] *= j->scale;
  } else {
    if (c->swaps_r)
      bwd_one(c->rcols, c->ur, 1, rb, nb, 1.0);
    else
      bwd_one(c->rcols, c->ur, 0, rb, nb, 1.0);
    for (sunindextype k = 0; k < nb; k++) b[n - 1 - k] = rb[k] * j->scale;
  }
}

/* Solves A x = b and writes scale x (src: b, b: where scale x goes; they
 * may be the same array). Each x_i is multiplied by scale once, as it is
 * stored, so the result is x then N_VScale(scale, x) to the bit. With a
 * second thread (gs_pool_threads) each sweep runs one block per thread
 * (solve_block), else both blocks in one loop: the same operations. */
FMA static void split_solve(GsBand *c, realtype **a, sunindextype n, const sunindextype *p, const realtype *src,
                            realtype *b, realtype scale) {
  const sunindextype s = c->s, nb = c->nb, o = s + SPLIT_W;
  realtype *rb = c->rb;
  realtype **r = c->rcols;
  SolveJob job = {.c = c, .a = a, .n = n, .p = p, .src = src, .b = b, .scale = scale, .phase = 0};
  int two = n >= GS_PAR_MIN && gs_pool_threads() == 2;
  if (two) {
    gs_par2(solve_block, &job);
  } else {
    for (sunindextype k = 0; k < nb; k++) rb[k] = src[n - 1 - k];
    /* Most setups interchange no rows (about 80 % of fig3-rd2's): their
     * sweeps go without the selects (fwd_two inlined with NULL pivots). */
    if (c->swaps_t && c->swaps_r)
      fwd_two(a, c->ft, p, src, b, s, r, c->fr, c->rpiv, rb, nb);
    else if (c->swaps_t)
      fwd_two(a, c->ft, p, src, b, s, r, c->fr, NULL, rb, nb);
    else if (c->swaps_r)
      fwd_two(a, c->ft, NULL, src, b, s, r, c->fr, c->rpiv, rb, nb);
    else
      fwd_two(a, c->ft, NULL, src, b, s, r, c->fr, NULL, rb, nb);
  }
  /* The last rows of U'^-1 y in both blocks, and the separator's unknowns. */
  realtype tt[3] = {b[s - 3], b[s - 2], b[s - 1]}, tr[3] = {rb[nb - 3], rb[nb - 2], rb[nb - 1]};
  sweep_bwd_tail(a, s, tt, 3);
  sweep_bwd_tail(c->rcols, nb, tr, 3);
  realtype x[SPLIT_W];
  for (sunindextype row = 0; row < SPLIT_W; row++) {
    sunindextype i = s + row;
    realtype v = src[i];
    for (int t = 0; t < 3; t++) v -= band_at(a, i, s - 3 + t) * tt[t];
    for (int q = 0; q < 3; q++) v -= band_at(a, i, o + q) * tr[2 - q];
    x[row] = v;
  }
  for (int k = 0; k < SPLIT_W; k++) {
    int l = c->scp[k];
    realtype t = x[k];
    x[k] = x[l];
    x[l] = t;
    for (int i = k + 1; i < SPLIT_W; i++) x[i] -= c->sc[i][k] * x[k];
  }
  for (int k = SPLIT_W - 1; k >= 0; k--) {
    for (int j = k + 1; j < SPLIT_W; j++) x[k] -= c->sc[k][j] * x[j];
    x[k] /= c->sc[k][k];
  }
  for (int i = 0; i < 6; i++) {
    realtype dt = 0.0, dr = 0.0;
    for (int col = 0; col < SPLIT_W; col++) {
      dt += c->wt[col][i] * x[col];
      dr += c->wr[col][i] * x[col];
    }
    b[s - 6 + i] -= dt;
    rb[nb - 6 + i] -= dr;
  }
  if (two) {
    job.phase = 1;
    gs_par2(solve_block, &job);
  } else {
    /* The same four cases for the backward sweeps' widths. */
    if (c->swaps_t && c->swaps_r)
      bwd_two(a, c->ut, 1, b, s, r, c->ur, 1, rb, nb, scale);
    else if (c->swaps_t)
      bwd_two(a, c->ut, 1, b, s, r, c->ur, 0, rb, nb, scale);
    else if (c->swaps_r)
      bwd_two(a, c->ut, 0, b, s, r, c->ur, 1, rb, nb, scale);
    else
      bwd_two(a, c->ut, 0, b, s, r, c->ur, 0, rb, nb, scale);
    for (int k = 0; k < 6; k++) b[k] *= scale;
    for (sunindextype k = 0; k < nb; k++) b[n - 1 - k] = rb[k] * scale;
  }
  for (int k = 0; k < SPLIT_W; k++) b[s + k] = x[k] * scale;
}

static int fast_band_setup(SUNLinearSolver S, SUNMatrix A) {
  SUNLinearSolverContent_Band c = (SUNLinearSolverContent_Band)S->content;
  if (A == NULL || SUNMatGetID(A) != SUNMATRIX_BAND) {
    c->last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  sunindextype n = SM_COLUMNS_B(A), mu = SM_UBAND_B(A), ml = SM_LBAND_B(A), smu = SM_SUBAND_B(A);
  sunindextype need = mu + ml < n - 1 ? mu + ml : n - 1;
  if (smu < need) {
    c->last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  GsBand *g = (GsBand *)S->content;
  g->split = mu == 3 && ml == 3 && smu == 6 && n >= SPLIT_MIN;
  if (g->split) {
    sunindextype e = split_setup(g, SM_COLS_B(A), n, c->pivots);
    if (e < 0) {
      c->last_flag = SUNLS_MEM_FAIL;
      return SUNLS_MEM_FAIL;
    }
    c->last_flag = e;
  } else {
    c->last_flag = band_factor(SM_COLS_B(A), n, mu, ml, smu, c->pivots);
  }
  return c->last_flag > 0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

/* x <- scale A^-1 b with the factors of the last setup (x may be b): the
 * two-chain solve reads b and writes x without a copy, and scales each
 * x_i as it stores it; the one-chain solve works in place in x. */
void gs_band_solve_into(SUNLinearSolver S, SUNMatrix A, N_Vector b, N_Vector x, realtype scale) {
  SUNLinearSolverContent_Band c = (SUNLinearSolverContent_Band)S->content;
  GsBand *g = (GsBand *)S->content;
  if (g->split) {
    split_solve(g, SM_COLS_B(A), SM_COLUMNS_B(A), c->pivots, N_VGetArrayPointer(b), N_VGetArrayPointer(x), scale);
    return;
  }
  if (x != b) N_VScale(1.0, b, x);
  band_solve(SM_COLS_B(A), SM_COLUMNS_B(A), SM_SUBAND_B(A), SM_LBAND_B(A), c->pivots, N_VGetArrayPointer(x));
  if (scale != 1.0) N_VScale(scale, x, x);
}

static int fast_band_solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype tol) {
  (void)tol;
  gs_band_solve_into(S, A, b, x, 1.0);
  ((SUNLinearSolverContent_Band)S->content)->last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

static int fast_band_free(SUNLinearSolver S) {
  if (S == NULL) return SUNLS_SUCCESS;
  GsBand *g = (GsBand *)S->content;
  if (g != NULL) {
    free(g->band.pivots);
    free(g->rdata);
    free(g->rcols);
    free(g->rpiv);
    free(g->rb);
    free(g->pdata);
    free(g);
    S->content = NULL;
  }
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

static SUNLinearSolver_Type fast_band_gettype(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_DIRECT;
}

static SUNLinearSolver_ID fast_band_getid(SUNLinearSolver S) {
  (void)S;
  return SUNLINEARSOLVER_CUSTOM;
}

static int fast_band_initialize(SUNLinearSolver S) {
  ((SUNLinearSolverContent_Band)S->content)->last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

static sunindextype fast_band_lastflag(SUNLinearSolver S) { return ((SUNLinearSolverContent_Band)S->content)->last_flag; }

static int fast_band_space(SUNLinearSolver S, long int *lenrw, long int *leniw) {
  *lenrw = 0;
  *leniw = 2 + ((SUNLinearSolverContent_Band)S->content)->N;
  return SUNLS_SUCCESS;
}

/* The band LU above as a linear solver of its own, made as SUNDIALS'
 * documentation describes for a user's solver (SUNLinSolNewEmpty and its
 * ops): a direct solver for the band matrix A (its storage's upper width
 * at least min(n - 1, mu + ml), for the fill-in) and vectors like y. Its
 * content is a GsBand, whose first fields are those of SUNLinSol_Band's
 * content (N, the pivots, the last flag), with the two-chain workspace
 * after them, freed by fast_band_free. NULL for another matrix or on
 * failure. */
SUNLinearSolver gs_band_solver(N_Vector y, SUNMatrix A, SUNContext ctx) {
  if (y == NULL || A == NULL || SUNMatGetID(A) != SUNMATRIX_BAND) return NULL;
  sunindextype n = SM_COLUMNS_B(A), mu = SM_UBAND_B(A), ml = SM_LBAND_B(A);
  sunindextype need = mu + ml < n - 1 ? mu + ml : n - 1;
  if (SM_ROWS_B(A) != n || SM_SUBAND_B(A) < need || N_VGetLength(y) != n) return NULL;
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (S == NULL) return NULL;
  GsBand *g = calloc(1, sizeof(GsBand));
  sunindextype *pivots = g == NULL ? NULL : malloc((size_t)n * sizeof(sunindextype));
  if (pivots == NULL) {
    free(g);
    SUNLinSolFreeEmpty(S);
    return NULL;
  }
  g->band.N = n;
  g->band.pivots = pivots;
  g->band.last_flag = SUNLS_SUCCESS;
  S->content = g;
  S->ops->gettype = fast_band_gettype;
  S->ops->getid = fast_band_getid;
  S->ops->initialize = fast_band_initialize;
  S->ops->setup = fast_band_setup;
  S->ops->solve = fast_band_solve;
  S->ops->lastflag = fast_band_lastflag;
  S->ops->space = fast_band_space;
  S->ops->free = fast_band_free;
  return S;
}

int gs_is_fast_band_solver(SUNLinearSolver S) { return S != NULL && S->ops->solve == fast_band_solve; }

realtype *gs_band_gammap(SUNLinearSolver S) { return &((GsBand *)S->content)->gammap; }
