/* Band matrix operations (kernels.h states the contract): SUNMatrix_Band's
 * zero, copy, scale-add-identity and clone, and CVODE's linear system
 * I - gamma J formed in one pass. */
#include <string.h>
#include <sunmatrix/sunmatrix_band.h>

#include "kernels.h"
#include "kernels_internal.h"

/* Band matrix operations (SUNMatrix_Band's zero, copy, scale-add-identity,
 * clone), which CVODE and IDA call at every linear-solver setup, optimised.
 * Zero and scale-add-identity touch the same entries as SUNDIALS' (the
 * whole storage; rows j - mu .. j + ml of each column); copy copies the
 * whole storage, fill-in rows included, which band_factor zeroes anyway. A clone gets these ops too, so CVODE's saved
 * Jacobian copy is fast as well. Dimensions that differ fall back to
 * SUNDIALS' own SUNMatCopy_Band (which reallocates). */
static void fast_band_ops(SUNMatrix A);

static int fast_band_zero(SUNMatrix A) {
  realtype *d = SM_DATA_B(A);
  sunindextype n = SM_LDATA_B(A);
  for (sunindextype k = 0; k < n; k++) d[k] = 0.0;
  return SUNMAT_SUCCESS;
}

static int fast_band_copy(SUNMatrix A, SUNMatrix B) {
  if (SUNMatGetID(B) != SUNMATRIX_BAND || SM_COLUMNS_B(A) != SM_COLUMNS_B(B) || SM_UBAND_B(A) != SM_UBAND_B(B) ||
      SM_LBAND_B(A) != SM_LBAND_B(B) || SM_SUBAND_B(A) != SM_SUBAND_B(B))
    return SUNMatCopy_Band(A, B);
  const realtype *a = SM_DATA_B(A);
  realtype *b = SM_DATA_B(B);
  sunindextype n = SM_LDATA_B(A);
  for (sunindextype k = 0; k < n; k++) b[k] = a[k];
  return SUNMAT_SUCCESS;
}

static int fast_band_scaleaddi(realtype c, SUNMatrix A) {
  sunindextype n = SM_COLUMNS_B(A), mu = SM_UBAND_B(A), ml = SM_LBAND_B(A);
  for (sunindextype j = 0; j < n; j++) {
    realtype *col = SM_COLUMN_B(A, j); /* points at the diagonal */
    for (sunindextype i = -mu; i <= ml; i++) col[i] *= c;
    col[0] += 1.0;
  }
  return SUNMAT_SUCCESS;
}

static SUNMatrix fast_band_clone(SUNMatrix A) {
  SUNMatrix B = SUNMatClone_Band(A);
  if (B != NULL) fast_band_ops(B);
  return B;
}

static void fast_band_ops(SUNMatrix A) {
  A->ops->zero = fast_band_zero;
  A->ops->copy = fast_band_copy;
  A->ops->scaleaddi = fast_band_scaleaddi;
  A->ops->clone = fast_band_clone;
}

/* CVODE's linear system A = I - gamma J, from a saved band Jacobian J with
 * A's bandwidths (J's stored upper bandwidth may be smaller: it needs no
 * fill-in room): the band of A, rows j - mu .. j + ml of each column j, in
 * one pass. The same arithmetic as CVODE's own path (SUNMatZero(A), the
 * Jacobian into A, SUNMatCopy(A, savedJ), SUNMatScaleAddI(-gamma, A)),
 * which passes over A three times and over savedJ once. A's fill-in rows
 * are left as they are: the band LU (band_factor_w) zeroes them. Returns 0,
 * or -1 when the matrices do not match. */
/* gs_band_linsys for the coupled model's widths (3/3): each column's seven
 * entries with a constant trip count (unrolled, four at a time), the
 * diagonal's `c J + 1` as the general loop's `c J`, then `+= 1`. */
VEC static void band_linsys_33(realtype *a, sunindextype lda, sunindextype smua, const realtype *jd, sunindextype ldj,
                               sunindextype smuj, sunindextype j0, sunindextype j1, realtype c) {
  for (sunindextype j = j0; j < j1; j++) {
    realtype *ac = a + j * lda + smua - 3; /* rows j-3 .. j+3 */
    const realtype *jc = jd + j * ldj + smuj - 3;
    realtype t[7];
    for (int i = 0; i < 7; i++) t[i] = jc[i] * c;
    t[3] += 1.0;
    for (int i = 0; i < 7; i++) ac[i] = t[i];
  }
}

/* band_linsys_33's columns, in two halves from GS_PAR_MIN columns on (gs_split). */
typedef struct {
  realtype *a, c;
  const realtype *jd;
  sunindextype lda, smua, ldj, smuj;
} LinsysJob;

static void linsys_range(void *job, sunindextype j0, sunindextype j1, int half) {
  (void)half;
  LinsysJob *j = job;
  band_linsys_33(j->a, j->lda, j->smua, j->jd, j->ldj, j->smuj, j0, j1, j->c);
}

int gs_band_linsys(SUNMatrix A, SUNMatrix J, double gamma) {
  if (A == NULL || J == NULL || SUNMatGetID(A) != SUNMATRIX_BAND || SUNMatGetID(J) != SUNMATRIX_BAND ||
      SM_COLUMNS_B(A) != SM_COLUMNS_B(J) || SM_UBAND_B(A) != SM_UBAND_B(J) || SM_LBAND_B(A) != SM_LBAND_B(J))
    return -1;
  sunindextype n = SM_COLUMNS_B(A), mu = SM_UBAND_B(A), ml = SM_LBAND_B(A);
  realtype c = -gamma;
  if (mu == 3 && ml == 3) {
    LinsysJob job = {.a = SM_DATA_B(A), .c = c, .jd = SM_DATA_B(J), .lda = SM_LDIM_B(A), .smua = SM_SUBAND_B(A),
                     .ldj = SM_LDIM_B(J), .smuj = SM_SUBAND_B(J)};
    gs_split(n, linsys_range, &job);
    return 0;
  }
  for (sunindextype j = 0; j < n; j++) {
    realtype *a = SM_COLUMN_B(A, j); /* both point at the diagonal */
    const realtype *jc = SM_COLUMN_B(J, j);
    for (sunindextype i = -mu; i <= ml; i++) a[i] = jc[i] * c;
    a[0] += 1.0;
  }
  return 0;
}

/* Installs the band matrix operations above; returns 1 if it did. */
int gs_fast_band_matrix(SUNMatrix A) {
  if (A == NULL || SUNMatGetID(A) != SUNMATRIX_BAND) return 0;
  fast_band_ops(A);
  return 1;
}
