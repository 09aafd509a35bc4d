/* Declarations that sundials-sys 0.6.2 (features cvode, ida) does not bind. */
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <cvode/cvode_bandpre.h>
#include "kernels.h"
