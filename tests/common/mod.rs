//! Helpers shared by the integration tests: build a case from `--set`-style
//! overrides, run it, and measure its distance from the exact solutions.
#![allow(dead_code)]

use granstokes::io::{parse_set, Case};
use granstokes::integration::{simulate_quiet, Outcome, Problem};

/// A built-in case (or the defaults when `name` is empty) with overrides.
pub fn case(name: &str, sets: &[&str]) -> Case {
    let sets: Vec<_> = sets.iter().map(|s| parse_set(s).unwrap()).collect();
    if name.is_empty() {
        let mut t = toml::Table::new();
        t.insert("name".into(), "test".into());
        Case::from_table(t, &sets, std::path::Path::new(".")).unwrap()
    } else {
        Case::load(name, &sets).unwrap()
    }
}

pub fn run(c: &Case) -> (Problem, Outcome) {
    let p = Problem::new(&c.scene().unwrap());
    let o = simulate_quiet(&p).unwrap();
    assert!(o.ok(), "{}: solver failed: {:?}", c.name, o.error);
    (p, o)
}

/// Max-norm errors of the final state against docs/model.md §4.1–4.2:
/// (phi, u_hat), at the cell centres.
pub fn steady_errors(c: &Case) -> (f64, f64) {
    let (ep, eu, _, _) = granstokes::integration::steady_errors(&c.scene().unwrap(), std::sync::Arc::new(granstokes::integration::Unwatched)).unwrap_or_else(|e| panic!("{}: {e}", c.name));
    (ep, eu)
}

/// Observed orders between successive errors of a grid-doubling sequence.
pub fn orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Runs the `granstokes` binary; returns (exit code, stderr).
pub fn granstokes(args: &[&str]) -> (Option<i32>, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_granstokes")).args(args).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// A fresh temporary directory for one test.
pub fn tmpdir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("granstokes-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Parses `<stem>.svg` as XML with an `<svg>` root and decodes `<stem>.png`
/// as an image of the same size; returns the SVG's text elements.
pub fn check_chart(stem: &std::path::Path) -> Vec<String> {
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap_or_else(|e| panic!("{}: {e}", stem.display()));
    let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{}.svg does not parse: {e}", stem.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let w: u32 = doc.root_element().attribute("width").unwrap().parse().unwrap();
    let h: u32 = doc.root_element().attribute("height").unwrap().parse().unwrap();
    let png = image::open(stem.with_extension("png")).unwrap_or_else(|e| panic!("{}.png does not decode: {e}", stem.display()));
    assert_eq!((png.width(), png.height()), (w, h));
    // A blank image would be one colour.
    let rgb = png.to_rgb8();
    let first = *rgb.get_pixel(0, 0);
    assert!(rgb.pixels().filter(|p| **p != first).count() > 1000, "{}.png is blank", stem.display());
    doc.descendants().filter(|n| n.has_tag_name("text")).map(|n| n.text().unwrap_or("").trim().to_string()).collect()
}

/// A CSV file as its header and rows.
pub fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let h = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(str::to_string).collect()).collect();
    (h, rows)
}
