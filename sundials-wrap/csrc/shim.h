/* Functions over SUNDIALS macros, which bindgen cannot bind. */
#include <sundials/sundials_matrix.h>
const char *gs_header_version(void);
double *gs_band_element(SUNMatrix A, sunindextype i, sunindextype j);
double *gs_dense_element(SUNMatrix A, sunindextype i, sunindextype j);
/* Optimised replacements for Debian's SUNDIALS kernels (see shim.c). */
#include <sundials/sundials_nvector.h>
#include <sundials/sundials_linearsolver.h>
int gs_fast_kernels_enabled(void);
void gs_fast_vector_ops(N_Vector v);
int gs_fast_band_solver(SUNLinearSolver S);
int gs_fast_band_matrix(SUNMatrix A);
int gs_band_linsys(SUNMatrix A, SUNMatrix J, double gamma);
#include <sundials/sundials_nonlinearsolver.h>
SUNNonlinearSolver gs_fast_newton(N_Vector y, SUNLinearSolver ls, SUNMatrix a);
