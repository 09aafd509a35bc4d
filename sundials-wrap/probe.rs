// Finds Debian's SUNDIALS 6.4 and SuiteSparse's KLU for a build script.
//
// Shared, through `include!`, by `sundials-wrap/build.rs` (which links them)
// and the top-level `build.rs` (which fails early for the main crate). A
// missing header or library stops the build with one message naming the apt
// packages; a SUNDIALS that is not 6.x stops it too, because `sundials-sys`
// would otherwise build its vendored SUNDIALS 7 without telling anyone.

#[allow(dead_code)]
pub struct SundialsInstall {
    pub include: std::path::PathBuf,
    pub klu_include: std::path::PathBuf,
    pub lib_dir: std::path::PathBuf,
    pub version: String,
}

#[allow(dead_code)]
pub const APT_PACKAGES: &str = "libsundials-dev libclang-dev libsuitesparse-dev";

#[allow(dead_code)]
pub fn probe_sundials() -> SundialsInstall {
    use std::path::PathBuf;
    let env_dir = |k: &str| std::env::var_os(k).map(PathBuf::from);
    println!("cargo:rerun-if-env-changed=SUNDIALS_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=SUNDIALS_LIBRARY_DIR");
    let include = env_dir("SUNDIALS_INCLUDE_DIR").unwrap_or_else(|| PathBuf::from("/usr/include"));
    let klu_include = include.join("suitesparse");
    let headers = [
        include.join("sundials/sundials_config.h"),
        include.join("cvodes/cvodes.h"),
        include.join("cvodes/cvodes_bandpre.h"),
        include.join("idas/idas.h"),
        include.join("arkode/arkode_arkstep.h"),
        include.join("sunlinsol/sunlinsol_klu.h"),
        klu_include.join("klu.h"),
    ];
    let lib_dirs: Vec<PathBuf> = env_dir("SUNDIALS_LIBRARY_DIR")
        .into_iter()
        .chain(
            [
                "/usr/lib/x86_64-linux-gnu",
                "/usr/lib/aarch64-linux-gnu",
                "/usr/lib64",
                "/usr/lib",
                "/usr/local/lib",
            ]
            .iter()
            .map(PathBuf::from),
        )
        .collect();
    let libs = [
        "libsundials_cvodes.so",
        "libsundials_idas.so",
        "libsundials_arkode.so",
        "libsundials_nvecserial.so",
        "libsundials_sunlinsolklu.so",
        "libklu.so",
    ];
    let lib_dir = lib_dirs
        .iter()
        .find(|d| d.join(libs[0]).exists())
        .cloned();
    let mut missing: Vec<String> = headers
        .iter()
        .filter(|h| !h.exists())
        .map(|h| h.display().to_string())
        .collect();
    match &lib_dir {
        Some(d) => missing.extend(
            libs.iter()
                .map(|l| d.join(l))
                .filter(|p| !p.exists())
                .map(|p| p.display().to_string()),
        ),
        None => missing.push(format!("{} (searched {:?})", libs[0], lib_dirs)),
    }
    if !missing.is_empty() {
        panic!(
            "\n\ngranstokes needs Debian's SUNDIALS 6.4 and SuiteSparse KLU; missing:\n  {}\n\
             Install them with:  apt-get update && apt-get install -y {}\n\
             (or run `make deps`, which does exactly that)\n",
            missing.join("\n  "),
            APT_PACKAGES
        );
    }
    let config = std::fs::read_to_string(&headers[0]).expect("read sundials_config.h");
    let version = config
        .lines()
        .find_map(|l| l.strip_prefix("#define SUNDIALS_VERSION \""))
        .and_then(|rest| rest.split('"').next())
        .unwrap_or("unknown")
        .to_string();
    if !version.starts_with("6.") {
        panic!(
            "\n\ngranstokes is written for SUNDIALS 6.4 (Debian 12's libsundials-dev), \
             but {} says {version}.\nInstall it with:  apt-get install -y {}\n",
            headers[0].display(),
            APT_PACKAGES
        );
    }
    println!("cargo:rerun-if-changed={}", headers[0].display());
    SundialsInstall { include, klu_include, lib_dir: lib_dir.unwrap(), version }
}
