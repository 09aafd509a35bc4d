//! Build script of the main crate: finds Debian's SUNDIALS 6.4 and KLU and
//! fails early, with the apt command to run, when they are missing (the
//! linking itself is done by `sundials-wrap`, the only crate that touches
//! SUNDIALS). Records the header version for `run.json`.

include!("sundials-wrap/probe.rs");

fn main() {
    let s = probe_sundials();
    println!("cargo:rerun-if-changed=sundials-wrap/probe.rs");
    println!("cargo:rustc-env=GRANSTOKES_SUNDIALS_HEADERS={}", s.version);
}
