/* Declarations that sundials-sys 0.6.2 (features cvodes, idas) does not bind. */
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <cvodes/cvodes_bandpre.h>
#include "kernels.h"
