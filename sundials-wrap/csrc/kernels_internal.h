/* What the kernels' files share (not part of the Rust interface). */
#ifndef GS_KERNELS_INTERNAL_H
#define GS_KERNELS_INTERNAL_H

#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

/* Clones chosen at load time where the CPU has the instructions (GCC's
 * target_clones, an ifunc): VEC for element-wise loops (AVX2, no FMA, so
 * the arithmetic is that of the default clone), FMA for the band LU's
 * chains of multiply-adds (x86-64-v3: AVX2 and fused multiply-adds). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define VEC __attribute__((target_clones("avx2", "default")))
#define FMA __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define VEC
#define FMA
#endif

/* Whether S is a solver made by gs_band_solver. */
int gs_is_fast_band_solver(SUNLinearSolver S);
/* x <- scale A^-1 b with the factors of S's last setup (x may be b). */
void gs_band_solve_into(SUNLinearSolver S, SUNMatrix A, N_Vector b, N_Vector x, realtype scale);
/* Where gamma at CVODE's last setup of S's factors is kept: CVODE's gamma_p,
 * which each Newton solver using S (the state's, the sensitivities') sets
 * after a setup it asks for and reads for the scaling of its solves. */
realtype *gs_band_gammap(SUNLinearSolver S);

#endif
