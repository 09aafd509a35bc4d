//! Build script of `sundials-wrap`: checks for Debian's SUNDIALS 6.4 and KLU,
//! generates bindings for what `sundials-sys` (features cvodes, idas) lacks
//! (KLU linear solver, CVODES' band preconditioner, the version query), builds
//! the C kernels (csrc/: SUNDIALS' matrix macros as functions and the
//! optimised replacements of csrc/kernels.h), and links
//! `libsundials_sunlinsolklu` and `libklu`.

include!("probe.rs");

/// The C files always built: SUNDIALS' element macros as functions and the
/// two-thread pool with the floating-point mode.
const ALWAYS: [&str; 2] = ["macros.c", "pool.c"];
/// The optimised kernels, one file per family (csrc/kernels.h states each
/// one's contract), built with the feature `kernels`; they compile only
/// against SUNDIALS 6.4.x headers.
const KERNELS: [&str; 4] = ["vector_ops.c", "band_lu.c", "band_matrix.c", "newton.c"];

fn main() {
    let s = probe_sundials();
    println!("cargo:rerun-if-changed=csrc");
    println!("cargo:rerun-if-changed=probe.rs");
    println!("cargo:rustc-env=GS_SUNDIALS_HEADER_VERSION={}", s.version);

    let out = std::path::PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let bindings = bindgen::Builder::default()
        .header("csrc/extra.h")
        .clang_arg(format!("-I{}", s.include.display()))
        .clang_arg(format!("-I{}", s.klu_include.display()))
        .allowlist_function("SUNLinSol_KLU")
        .allowlist_function("SUNLinSol_KLUSetOrdering")
        .allowlist_function("CVBandPrecInit")
        .allowlist_function("CVBandPrecGetNumRhsEvals")
        .allowlist_function("SUNDIALSGetVersion")
        // ARKODE: sundials-sys' feature `arkode` only links the library.
        .allowlist_function("ARKStep.*")
        .allowlist_function("ERKStep.*")
        .allowlist_function("MRIStep.*")
        .allowlist_function("ARKodeButcherTable_.*")
        .allowlist_function("ARKBandPrec.*")
        .allowlist_type("ARK.*")
        .allowlist_type("MRIStep.*")
        .allowlist_type("_MRIStep.*")
        .allowlist_type("ARKodeButcherTableMem")
        .allowlist_type("MRISTEP_METHOD_TYPE")
        .allowlist_var("ARK_.*")
        .allowlist_var("ARKLS_.*")
        .allowlist_function("gs_.*")
        .allowlist_type("GsPool")
        .allowlist_var("GS_PAR_MIN")
        // The types (N_Vector, SUNMatrix, ...) come from sundials-sys, so that
        // both sets of bindings agree on them.
        .allowlist_recursively(false)
        .generate()
        .unwrap_or_else(|e| {
            panic!(
                "bindgen could not read the SUNDIALS/KLU headers ({e}); \
                 install libclang: apt-get install -y {APT_PACKAGES}"
            )
        });
    bindings.write_to_file(out.join("extra.rs")).expect("write extra.rs");

    let kernels = std::env::var_os("CARGO_FEATURE_KERNELS").is_some();
    let files = ALWAYS.iter().chain(if kernels { KERNELS.iter() } else { [].iter() });
    cc::Build::new()
        .files(files.map(|f| format!("csrc/{f}")))
        .include(&s.include)
        .include(&s.klu_include)
        .warnings(true)
        .compile("gs_sundials_kernels");

    println!("cargo:rustc-link-search=native={}", s.lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=sundials_sunlinsolklu");
    println!("cargo:rustc-link-lib=dylib=klu");
}
