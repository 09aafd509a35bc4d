/* The SUNDIALS macros that sundials-wrap needs as functions. The Rust side
 * computes band and dense offsets itself (faster, inlined); these are the
 * reference it is tested against. */
#include <sundials/sundials_config.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>
#include "kernels.h"

const char *gs_header_version(void) { return SUNDIALS_VERSION; }

double *gs_band_element(SUNMatrix A, sunindextype i, sunindextype j) {
  return &SM_ELEMENT_B(A, i, j);
}

double *gs_dense_element(SUNMatrix A, sunindextype i, sunindextype j) {
  return &SM_ELEMENT_D(A, i, j);
}
