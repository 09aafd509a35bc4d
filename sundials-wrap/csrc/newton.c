/* ----------------------------------------------------------------------
 * Newton's method for CVODE's BDF with the band solver above: SUNDIALS'
 * SUNNonlinSol_Newton (the same iteration, counters, convergence test and
 * retry with a fresh Jacobian), but with the linear solve done here
 * instead of through CVODE's linear-solver interface (cvLsSolve), which
 * around every solve zeroes its own x, copies b into x, copies x back and,
 * when gamma has changed since the last setup, scales the result by
 * 2/(1 + gamma/gamma_p): four passes over the vectors, and a fifth for
 * Newton's negated residual. Here the residual is solved in place, the
 * solution scaled as it is stored (band_solve_into) and subtracted from
 * the correction: A^-1 (-r) = -(A^-1 r) to the bit, so the iterates, and
 * every step CVODE takes, are those of SUNDIALS' own Newton (tested in
 * sundials-wrap/tests/robertson.rs). gamma_p is gamma at the last call
 * of CVODE's setup by either Newton solver, which is where CVODE sets its
 * own; it is kept with the factors (gs_band_gammap).
 *
 * The same solver serves CVODES' staggered sensitivities
 * (gs_fast_newton_sens): its vectors are then SUNDIALS' sensitivity
 * wrappers, one vector per parameter, each solved in place with the same
 * factors and scaling as CVODES' own loop of cvLsSolve calls would.
 * ---------------------------------------------------------------------- */
#include <stdlib.h>
#include <cvodes/cvodes.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

#include "kernels.h"
#include "kernels_internal.h"

/* SUNDIALS' sensitivity wrapper vector (sundials_nvector_senswrapper.h of
 * 6.4, a header Debian's package does not install; the library exports
 * the function): its content's layout, the wrapped vectors and their
 * number, and its constructor, count clones of w. */
typedef struct {
  N_Vector *vecs;
  int nvecs;
  booleantype own_vecs;
} GsSensWrapper;
N_Vector N_VNew_SensWrapper(int count, N_Vector w);

typedef struct {
  SUNNonlinSolSysFn sys;
  SUNNonlinSolLSetupFn lsetup;
  SUNNonlinSolConvTestFn ctest;
  void *ctest_data;
  N_Vector delta;
  SUNLinearSolver ls; /* a band solver made by gs_band_solver */
  SUNMatrix a;        /* its matrix */
  int sens;           /* whether the vectors are sensitivity wrappers */
  int maxiters, curiter;
  long niters, nconvfails;
  booleantype jcur;
} GsNewton;

#define GN(S) ((GsNewton *)(S)->content)

static SUNNonlinearSolver_Type gn_gettype(SUNNonlinearSolver S) {
  (void)S;
  return SUNNONLINEARSOLVER_ROOTFIND;
}

static int gn_initialize(SUNNonlinearSolver S) {
  if (GN(S)->sys == NULL || GN(S)->ctest == NULL) return SUN_NLS_MEM_NULL;
  GN(S)->jcur = SUNFALSE;
  return SUN_NLS_SUCCESS;
}

static int gn_solve(SUNNonlinearSolver S, N_Vector y0, N_Vector ycor, N_Vector w, realtype tol,
                    booleantype call_lsetup, void *mem) {
  (void)y0;
  GsNewton *g = GN(S);
  N_Vector delta = g->delta;
  realtype *gammap = gs_band_gammap(g->ls);
  booleantype jbad = SUNFALSE;
  int r;
  if (call_lsetup && g->lsetup == NULL) return SUN_NLS_MEM_NULL;
  g->niters = 0;
  g->nconvfails = 0;
  for (;;) {
    r = g->sys(ycor, delta, mem); /* the residual, into delta */
    if (r != SUN_NLS_SUCCESS) break;
    if (call_lsetup) {
      r = g->lsetup(jbad, &g->jcur, mem);
      /* CVODE sets its gamma_p in the setup, whether or not it succeeded. */
      if (CVodeGetCurrentGamma(mem, gammap) != CV_SUCCESS) return SUN_NLS_MEM_NULL;
      if (r != SUN_NLS_SUCCESS) break;
    }
    /* CVODE's scaling of the correction after a change of gamma (its
     * gamrat; gamma is fixed during a solve, gamma_p changes at a setup). */
    realtype gamma, scale = 1.0;
    if (CVodeGetCurrentGamma(mem, &gamma) != CV_SUCCESS) return SUN_NLS_MEM_NULL;
    if (*gammap != 0.0) {
      realtype gamrat = gamma / *gammap;
      if (gamrat != 1.0) scale = 2.0 / (1.0 + gamrat);
    }
    g->curiter = 0;
    for (;;) {
      g->niters++;
      if (((SUNLinearSolverContent_Band)g->ls->content)->last_flag != 0) { /* no factors to solve with */
        r = SUN_NLS_CONV_RECVR;
        break;
      }
      if (g->sens) {
        GsSensWrapper *w = (GsSensWrapper *)delta->content;
        for (int i = 0; i < w->nvecs; i++) gs_band_solve_into(g->ls, g->a, w->vecs[i], w->vecs[i], scale);
      } else {
        gs_band_solve_into(g->ls, g->a, delta, delta, scale);
      }
      /* delta holds -(Newton's update): ycor + update = ycor - delta. */
      N_VLinearSum(1.0, ycor, -1.0, delta, ycor);
      r = g->ctest(S, ycor, delta, tol, w, g->ctest_data); /* a norm of delta: its sign does not matter */
      if (r == SUN_NLS_SUCCESS) {
        g->jcur = SUNFALSE;
        return SUN_NLS_SUCCESS;
      }
      if (r != SUN_NLS_CONTINUE) break;
      g->curiter++;
      if (g->curiter >= g->maxiters) {
        r = SUN_NLS_CONV_RECVR;
        break;
      }
      r = g->sys(ycor, delta, mem);
      if (r != SUN_NLS_SUCCESS) break;
    }
    /* A recoverable failure with a Jacobian that may be stale: again, from
     * a zero correction, with a fresh one. */
    if (r > 0 && !g->jcur && g->lsetup != NULL) {
      g->nconvfails++;
      call_lsetup = SUNTRUE;
      jbad = SUNTRUE;
      N_VConst(0.0, ycor);
      continue;
    }
    break;
  }
  g->nconvfails++;
  return r;
}

static int gn_free(SUNNonlinearSolver S) {
  if (S == NULL) return SUN_NLS_SUCCESS;
  if (S->content != NULL) {
    if (GN(S)->delta != NULL) N_VDestroy(GN(S)->delta);
    free(S->content);
    S->content = NULL;
  }
  SUNNonlinSolFreeEmpty(S);
  return SUN_NLS_SUCCESS;
}

static int gn_setsysfn(SUNNonlinearSolver S, SUNNonlinSolSysFn f) {
  if (f == NULL) return SUN_NLS_ILL_INPUT;
  GN(S)->sys = f;
  return SUN_NLS_SUCCESS;
}
static int gn_setlsetupfn(SUNNonlinearSolver S, SUNNonlinSolLSetupFn f) {
  GN(S)->lsetup = f;
  return SUN_NLS_SUCCESS;
}
static int gn_setlsolvefn(SUNNonlinearSolver S, SUNNonlinSolLSolveFn f) {
  (void)S; /* the solve is done here (band_solve_into) */
  (void)f;
  return SUN_NLS_SUCCESS;
}
static int gn_setctestfn(SUNNonlinearSolver S, SUNNonlinSolConvTestFn f, void *data) {
  if (f == NULL) return SUN_NLS_ILL_INPUT;
  GN(S)->ctest = f;
  GN(S)->ctest_data = data;
  return SUN_NLS_SUCCESS;
}
static int gn_setmaxiters(SUNNonlinearSolver S, int m) {
  if (m < 1) return SUN_NLS_ILL_INPUT;
  GN(S)->maxiters = m;
  return SUN_NLS_SUCCESS;
}
static int gn_getnumiters(SUNNonlinearSolver S, long *n) {
  *n = GN(S)->niters;
  return SUN_NLS_SUCCESS;
}
static int gn_getcuriter(SUNNonlinearSolver S, int *m) {
  *m = GN(S)->curiter;
  return SUN_NLS_SUCCESS;
}
static int gn_getnumconvfails(SUNNonlinearSolver S, long *n) {
  *n = GN(S)->nconvfails;
  return SUN_NLS_SUCCESS;
}

/* The Newton solver above, solving with ls (a band solver that
 * gs_band_solver made) and its matrix a, for vectors like y, or (count >
 * 0) for sensitivity wrappers of count vectors like y. NULL if ls is not
 * such a solver or on failure. */
static SUNNonlinearSolver gn_make(N_Vector y, SUNLinearSolver ls, SUNMatrix a, int count) {
  if (y == NULL || ls == NULL || a == NULL || !gs_is_fast_band_solver(ls) || SUNMatGetID(a) != SUNMATRIX_BAND)
    return NULL;
  SUNNonlinearSolver S = SUNNonlinSolNewEmpty(y->sunctx);
  if (S == NULL) return NULL;
  GsNewton *g = calloc(1, sizeof(GsNewton));
  if (g == NULL) {
    SUNNonlinSolFreeEmpty(S);
    return NULL;
  }
  S->content = g;
  S->ops->gettype = gn_gettype;
  S->ops->initialize = gn_initialize;
  S->ops->solve = gn_solve;
  S->ops->free = gn_free;
  S->ops->setsysfn = gn_setsysfn;
  S->ops->setlsetupfn = gn_setlsetupfn;
  S->ops->setlsolvefn = gn_setlsolvefn;
  S->ops->setctestfn = gn_setctestfn;
  S->ops->setmaxiters = gn_setmaxiters;
  S->ops->getnumiters = gn_getnumiters;
  S->ops->getcuriter = gn_getcuriter;
  S->ops->getnumconvfails = gn_getnumconvfails;
  g->ls = ls;
  g->a = a;
  g->sens = count > 0;
  g->maxiters = 3;
  g->delta = count > 0 ? N_VNew_SensWrapper(count, y) : N_VClone(y);
  if (g->delta == NULL) {
    gn_free(S);
    return NULL;
  }
  return S;
}

/* The Newton solver above for CVODE's state; y a template vector. */
SUNNonlinearSolver gs_fast_newton(N_Vector y, SUNLinearSolver ls, SUNMatrix a) { return gn_make(y, ls, a, 0); }

/* The Newton solver above for CVODES' staggered sensitivities of count
 * parameters (to attach with CVodeSetNonlinearSolverSensStg), with the
 * state's ls and a; y the state's template vector. */
SUNNonlinearSolver gs_fast_newton_sens(int count, N_Vector y, SUNLinearSolver ls, SUNMatrix a) {
  return count > 0 ? gn_make(y, ls, a, count) : NULL;
}
