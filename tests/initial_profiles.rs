//! Initial concentration profiles (docs/model.md §3): cell averages of the step
//! profiles hold the requested mean exactly, and a profile read from a CSV
//! file is interpolated onto the cells.

mod common;
use common::case;

#[test]
fn step_profiles_are_exact_cell_averages() {
    for (kind, phi) in [("graded", 0.5), ("graded", 0.3), ("inverse", 0.25), ("mixed", 0.75)] {
        let c = case("", &[&format!("initial.kind={kind}"), &format!("initial.phi={phi}"), "grid.cells=7"]);
        let v = c.initial_profile().unwrap().cells(7);
        let mean = v.iter().sum::<f64>() / 7.0;
        assert!((mean - phi).abs() < 1e-15, "{kind} {phi}: mean {mean}");
        if kind == "graded" {
            assert_eq!(v[0], 1.0, "small grains on top");
            assert_eq!(v[6], 0.0);
        }
        if kind == "inverse" {
            assert_eq!(v[0], 0.0, "large grains on top");
            assert_eq!(v[6], 1.0);
        }
    }
}

#[test]
fn profile_from_file_is_interpolated() {
    let path = std::env::temp_dir().join(format!("granstokes-phi-{}.csv", std::process::id()));
    std::fs::write(&path, "z_hat,phi_s\n0.0,0.2\n1.0,0.8\n").unwrap();
    let c = case("", &["initial.kind=file", &format!("initial.file=\"{}\"", path.display()), "grid.cells=4"]);
    let v = c.initial_profile().unwrap().cells(4);
    for (i, x) in v.iter().enumerate() {
        let expect = 0.2 + 0.6 * (i as f64 + 0.5) / 4.0;
        assert!((x - expect).abs() < 1e-15, "cell {i}: {x} vs {expect}");
    }
    std::fs::write(&path, "z_hat,phi_s\n0.0,0.2\n1.0,1.8\n").unwrap();
    let sets = [granstokes::io::parse_set("initial.kind=file").unwrap(), granstokes::io::parse_set(&format!("initial.file=\"{}\"", path.display())).unwrap()];
    let c = granstokes::io::Case::from_table(Default::default(), &sets, std::path::Path::new(".")).unwrap();
    let e = c.scene().unwrap_err();
    assert_eq!(e.key, "initial.file");
    assert!(e.reason.contains("outside [0, 1]"), "{}", e.reason);
    // A profile that does not span the layer is refused, not extrapolated.
    std::fs::write(&path, "z_hat,phi_s\n0.2,0.2\n0.8,0.8\n").unwrap();
    let c = granstokes::io::Case::from_table(Default::default(), &sets, std::path::Path::new(".")).unwrap();
    let e = c.scene().unwrap_err();
    assert_eq!(e.key, "initial.file");
    assert!(e.reason.contains("cover [0, 1]"), "{}", e.reason);
    let _ = std::fs::remove_file(&path);
}
