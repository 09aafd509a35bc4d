//! The integrity promises as properties, one per class: a resume after any
//! changed key or option is refused and leaves the table as it was; a table
//! cut at any byte is repaired by a resume into the whole map, never glued
//! to; huge integers and special files in any input never panic and never
//! hang.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use proptest::prelude::*;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granstokes"))
}

/// Runs with a 30 s deadline: (exit code, stderr); a hang fails the test.
fn run(args: &[String]) -> (Option<i32>, String) {
    let mut child = bin().args(args).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
            return (status.code(), err);
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("still running after 30 s: {args:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("granstokes-prop-{tag}-{}", std::process::id()))
}

const BASE: &[&str] = &["stability", "fig3-rd2", "--set", "grid.cells=8", "--set", "output.times=[1e-2]", "--grid", "mixture.chi_mu=-0.01..0.01:3", "--methods", "bdf-band", "--max-steps", "50000", "--jobs", "1"];

fn base_args(out: &Path, extra: &[String]) -> Vec<String> {
    let mut a: Vec<String> = BASE.iter().map(|s| s.to_string()).collect();
    a.extend_from_slice(extra);
    a.extend(["--out".to_string(), out.display().to_string()]);
    a
}

/// The whole map's table, run once.
fn whole() -> &'static String {
    static WHOLE: OnceLock<String> = OnceLock::new();
    WHOLE.get_or_init(|| {
        let out = dir("whole");
        let _ = std::fs::remove_dir_all(&out);
        let (code, err) = run(&base_args(&out, &[]));
        assert_eq!(code, Some(0), "{err}");
        std::fs::read_to_string(out.join("stability.csv")).unwrap()
    })
}

/// A CSV's records without the wall-time column.
fn records(text: &str) -> Vec<Vec<String>> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(text.as_bytes());
    let recs: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    let w = recs[0].iter().position(|h| h == "wall_seconds").unwrap();
    recs.iter().map(|r| r.iter().enumerate().filter(|(k, _)| *k != w).map(|(_, v)| v.to_string()).collect()).collect()
}

/// A change to the base map: a case key to another valid value, or an option.
fn change() -> impl Strategy<Value = Vec<String>> {
    let set = prop::sample::select(vec![
        "mixture.size_ratio=3.0", "mixture.d_large=1.5e-4", "segregation.b=0.4", "segregation.e=2.0", "segregation.diffusion=0.1",
        "rheology.mu1=0.35", "rheology.i_min=1e-9", "wall.pressure=120.0", "wall.velocity=0.3", "wall.friction=0.6", "wall.condition=stress",
        "initial.phi=0.4", "initial.kind=mixed", "pressure.profile=lithostatic", "grid.cells=9", "output.times=[2e-2]", "solver.rtol=1e-7",
        "solver.atol=1e-9", "solver.integrator=ida", "solver.kernels=sundials", "solver.max_order=3", "description=\"other\"", "name=other",
    ])
    .prop_map(|s| vec!["--set".to_string(), s.to_string()]);
    let option = prop::sample::select(vec![
        vec!["--methods", "ida-band"],
        vec!["--methods", "bdf-band,ida-band"],
        vec!["--max-steps", "40000"],
        vec!["--grid", "mixture.size_ratio=2..3:2"],
        vec!["--shard", "1/2"],
        vec!["--shard", "2/2"],
    ])
    .prop_map(|v| v.into_iter().map(String::from).collect());
    prop_oneof![set, option]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_resume_after_any_change_is_refused(extra in change(), k in any::<u64>()) {
        let out = dir(&format!("change-{k}"));
        let _ = std::fs::remove_dir_all(&out);
        let (code, err) = run(&base_args(&out, &[]));
        prop_assert_eq!(code, Some(0), "{}", err);
        let before = std::fs::read(out.join("stability.csv")).unwrap();
        let mut resumed = extra.clone();
        resumed.push("--resume".into());
        // Options given twice take the later one, so the change wins.
        let args = {
            let mut a = base_args(&out, &[]);
            for pair in extra.chunks(2) {
                if let Some(at) = a.iter().position(|x| *x == pair[0] && pair[0] != "--set" && pair[0] != "--grid") {
                    a.drain(at..at + 2);
                }
            }
            let o = a.len() - 2;
            a.splice(o..o, resumed);
            a
        };
        let (code, err) = run(&args);
        prop_assert_eq!(code, Some(2), "{:?}: {}", extra, err);
        prop_assert!(err.contains("`--resume`"), "{:?}: {}", extra, err);
        prop_assert_eq!(err.trim().lines().count(), 1, "{}", err);
        prop_assert_eq!(std::fs::read(out.join("stability.csv")).unwrap(), before, "{:?} changed the table", extra);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn a_table_cut_at_any_byte_resumes_into_the_whole_map(at in 0usize..10_000, k in any::<u64>()) {
        let full = whole();
        let at = at % (full.len() + 1);
        let out = dir(&format!("cut-{k}"));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        // The record of the map beside a table cut at `at`.
        let (code, _) = run(&base_args(&out, &[]));
        prop_assert_eq!(code, Some(0));
        std::fs::write(out.join("stability.csv"), &full.as_bytes()[..at]).unwrap();
        let (code, err) = run(&base_args(&out, &["--resume".to_string()]));
        prop_assert_eq!(code, Some(0), "cut at {}: {}", at, err);
        let resumed = std::fs::read_to_string(out.join("stability.csv")).unwrap();
        prop_assert_eq!(records(&resumed), records(full), "cut at {}", at);
        let _ = std::fs::remove_dir_all(&out);
    }

    #[test]
    fn huge_integers_and_special_files_never_panic_or_hang(
        int in prop::sample::select(vec![
            "9223372036854775807", "9223372036854775808", "-9223372036854775808", "-9223372036854775809",
            "18446744073709551615", "18446744073709551616", "99999999999999999999999999999999", "0", "-1", "4294967296",
            "1e309", "-0", "0x7fffffffffffffff", "1_000_000_000_000",
        ]),
        key in prop::sample::select(vec![
            "grid.cells", "output.per_decade", "solver.max_steps", "solver.max_order", "solver.recoveries", "solver.lsetup_frequency",
            "solver.jac_eval_frequency", "solver.threads",
        ]),
        special in prop::sample::select(vec!["/dev/zero", "/dev/null", "/dev/full", "/", "/proc/self/mem", "FIFO", "/nonexistent/x.csv"]),
        place in 0usize..9,
        k in any::<u64>(),
    ) {
        let work = dir(&format!("huge-{k}"));
        let _ = std::fs::remove_dir_all(&work);
        std::fs::create_dir_all(&work).unwrap();
        let fifo = work.join("fifo");
        assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
        let special = if special == "FIFO" { fifo.display().to_string() } else { special.to_string() };
        let out = work.join("out").display().to_string();
        let cheap = ["--set", "grid.cells=8", "--set", "output.times=[1e-2]"];
        let mut args: Vec<String> = match place {
            0 => vec!["run", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--set".into(), format!("{key}={int}")]).collect(),
            1 => vec!["stability", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--grid".into(), format!("mixture.chi_mu=0..0.01:2"), "--shard".into(), format!("{int}/{int}")]).collect(),
            2 => vec!["stability", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--grid".into(), format!("mixture.chi_mu=0..0.01:2"), "--jobs".into(), int.to_string()]).collect(),
            3 => vec!["convergence", "fig3-rd2", "--set", "output.times=[1e-2]"].into_iter().map(String::from).chain(["--cells".into(), format!("{int}..{int}")]).collect(),
            4 => vec!["stability", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--grid".into(), format!("{key}=1..{int}:2")]).collect(),
            5 => vec!["sweep", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--methods".into(), "bdf-band".into(), "--repeat".into(), int.to_string(), "--rtol".into(), "1e-3".into()]).collect(),
            6 => vec!["run", "fig3-rd2"].into_iter().chain(cheap).map(String::from).chain(["--set".into(), "initial.kind=file".into(), "--set".into(), format!("initial.file=\"{special}\"")]).collect(),
            7 => vec!["steady".to_string(), special.clone()],
            _ => vec!["steady", "fig3-rd2"].into_iter().chain(cheap).map(String::from).collect(),
        };
        if place == 8 {
            args.extend(["--out".into(), special.clone()]);
        } else {
            args.extend(["--out".into(), out.clone()]);
        }
        let (code, err) = run(&args);
        prop_assert!(matches!(code, Some(0 | 1 | 2)), "exit {:?} for {:?}: {}", code, args, err);
        prop_assert!(!err.contains("panicked"), "a panic for {:?}: {}", args, err);
        // granstokes' own refusals are one line (clap's usage errors, which
        // start `error:` and show the usage, are clap's).
        if code == Some(2) && !err.starts_with("error:") {
            prop_assert_eq!(err.trim().lines().count(), 1, "{:?}: {}", args, err);
            prop_assert!(err.len() < 400, "{:?}: {}", args, err);
        }
        let _ = std::fs::remove_dir_all(&work);
    }
}
