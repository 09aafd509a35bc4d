/* Functions over SUNDIALS macros, which bindgen cannot bind. */
#include <sundials/sundials_matrix.h>
const char *gs_header_version(void);
double *gs_band_element(SUNMatrix A, sunindextype i, sunindextype j);
double *gs_dense_element(SUNMatrix A, sunindextype i, sunindextype j);
