/* Declarations that sundials-sys 0.6.2 (features cvodes, idas) does not bind. */
#include <sundials/sundials_version.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <cvodes/cvodes_bandpre.h>
#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_erkstep.h>
#include <arkode/arkode_mristep.h>
#include <arkode/arkode_bandpre.h>
#include "kernels.h"
