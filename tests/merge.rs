//! `merge` and `--shard slurm`: a small stability map run whole and in
//! three parts; the parts merged (given in any order) equal the whole map's
//! CSV except its timing column, with the record of a whole map and its
//! chart (the outcome, the steps, the distance from the steady state); a missing part, a repeated part, a part of another map and a
//! part that stopped short are refused with exit 2, naming the part; a
//! Slurm array task's environment picks its part, and a stepped array or
//! missing variables are refused, naming them.

mod common;
use common::{read_csv, tmpdir};

const MAP: [&str; 13] = ["stability", "fig3-rd2", "--grid", "mixture.chi_mu=-0.02..0.02:5", "--methods", "bdf-band", "--set", "grid.cells=20", "--set", "output.times=[1,100]", "--jobs", "1", "--quiet"];

fn granstokes_env(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String) {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_granstokes"));
    c.args(args);
    for k in ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP"] {
        c.env_remove(k);
    }
    c.envs(env.iter().copied());
    let out = c.output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn map(out: &std::path::Path, extra: &[&str], env: &[(&str, &str)]) {
    let mut a: Vec<&str> = MAP.to_vec();
    a.extend_from_slice(extra);
    a.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let (code, err) = granstokes_env(&a, env);
    assert_eq!(code, Some(0), "{a:?}: {err}");
}

/// The rows without the `wall_seconds` column.
fn rows_but_timing(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let (h, rows) = read_csv(path);
    let t = h.iter().position(|c| c == "wall_seconds").unwrap();
    (h.clone(), rows.into_iter().map(|mut r| { r.remove(t); r }).collect())
}

#[test]
fn merged_parts_are_the_whole_map_and_bad_parts_are_refused() {
    let d = tmpdir("merge");
    let p = |s: &str| d.join(s);
    map(&p("whole"), &[], &[]);
    for i in 1..=3 {
        map(&p(&format!("p{i}")), &["--shard", &format!("{i}/3")], &[]);
    }
    let s = |x: &str| p(x).to_str().unwrap().to_string();
    let merge = |out: &str, parts: &[&str]| {
        let mut a = vec!["merge".to_string(), s(out)];
        a.extend(parts.iter().map(|x| s(x)));
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        granstokes_env(&refs, &[])
    };
    let (code, err) = merge("m", &["p3", "p1", "p2"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(rows_but_timing(&p("m/stability.csv")), rows_but_timing(&p("whole/stability.csv")));
    let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("m/stability.map.json")).unwrap()).unwrap();
    let whole: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("whole/stability.map.json")).unwrap()).unwrap();
    assert_eq!((rec["digest"].clone(), rec["shard"].clone()), (whole["digest"].clone(), "1/1".into()));
    // The map's chart: the outcome, and beside it the cost and the distance from the steady state.
    let texts = common::check_chart(&p("m/stability"));
    for t in ["outcome over mixture.chi_mu", "steps", "distance from the exact steady state"] {
        assert!(texts.iter().any(|x| x.contains(t)), "no `{t}` in the chart: {texts:?}");
    }
    // Another map: one more point on the axis.
    let mut other: Vec<&str> = MAP.to_vec();
    other[3] = "mixture.chi_mu=-0.02..0.02:6";
    other.extend_from_slice(&["--shard", "2/3", "--out"]);
    let foreign = s("foreign");
    other.push(&foreign);
    assert_eq!(granstokes_env(&other, &[]).0, Some(0));
    // A part that stopped short: a row taken out of part 3.
    std::fs::create_dir_all(p("short")).unwrap();
    std::fs::copy(p("p3/stability.map.json"), p("short/stability.map.json")).unwrap();
    let text = std::fs::read_to_string(p("p3/stability.csv")).unwrap();
    std::fs::write(p("short/stability.csv"), text.lines().next().unwrap().to_string() + "\n").unwrap();
    for (parts, says) in [
        (vec!["p1", "p3"], "part 2/3 missing"),
        (vec!["p1", "p2", "p2", "p3"], "is part 2/3 again"),
        (vec!["p1", "foreign", "p3"], "is a part of another map"),
        (vec!["p1", "p2", "short"], "holds 1 rows where part 3/3 of 5 points has 2"),
    ] {
        let (code, err) = merge("bad", &parts);
        assert_eq!(code, Some(2), "{parts:?}: {err}");
        assert!(err.contains(says) && err.lines().count() == 1, "{parts:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_slurm_array_task_runs_its_part() {
    let d = tmpdir("slurm");
    let env = [("SLURM_ARRAY_TASK_ID", "12"), ("SLURM_ARRAY_TASK_MIN", "10"), ("SLURM_ARRAY_TASK_MAX", "12"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_STEP", "1")];
    map(&d.join("s"), &["--shard", "slurm"], &env);
    let rec: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(d.join("s/stability.map.json")).unwrap()).unwrap();
    assert_eq!(rec["shard"], "3/3");
    assert_eq!(read_csv(&d.join("s/stability.csv")).1.len(), 1, "part 3 of 5 points without its header: two rows read as one header and one row");
    let mut a: Vec<&str> = MAP.to_vec();
    let out = d.join("t");
    a.extend_from_slice(&["--shard", "slurm", "--out", out.to_str().unwrap()]);
    for (env, says) in [
        (vec![("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "3"), ("SLURM_ARRAY_TASK_STEP", "2")], "SLURM_ARRAY_TASK_STEP = 2"),
        (vec![("SLURM_ARRAY_TASK_ID", "3"), ("SLURM_ARRAY_TASK_COUNT", "3")], "SLURM_ARRAY_TASK_MIN not set"),
        (vec![("SLURM_ARRAY_TASK_ID", "5"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_MAX", "9"), ("SLURM_ARRAY_TASK_COUNT", "3")], "not 3 consecutive"),
    ] {
        let (code, err) = granstokes_env(&a, &env);
        assert_eq!(code, Some(2), "{env:?}: {err}");
        assert!(err.contains(says) && err.contains("--shard"), "{env:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(&d);
}
