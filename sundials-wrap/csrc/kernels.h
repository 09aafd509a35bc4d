/* sundials-wrap's C kernels: what each function does, which SUNDIALS
 * function it replaces, and how equal the two are. The Rust side installs
 * them where SolverOptions::kernels is "optimised" (the default) and never
 * where it is "sundials"; the functions themselves read no environment.
 *
 * They rely on the layout of SUNDIALS 6.4's public structs (the ops tables,
 * SUNLinSol_Band's content, which band_lu.c extends in place) and on
 * CVODE 6.4's use of its nonlinear solver (newton.c), so they are compiled
 * against 6.4.x headers only. */
#ifndef GS_KERNELS_H
#define GS_KERNELS_H

#include <sundials/sundials_config.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <sundials/sundials_nvector.h>

#if SUNDIALS_VERSION_MAJOR != 6 || SUNDIALS_VERSION_MINOR != 4
#error "sundials-wrap's kernels extend SUNDIALS 6.4's structs in place (SUNLinSol_Band's content, the ops tables) and follow CVODE 6.4's Newton interface; these headers are another version. Install Debian 12's libsundials-dev (6.4.1)."
#endif

/* ---- macros.c: SUNDIALS' macros as functions (references for tests) ---- */

/* SUNDIALS_VERSION of the headers compiled against. */
const char *gs_header_version(void);
/* &SM_ELEMENT_B(A, i, j) and &SM_ELEMENT_D(A, i, j). */
double *gs_band_element(SUNMatrix A, sunindextype i, sunindextype j);
double *gs_dense_element(SUNMatrix A, sunindextype i, sunindextype j);

/* ---- pool.c ------------------------------------------------------------
 * A second thread for the kernels of large systems. A pool has no thread
 * until a kernel first splits a loop while the pool is the calling
 * thread's current one (gs_pool_enter .. gs_pool_leave, around CVode and
 * IDASolve); gs_pool_free joins its thread. The kernels split loops over
 * GS_PAR_MIN elements or more in two halves: the same operations either
 * way, so the results do not depend on whether a pool is current. */
typedef struct GsPool GsPool;
/* NULL when out of memory. */
GsPool *gs_pool_new(void);
void gs_pool_free(GsPool *pool);
/* Makes pool the calling thread's current pool; returns the previous one,
 * for gs_pool_leave. */
GsPool *gs_pool_enter(GsPool *pool);
void gs_pool_leave(GsPool *previous);
/* Runs fn(ctx, 0) and fn(ctx, 1), on two threads when the calling thread
 * has a current pool that is not already running a job (else in turn);
 * returns when both have. */
void gs_par2(void (*fn)(void *ctx, int half), void *ctx);
/* 2 when gs_par2 would now run on two threads, else 1. */
int gs_pool_threads(void);
/* The calling thread's floating-point mode (x86-64: MXCSR; 0 elsewhere),
 * and its restoration; a pool's worker runs each job in its caller's. */
unsigned gs_fp_mode(void);
void gs_fp_restore(unsigned mode);
/* Makes the calling thread flush subnormal results and operands to zero
 * (x86-64: MXCSR's FTZ and DAZ; nothing elsewhere); returns the previous
 * mode, for gs_fp_restore. Arithmetic on subnormals (below 2.2e-308) is
 * slow on the x86 cores measured (handled in microcode: whole solves of a
 * large grid took 2.3 times as long); a solver whose tolerances are above
 * 1e-300 cannot tell them from zero. */
unsigned gs_flush_subnormals(void);
/* Where the kernels split a loop over n elements (a multiple of 8). */
sunindextype gs_half(sunindextype n);
/* A loop over n elements: range(ctx, 0, n, 0) below GS_PAR_MIN (returns
 * 0), else range over [0, gs_half(n)) as half 0 and [gs_half(n), n) as
 * half 1 through gs_par2 (returns 1). */
int gs_split(sunindextype n, void (*range)(void *ctx, sunindextype lo, sunindextype hi, int half), void *ctx);
/* Loops over this many elements or more split in two halves. */
#define GS_PAR_MIN 4096

/* ---- vector_ops.c ------------------------------------------------------
 * Installs into a serial vector's ops table (inherited by its clones):
 *   N_VLinearSum, N_VScale, N_VConst, N_VProd, N_VDiv, N_VAbs, N_VInv,
 *   N_VAddConst, N_VLinearCombination, N_VScaleAddMulti: bit for bit equal
 *     to N_V*_Serial (the same operations per element, in SUNDIALS' order;
 *     an AVX2 clone without FMA, so nothing is contracted);
 *   N_VWSqrSumLocal, N_VWrmsNorm: sums in four partial sums, N_VDotProd
 *     in order (from GS_PAR_MIN elements on, in each half, then the two
 *     added), equal to SUNDIALS' to rounding (relative 4 n eps);
 *   N_VMaxNorm: bit for bit.
 * Vectors that are not serial are left alone. */
void gs_fast_vector_ops(N_Vector v);

/* ---- band_lu.c ---------------------------------------------------------
 * A band linear solver of its own (SUNLinSolNewEmpty: a direct solver,
 * SUNLINEARSOLVER_CUSTOM) in place of SUNLinSol_Band, for the band matrix
 * A and vectors like y; its setup and solve replace SUNLinSolSetup_Band
 * and SUNLinSolSolve_Band (SUNDIALS' bandGBTRF/bandGBTRS): LU with partial
 * pivoting in the matrix's storage and a pivots array. Not bit for bit: U is
 * stored as D U' (unit upper triangular U' and the pivots' reciprocals),
 * multiply-adds may be fused, and for widths 3/3 at n >= 64 the two-chain
 * LU pivots within each block and within the 3x3 separator (from
 * GS_PAR_MIN unknowns on, the blocks' setups and sweeps are gs_par2's two
 * halves: the same operations); the solution solves A x = b to rounding
 * (tested to 1e-12 of the x that made b).
 * NULL if A is not a square band matrix with room for the fill-in. */
SUNLinearSolver gs_band_solver(N_Vector y, SUNMatrix A, SUNContext ctx);

/* ---- band_matrix.c -----------------------------------------------------
 * Installs into a band matrix (and its clones): SUNMatZero_Band,
 * SUNMatCopy_Band, SUNMatScaleAddI_Band, SUNMatClone_Band, bit for bit
 * (copy also copies the fill-in rows, which the LU overwrites).
 * Returns 1 if installed, 0 if A is not a band matrix. */
int gs_fast_band_matrix(SUNMatrix A);
/* CVODE's linear system A = I - gamma J from a saved band Jacobian J
 * without fill-in room (widths 3/3 only), in one pass: bit for bit equal
 * to SUNMatCopy + SUNMatScaleAddI(-gamma, A) (from GS_PAR_MIN columns
 * on, in gs_par2's two halves). 0, or -1 for other widths. */
int gs_band_linsys(SUNMatrix A, SUNMatrix J, double gamma);

/* ---- newton.c ----------------------------------------------------------
 * A Newton solver for CVODE's BDF with a band solver made by
 * gs_band_solver (ls) and its matrix (a); y a template.
 * Replaces SUNNonlinSol_Newton with the same iteration, counters,
 * convergence test and retry, solving in place (no cvLsSolve copies):
 * the same iterates and steps as SUNDIALS' Newton, bit for bit (tested).
 * NULL if ls is not such a solver or on failure. */
SUNNonlinearSolver gs_fast_newton(N_Vector y, SUNLinearSolver ls, SUNMatrix a);
/* The same Newton iteration for CVODES' staggered sensitivities (attached
 * with CVodeSetNonlinearSolverSensStg): each parameter's correction solved
 * in place with the state's factors, as CVODES' cvLsSolve would (the same
 * iterates), without its copies; count parameters. NULL if ls is not
 * such a solver. */
SUNNonlinearSolver gs_fast_newton_sens(int count, N_Vector y, SUNLinearSolver ls, SUNMatrix a);

#endif
