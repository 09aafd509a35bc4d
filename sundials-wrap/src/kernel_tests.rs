//! Each optimised kernel (csrc/kernels.h) against the SUNDIALS function it
//! replaces, on both settings of [`Kernels`]: with `Sundials` the objects
//! keep SUNDIALS' own functions; with `Optimised` they get the kernels,
//! which give what `kernels.h` says — the same bits for the element-wise
//! vector operations, the band matrix operations and `I - gamma J`, and
//! equality to rounding for the weighted norms and the band LU. (The band
//! LU against the `x` that made `b`, with row interchanges, and the Newton
//! solver against SUNDIALS' own, step for step, have their own tests:
//! `linsol.rs` and `tests/fast_newton.rs` of the main crate.)

use crate::context::Context;
use crate::ffi;
use crate::linsol;
use crate::matrix::Matrix;
use crate::nvector::NVector;
use crate::options::Shape;
use crate::solver_options::{Kernels, LinearSolverKind, PreconditionerKind};

const N: usize = 37;

fn data(seed: f64) -> Vec<f64> {
    (0..N).map(|i| (seed * (i as f64 + 1.0)).sin() * 3.0 + 0.1 * seed).collect()
}

fn both() -> [Context; 2] {
    [Context::new(Kernels::Sundials).unwrap(), Context::new(Kernels::Optimised).unwrap()]
}

/// A vector of `ctx` and a vector of `plain` (SUNDIALS' own operations)
/// with the same data.
fn pair(ctx: &Context, plain: &Context, v: &[f64]) -> (NVector, NVector) {
    (NVector::from_slice(ctx, v).unwrap(), NVector::from_slice(plain, v).unwrap())
}

fn bits(a: &[f64]) -> Vec<u64> {
    a.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn vector_kernels_equal_sundials_serial_operations() {
    let plain = Context::new(Kernels::Sundials).unwrap();
    for ctx in both() {
        let optimised = ctx.optimised();
        let (x, xs) = pair(&ctx, &plain, &data(0.7));
        let (y, ys) = pair(&ctx, &plain, &data(1.3));
        let (w, ws) = pair(&ctx, &plain, &data(2.1).iter().map(|v| v.abs() + 0.5).collect::<Vec<_>>());
        let (z, zs) = pair(&ctx, &plain, &[0.0; N]);
        // SAFETY: live serial vectors of length N; each call writes z (or
        // zs) only; the ops tables are those the contexts installed.
        unsafe {
            let installed = (*(*x.raw).ops).nvlinearsum.map(|f| f as usize) != Some(ffi::N_VLinearSum_Serial as *const () as usize);
            assert_eq!(installed, optimised, "kernels {:?}: the ops table", ctx.kernels);
            let same = |what: &str, z: &NVector, zs: &NVector| assert_eq!(bits(z.as_slice()), bits(zs.as_slice()), "{what}");
            ffi::N_VLinearSum(0.3, x.raw, -1.7, y.raw, z.raw);
            ffi::N_VLinearSum_Serial(0.3, xs.raw, -1.7, ys.raw, zs.raw);
            same("N_VLinearSum", &z, &zs);
            ffi::N_VScale(-2.5, x.raw, z.raw);
            ffi::N_VScale_Serial(-2.5, xs.raw, zs.raw);
            same("N_VScale", &z, &zs);
            ffi::N_VConst(0.125, z.raw);
            ffi::N_VConst_Serial(0.125, zs.raw);
            same("N_VConst", &z, &zs);
            ffi::N_VProd(x.raw, y.raw, z.raw);
            ffi::N_VProd_Serial(xs.raw, ys.raw, zs.raw);
            same("N_VProd", &z, &zs);
            ffi::N_VDiv(x.raw, w.raw, z.raw);
            ffi::N_VDiv_Serial(xs.raw, ws.raw, zs.raw);
            same("N_VDiv", &z, &zs);
            ffi::N_VAbs(x.raw, z.raw);
            ffi::N_VAbs_Serial(xs.raw, zs.raw);
            same("N_VAbs", &z, &zs);
            ffi::N_VInv(w.raw, z.raw);
            ffi::N_VInv_Serial(ws.raw, zs.raw);
            same("N_VInv", &z, &zs);
            ffi::N_VAddConst(x.raw, 0.75, z.raw);
            ffi::N_VAddConst_Serial(xs.raw, 0.75, zs.raw);
            same("N_VAddConst", &z, &zs);
            let mut c = [0.5, -1.25, 2.0];
            let mut xv = [x.raw, y.raw, w.raw];
            let mut xsv = [xs.raw, ys.raw, ws.raw];
            assert_eq!(ffi::N_VLinearCombination(3, c.as_mut_ptr(), xv.as_mut_ptr(), z.raw), 0);
            assert_eq!(ffi::N_VLinearCombination_Serial(3, c.as_mut_ptr(), xsv.as_mut_ptr(), zs.raw), 0);
            same("N_VLinearCombination", &z, &zs);
            let (z2, z2s) = pair(&ctx, &plain, &[0.0; N]);
            let mut yv = [y.raw, w.raw];
            let mut ysv = [ys.raw, ws.raw];
            let mut zv = [z.raw, z2.raw];
            let mut zsv = [zs.raw, z2s.raw];
            assert_eq!(ffi::N_VScaleAddMulti(2, c.as_mut_ptr(), x.raw, yv.as_mut_ptr(), zv.as_mut_ptr()), 0);
            assert_eq!(ffi::N_VScaleAddMulti_Serial(2, c.as_mut_ptr(), xs.raw, ysv.as_mut_ptr(), zsv.as_mut_ptr()), 0);
            same("N_VScaleAddMulti", &z, &zs);
            same("N_VScaleAddMulti", &z2, &z2s);
            assert_eq!(ffi::N_VMaxNorm(x.raw).to_bits(), ffi::N_VMaxNorm_Serial(xs.raw).to_bits(), "N_VMaxNorm");
            // The sums: to rounding (four partial sums), n eps relative.
            let close = |what: &str, a: f64, b: f64| {
                assert!((a - b).abs() <= N as f64 * f64::EPSILON * b.abs(), "{what}: {a} against {b}");
                if !optimised {
                    assert_eq!(a.to_bits(), b.to_bits(), "{what} with SUNDIALS' kernels");
                }
            };
            close("N_VWrmsNorm", ffi::N_VWrmsNorm(x.raw, w.raw), ffi::N_VWrmsNorm_Serial(xs.raw, ws.raw));
            close("N_VWSqrSumLocal", ffi::N_VWSqrSumLocal(x.raw, w.raw), ffi::N_VWSqrSumLocal_Serial(xs.raw, ws.raw));
            close("N_VDotProd", ffi::N_VDotProd(x.raw, y.raw), ffi::N_VDotProd_Serial(xs.raw, ys.raw));
        }
    }
}

/// Fills the band of `m` (n x n, widths upper/lower) with fixed values.
fn fill_band(m: &Matrix, n: usize, upper: usize, lower: usize) {
    for j in 0..n {
        for i in j.saturating_sub(upper)..(j + lower + 1).min(n) {
            // SAFETY: (i, j) lies in the band of the live matrix m.
            unsafe { *ffi::gs_band_element(m.raw, i as _, j as _) = ((7 * i + 3 * j) % 17) as f64 / 9.0 - 0.8 + if i == j { 6.0 } else { 0.0 } };
        }
    }
}

/// The whole storage of a band matrix.
fn storage(m: &Matrix) -> Vec<u64> {
    // SAFETY: a live band matrix; its data holds SM_LDATA_B doubles.
    unsafe {
        let len = (ffi::SUNBandMatrix_LDim(m.raw) * ffi::SUNBandMatrix_Columns(m.raw)) as usize;
        bits(std::slice::from_raw_parts(ffi::SUNBandMatrix_Data(m.raw), len))
    }
}

#[test]
fn band_matrix_kernels_equal_sundials_band_operations() {
    let (n, upper, lower) = (23usize, 3usize, 2usize);
    let plain = Context::new(Kernels::Sundials).unwrap();
    for ctx in both() {
        let (a, b) = (Matrix::band(&ctx, n, upper, lower).unwrap(), Matrix::band(&plain, n, upper, lower).unwrap());
        // SAFETY: live band matrices of the same shape; the calls go through
        // each matrix's ops table (ours or SUNDIALS').
        unsafe {
            let installed = (*(*a.raw).ops).scaleaddi.map(|f| f as usize) != Some(ffi::SUNMatScaleAddI_Band as *const () as usize);
            assert_eq!(installed, ctx.optimised(), "kernels {:?}: the ops table", ctx.kernels);
            fill_band(&a, n, upper, lower);
            fill_band(&b, n, upper, lower);
            assert_eq!(ffi::SUNMatScaleAddI(-0.37, a.raw), 0);
            assert_eq!(ffi::SUNMatScaleAddI_Band(-0.37, b.raw), 0);
            assert_eq!(storage(&a), storage(&b), "SUNMatScaleAddI");
            let (ca, cb) = (Matrix::band(&ctx, n, upper, lower).unwrap(), Matrix::band(&plain, n, upper, lower).unwrap());
            assert_eq!(ffi::SUNMatCopy(a.raw, ca.raw), 0);
            assert_eq!(ffi::SUNMatCopy_Band(b.raw, cb.raw), 0);
            // Copy: the band (the fill-in rows need not match: the LU overwrites them).
            for j in 0..n {
                for i in (0..n).filter(|&i| j <= i + upper && i <= j + lower) {
                    let (x, y) = (*ffi::gs_band_element(ca.raw, i as _, j as _), *ffi::gs_band_element(cb.raw, i as _, j as _));
                    assert_eq!(x.to_bits(), y.to_bits(), "SUNMatCopy ({i}, {j})");
                }
            }
            assert_eq!(ffi::SUNMatZero(a.raw), 0);
            assert_eq!(ffi::SUNMatZero_Band(b.raw), 0);
            assert_eq!(storage(&a), storage(&b), "SUNMatZero");
            let clone = ffi::SUNMatClone(a.raw);
            assert!(!clone.is_null());
            assert_eq!((*(*clone).ops).scaleaddi.map(|f| f as usize), (*(*a.raw).ops).scaleaddi.map(|f| f as usize), "a clone keeps the ops");
            ffi::SUNMatDestroy(clone);
        }
    }
}

#[test]
fn band_lu_solves_what_sundials_band_lu_solves() {
    for &(n, upper, lower) in &[(80usize, 3usize, 3usize), (30, 1, 2), (12, 4, 4)] {
        let mut solutions = Vec::new();
        for ctx in both() {
            let rhs: Vec<f64> = (0..n).map(|i| (0.2 * i as f64).cos()).collect();
            let y = NVector::from_slice(&ctx, &rhs).unwrap();
            let (m, ls) = linsol::make(&ctx, &y, LinearSolverKind::Band, PreconditionerKind::None, &Shape::band(n, upper, lower)).unwrap();
            let m = m.unwrap();
            // SAFETY: ls and m are live; the solve writes x.
            unsafe {
                let installed = (*(*ls.0).ops).solve.map(|f| f as usize) != Some(ffi::SUNLinSolSolve_Band as *const () as usize);
                assert_eq!(installed, ctx.optimised(), "kernels {:?}: the ops table", ctx.kernels);
            }
            fill_band(&m, n, upper, lower);
            let x = NVector::from_slice(&ctx, &vec![0.0; n]).unwrap();
            // SAFETY: as above, sizes match.
            unsafe {
                assert_eq!(ffi::SUNLinSolSetup(ls.0, m.raw), 0);
                assert_eq!(ffi::SUNLinSolSolve(ls.0, m.raw, x.raw, y.raw, 0.0), 0);
            }
            solutions.push(x.as_slice().to_vec());
        }
        let d = solutions[0].iter().zip(&solutions[1]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(d < 1e-13, "n {n}, bands {upper}/{lower}: the LUs' solutions differ by {d:e}");
    }
}

/// The kernels of a system of `GS_PAR_MIN` unknowns or more split their
/// loops in two halves: on two threads inside a call of an integrator
/// that has two, else in turn. Both give the same bits, and those of
/// SUNDIALS' own element-wise operations (its sums to rounding).
#[test]
fn two_threads_give_the_same_bits_as_one() {
    let n = crate::par::PAR_MIN + 1_013; // the halves differ in length
    let v = |seed: f64| -> Vec<f64> { (0..n).map(|i| (seed * (i as f64 + 1.0)).sin() * 3.0 + 0.1 * seed).collect() };
    let plain = Context::new(Kernels::Sundials).unwrap();
    let one = Context::new(Kernels::Optimised).unwrap();
    let mut two = Context::new(Kernels::Optimised).unwrap();
    two.set_threads(2).unwrap();
    // Every operation of both contexts' vectors, the result vectors' bits
    // and the sums.
    let run = |ctx: &Context| -> (Vec<Vec<u64>>, Vec<f64>) {
        let _scope = ctx.enter();
        assert_eq!(crate::par::threads(), ctx.threads(), "the scope's threads");
        let (x, y) = (NVector::from_slice(ctx, &v(0.7)).unwrap(), NVector::from_slice(ctx, &v(1.3)).unwrap());
        let w = NVector::from_slice(ctx, &v(2.1).iter().map(|a| a.abs() + 0.5).collect::<Vec<_>>()).unwrap();
        let zs: Vec<NVector> = (0..10).map(|_| NVector::from_slice(ctx, &vec![0.0; n]).unwrap()).collect();
        // SAFETY: live serial vectors of length n; each call writes its z.
        let sums = unsafe {
            ffi::N_VLinearSum(0.3, x.raw, -1.7, y.raw, zs[0].raw);
            ffi::N_VScale(-2.5, x.raw, zs[1].raw);
            ffi::N_VConst(0.125, zs[2].raw);
            ffi::N_VProd(x.raw, y.raw, zs[3].raw);
            ffi::N_VDiv(x.raw, w.raw, zs[4].raw);
            ffi::N_VAbs(x.raw, zs[5].raw);
            ffi::N_VInv(w.raw, zs[6].raw);
            ffi::N_VAddConst(x.raw, 0.75, zs[7].raw);
            let mut c = [0.5, -1.25, 2.0];
            let mut xv = [x.raw, y.raw, w.raw];
            assert_eq!(ffi::N_VLinearCombination(3, c.as_mut_ptr(), xv.as_mut_ptr(), zs[8].raw), 0);
            let mut yv = [y.raw, w.raw];
            let mut zv = [zs[9].raw, zs[1].raw];
            assert_eq!(ffi::N_VScaleAddMulti(2, c.as_mut_ptr(), x.raw, yv.as_mut_ptr(), zv.as_mut_ptr()), 0);
            vec![ffi::N_VWrmsNorm(x.raw, w.raw), ffi::N_VWSqrSumLocal(x.raw, w.raw), ffi::N_VDotProd(x.raw, y.raw), ffi::N_VMaxNorm(x.raw)]
        };
        (zs.iter().map(|z| bits(z.as_slice())).collect(), sums)
    };
    let (r1, s1) = run(&one);
    let (r2, s2) = run(&two);
    let (rp, sp) = run(&plain);
    assert_eq!(two.threads(), 2);
    for k in 0..r1.len() {
        assert!(r1[k] == r2[k], "vector {k}: one thread and two differ");
        assert!(r1[k] == rp[k], "vector {k}: the kernels and SUNDIALS' differ");
    }
    assert_eq!(bits(&s1), bits(&s2), "the sums on one thread and on two");
    for (k, (a, b)) in s1.iter().zip(&sp).enumerate() {
        assert!((a - b).abs() <= n as f64 * f64::EPSILON * b.abs(), "sum {k}: {a} against SUNDIALS' {b}");
    }
}

/// The band LU of a large system (two blocks, the 3x3 separator) solves
/// `A x = b` for the `x` that made `b`, with the same bits whether its
/// blocks' setups and sweeps ran on two threads or one; with row
/// interchanges in neither block, the top one, the bottom one or both (a
/// small diagonal entry there forces them).
#[test]
fn band_lu_on_two_threads_solves_as_on_one() {
    let n = crate::par::PAR_MIN + 501;
    for small in [vec![], vec![100], vec![n - 100], vec![100, n - 100]] {
        band_lu_threads(n, &small);
    }
}

fn band_lu_threads(n: usize, small: &[usize]) {
    let x_true: Vec<f64> = (0..n).map(|i| (0.013 * i as f64).sin() + 0.5).collect();
    let mut solutions = Vec::new();
    for threads in [1, 2] {
        let mut ctx = Context::new(Kernels::Optimised).unwrap();
        ctx.set_threads(threads).unwrap();
        let _scope = ctx.enter();
        let y = NVector::from_slice(&ctx, &vec![0.0; n]).unwrap();
        let (m, ls) = linsol::make(&ctx, &y, LinearSolverKind::Band, PreconditionerKind::None, &Shape::band(n, 3, 3)).unwrap();
        let m = m.unwrap();
        fill_band(&m, n, 3, 3);
        for &i in small {
            // SAFETY: (i, i) lies in the band of the live matrix m.
            unsafe { *ffi::gs_band_element(m.raw, i as _, i as _) = 1e-3 };
        }
        // b = A x_true, from the band's entries.
        let mut b = vec![0.0; n];
        for j in 0..n {
            for i in j.saturating_sub(3)..(j + 4).min(n) {
                // SAFETY: (i, j) lies in the band of the live matrix m.
                b[i] += unsafe { *ffi::gs_band_element(m.raw, i as _, j as _) } * x_true[j];
            }
        }
        let bv = NVector::from_slice(&ctx, &b).unwrap();
        // SAFETY: ls and m are live; the solve writes y.
        unsafe {
            assert_eq!(ffi::SUNLinSolSetup(ls.0, m.raw), 0);
            assert_eq!(ffi::SUNLinSolSolve(ls.0, m.raw, y.raw, bv.raw, 0.0), 0);
        }
        let err = y.as_slice().iter().zip(&x_true).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-12, "threads {threads}, small pivots at {small:?}: |x - x_true| = {err:e}");
        solutions.push(bits(y.as_slice()));
    }
    assert!(solutions[0] == solutions[1], "small pivots at {small:?}: the LU's solutions on one thread and on two differ");
}

/// Inside an integrator's call with the optimised kernels (and in its
/// pool's worker) subnormal numbers are flushed to zero; outside, and with
/// SUNDIALS' own kernels, arithmetic is IEEE's gradual underflow.
#[test]
fn subnormals_flush_inside_calls_with_the_optimised_kernels_only() {
    use std::hint::black_box;
    let tiny = f64::MIN_POSITIVE / 64.0; // subnormal
    let flushed = || black_box(tiny) * black_box(1.0) == 0.0;
    assert!(!flushed(), "IEEE before any call");
    let plain = Context::new(Kernels::Sundials).unwrap();
    {
        let _scope = plain.enter();
        assert!(!flushed(), "SUNDIALS' kernels: gradual underflow");
    }
    let mut ctx = Context::new(Kernels::Optimised).unwrap();
    ctx.set_threads(2).unwrap();
    {
        let _scope = ctx.enter();
        assert!(flushed(), "the optimised kernels' call: flushed");
        let (mut a, mut b) = (false, false);
        let main = std::thread::current().id();
        let mut worker = main;
        // Half 0 waits for half 1, so that the worker takes half 1 (the
        // caller would take it only after finishing half 0).
        let one_done = std::sync::atomic::AtomicBool::new(false);
        crate::par::join(
            || {
                let t0 = std::time::Instant::now();
                while !one_done.load(std::sync::atomic::Ordering::Acquire) && t0.elapsed().as_secs() < 10 {
                    std::hint::spin_loop();
                }
                a = flushed();
            },
            || {
                b = flushed();
                worker = std::thread::current().id();
                one_done.store(true, std::sync::atomic::Ordering::Release);
            },
        );
        assert!(a && b, "both halves flushed: {a}, {b}");
        assert_ne!(worker, main, "the second half ran on the pool's thread");
    }
    assert!(!flushed(), "restored after the call");
}
