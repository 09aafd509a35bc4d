//! Build script of the main crate: finds Debian's SUNDIALS 6.4 and KLU and
//! fails early, with the apt command to run, when they are missing (the
//! linking itself is done by `sundials-wrap`, the only crate that touches
//! SUNDIALS). Records the header version for `run.json`, and compiles the
//! built-in cases (`data/cases/*.toml`) into the binary, so that an
//! installed or copied binary runs them from any directory.

include!("sundials-wrap/probe.rs");

fn embed_cases() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/cases");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut cases: Vec<(String, std::path::PathBuf)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", dir.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .map(|p| (p.file_stem().unwrap().to_string_lossy().into_owned(), p))
        .collect();
    cases.sort();
    let mut src = String::from("/// The built-in cases, `(name, TOML text)`, sorted by name.\npub static BUILTIN_CASES: &[(&str, &str)] = &[\n");
    for (name, path) in &cases {
        println!("cargo:rerun-if-changed={}", path.display());
        src.push_str(&format!("    ({name:?}, include_str!({:?})),\n", path.display().to_string()));
    }
    src.push_str("];\n");
    let out = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("builtin_cases.rs");
    std::fs::write(out, src).expect("write builtin_cases.rs");
}

fn main() {
    let s = probe_sundials();
    println!("cargo:rerun-if-changed=sundials-wrap/probe.rs");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rustc-env=GRANSTOKES_SUNDIALS_HEADERS={}", s.version);
    embed_cases();
}
