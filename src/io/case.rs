//! Reading a case, the program's one entry point for input: a file or a
//! built-in name, the `--set` overrides (applied to the same TOML tree
//! before it is read, so a key means the same in a file and on the command
//! line), the input files it names (regular, bounded), the typed schema
//! (`schema`) filled from the tree with every unknown key named at once,
//! the checks (`keys`, once, on the typed values), and the resolution of a
//! checked case into a typed [`Scene`]. Nothing below this layer reads a
//! case.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::schema::{clip, show, Case, Solver};
use crate::integration::{InputError, Scene};
use crate::physics::{InitialKind, InitialProfile};

impl Default for Case {
    fn default() -> Self {
        Case::from_table(toml::Table::new(), &[], Path::new(".")).expect("the defaults are valid")
    }
}

/// Deserialises `value` as `T`; an error names the full dotted key below
/// `prefix` (empty at the top).
fn deserialize_at<T: for<'de> Deserialize<'de>>(value: toml::Value, prefix: &str) -> Result<T, InputError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        // toml appends "in `section`" on a second line; the key says it.
        let msg = e.into_inner().to_string();
        let first = msg.lines().next().unwrap_or_default().to_string();
        let key = match (prefix, path.as_str()) {
            ("", ".") => "CASE".to_string(),
            ("", p) => p.to_string(),
            (pre, ".") => pre.to_string(),
            (pre, p) => format!("{pre}.{p}"),
        };
        InputError::new(key, first)
    })
}

/// Takes the `[solver]` section out of a case's table and reads it.
fn read_solver(table: &mut toml::Table) -> Result<Solver, InputError> {
    let mut t = match table.remove("solver") {
        None => toml::Table::new(),
        Some(toml::Value::Table(t)) => t,
        Some(v) => return Err(InputError::new("solver", format!("must be a section, got {v}"))),
    };
    let mut field = |k: &str| -> Result<Option<f64>, InputError> {
        t.remove(k).map(|v| deserialize_at::<f64>(v, &format!("solver.{k}"))).transpose()
    };
    let (atol_u, atol_phi) = (field("atol_u")?, field("atol_phi")?);
    let options = deserialize_reporting_unknown(t, "solver").map_err(|mut e: InputError| {
        if e.reason.starts_with("unknown field") {
            e.reason.push_str(", `atol_u`, `atol_phi`");
        }
        e
    })?;
    Ok(Solver { options, atol_u, atol_phi })
}

/// FNV-1a, 64 bits (a map's fingerprint, an initial profile's file).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ *b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// The largest input file a case reads (a case file, an initial profile).
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// The bytes of an input file named by `key`: a regular file of at most
/// [`MAX_INPUT_BYTES`] (a directory, a device or a FIFO is refused before
/// it is opened, so `/dev/zero` or a pipe cannot hang or exhaust memory).
pub fn read_input_file(path: &Path, key: &str) -> Result<Vec<u8>, InputError> {
    let bad = |why: String| InputError::new(key, format!("{}: {why}", path.display()));
    let meta = std::fs::metadata(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
    if !meta.is_file() {
        return Err(bad("is not a regular file".into()));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(bad(format!("is {} bytes, more than the {} MB an input file may hold", meta.len(), MAX_INPUT_BYTES >> 20)));
    }
    let mut bytes = Vec::new();
    use std::io::Read;
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| bad(format!("cannot read it: {e}")))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(bad(format!("holds more than the {} MB an input file may hold", MAX_INPUT_BYTES >> 20)));
    }
    Ok(bytes)
}


/// The most `profiles.csv` a run may write, in bytes.
pub const MAX_PROFILE_BYTES: u64 = 1_000_000_000;

/// About how large `profiles.csv` grows: a row of ten numbers (about 17
/// characters each) per cell, at the initial state and each output time.
fn estimated_profile_bytes(cells: u64, times: u64) -> u64 {
    cells.saturating_mul(times + 1).saturating_mul(170)
}

/// A case's name is a directory name under `out/`: a plain file name.
fn check_name(name: &str) -> Result<(), InputError> {
    let plain = !name.is_empty()
        && name != "."
        && name != ".."
        && name.chars().count() <= 100
        && name.chars().all(name_char);
    if plain {
        Ok(())
    } else {
        Err(InputError::new("name", format!("must be a plain file name (letters, digits, `-`, `_`, `.`; not `.` or `..`), got `{}`", clip(name, 60))))
    }
}

/// The characters of a case's name: letters and digits (of any script), `-`, `_`, `.`.
fn name_char(c: char) -> bool {
    c.is_alphanumeric() || matches!(c, '-' | '_' | '.')
}

/// The name a case file gives its case when it sets none: its stem, with
/// each character a name cannot hold as `_` (`my case.toml`: `my_case`).
fn name_of_stem(stem: &str) -> String {
    let name: String = stem.chars().map(|c| if name_char(c) { c } else { '_' }).take(100).collect();
    if name.is_empty() || name == "." || name == ".." {
        "case".into()
    } else {
        name
    }
}

/// Deserialises a case, reporting every unknown key at once (serde stops
/// at the first: each is removed and the table read again).
/// `prefix` is the table's own key (empty at the top).
fn deserialize_reporting_unknown<T: for<'de> Deserialize<'de>>(mut table: toml::Table, prefix: &str) -> Result<T, InputError> {
    let mut first: Option<InputError> = None;
    let mut keys: Vec<String> = Vec::new();
    loop {
        let e = match deserialize_at::<T>(toml::Value::Table(table.clone()), prefix) {
            Ok(case) => match first {
                None => return Ok(case),
                Some(f) if keys.len() == 1 => return Err(f),
                Some(f) => {
                    let listed = keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                    return Err(InputError::new(keys.join(", "), format!("unknown fields {listed}; the first: {}", f.reason)));
                }
            },
            Err(e) => e,
        };
        if !e.reason.starts_with("unknown field") || keys.len() >= 100 {
            return Err(first.unwrap_or(e));
        }
        let own = if prefix.is_empty() { e.key.as_str() } else { e.key.strip_prefix(prefix).and_then(|k| k.strip_prefix('.')).unwrap_or("") };
        let parts: Vec<&str> = own.split('.').collect();
        let (last, sections) = parts.split_last().expect("a key");
        let section = sections.iter().try_fold(&mut table, |t, p| t.get_mut(*p).and_then(toml::Value::as_table_mut));
        if section.and_then(|t| t.remove(*last)).is_none() {
            return Err(first.unwrap_or(e));
        }
        keys.push(e.key.clone());
        first.get_or_insert(e);
    }
}

/// Reads an initial profile's `z_hat,phi_s` columns (a header, `z_hat`
/// finite, increasing and covering [0, 1], `phi_s` in [0, 1]) from a
/// regular file of at most [`MAX_INPUT_BYTES`].
pub fn read_profile(path: &Path) -> Result<(Vec<f64>, Vec<f64>), InputError> {
    let err = |r: String| InputError::new("initial.file", format!("{}: {r}", path.display()));
    let bytes = read_input_file(path, "initial.file")?;
    let mut rd = csv::Reader::from_reader(bytes.as_slice());
    let headers = rd.headers().map_err(|e| err(clip(&e.to_string(), 100)))?.clone();
    let col = |name: &str| headers.iter().position(|h| h.trim() == name).ok_or_else(|| err(format!("no column `{name}`")));
    let (cz, cp) = (col("z_hat")?, col("phi_s")?);
    let (mut z, mut p) = (Vec::new(), Vec::new());
    for (k, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| err(clip(&e.to_string(), 100)))?;
        let num = |c: usize, name: &str| -> Result<f64, InputError> {
            match rec.get(c).and_then(|s| s.trim().parse::<f64>().ok()) {
                Some(v) if v.is_finite() => Ok(v),
                _ => Err(err(format!("row {}: {name} is not a finite number", k + 2))),
            }
        };
        let (zv, pv) = (num(cz, "z_hat")?, num(cp, "phi_s")?);
        if !(0.0..=1.0).contains(&pv) {
            return Err(err(format!("row {}: phi_s = {} outside [0, 1]", k + 2, show(pv))));
        }
        if z.last().is_some_and(|&l| zv <= l) {
            return Err(err(format!("row {}: z_hat must increase", k + 2)));
        }
        z.push(zv);
        p.push(pv);
    }
    if z.len() < 2 {
        return Err(err("needs at least two rows".into()));
    }
    // The profile is interpolated, never extrapolated: it must span the layer.
    if z[0] > 0.0 || z[z.len() - 1] < 1.0 {
        return Err(err(format!("z_hat runs from {} to {}; it must cover [0, 1] (the profile is not extrapolated)", show(z[0]), show(z[z.len() - 1]))));
    }
    Ok((z, p))
}

include!(concat!(env!("OUT_DIR"), "/builtin_cases.rs"));

/// Names of the built-in cases (compiled in from `data/cases/`), sorted.
pub fn builtin_cases() -> Vec<String> {
    BUILTIN_CASES.iter().map(|(n, _)| n.to_string()).collect()
}

/// The TOML text of a built-in case.
pub fn builtin_case_text(name: &str) -> Option<&'static str> {
    BUILTIN_CASES.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Whether a case argument names a file: it holds a path separator or
/// ends in `.toml`. Anything else is a built-in case's name (so a folder
/// `fig3-rd2` in the working directory does not hide the built-in case).
pub fn is_file_spec(spec: &str) -> bool {
    spec.contains('/') || spec.contains(std::path::MAIN_SEPARATOR) || spec.ends_with(".toml")
}

/// A TOML parser's error in one line: where, and what.
fn toml_error(e: &toml::de::Error, text: &str) -> String {
    let at = e.span().map(|s| format!("line {}: ", text[..s.start.min(text.len())].matches('\n').count() + 1)).unwrap_or_default();
    format!("{at}{}", clip(e.message(), 120))
}

/// Parses `KEY=VALUE` (a dotted key and a TOML value; a bare word is a
/// string). A value that starts as a number, an array, a table or a
/// quoted string must be one.
pub fn parse_set(s: &str) -> Result<(String, toml::Value), InputError> {
    let (k, v) = s.split_once('=').ok_or_else(|| InputError::new(clip(s, 60), "expected KEY=VALUE"))?;
    let k = k.trim().to_string();
    if k.is_empty() || k.split('.').any(|p| p.is_empty()) || k.len() > 200 {
        return Err(InputError::new(clip(s, 60), "the key must be dotted words, like wall.pressure"));
    }
    let v = v.trim();
    let value = match toml::from_str::<toml::Table>(&format!("v = {v}")) {
        Ok(mut t) => t.remove("v").expect("parsed"),
        Err(e) => {
            let numeric = v.trim_start_matches(['+', '-']).starts_with(|c: char| c.is_ascii_digit());
            if numeric && v.chars().all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '_')) {
                return Err(InputError::new(k, format!("`{}` is too large for a whole number (at most {})", clip(v, 40), i64::MAX)));
            }
            if numeric || v.starts_with(['[', '{', '"', '\'']) {
                return Err(InputError::new(k, format!("`{}` is not a valid TOML value: {}", clip(v, 40), clip(e.message(), 80))));
            }
            toml::Value::String(v.to_string())
        }
    };
    Ok((k, value))
}

/// Sets a dotted key in a case's tree; a table value is merged into the
/// section it names (`mixture={d_large=143e-6}` changes `d_large` only).
fn set_path(table: &mut toml::Table, key: &str, value: toml::Value) -> Result<(), InputError> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().expect("non-empty key");
    let mut t = table;
    for p in parts {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(Default::default()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| InputError::new(key, format!("`{p}` is a value, not a section")))?;
    }
    match (t.get_mut(last), value) {
        (Some(toml::Value::Table(_)), toml::Value::Table(new)) => {
            for (k, v) in new {
                set_path(t.get_mut(last).and_then(toml::Value::as_table_mut).expect("a table"), &k, v)?;
            }
        }
        (_, value) => {
            t.insert(last.to_string(), value);
        }
    }
    Ok(())
}

impl Case {
    /// Reads a case from a TOML file or a built-in name, applies the `--set`
    /// overrides, and validates it.
    pub fn load(spec: &str, sets: &[(String, toml::Value)]) -> Result<Case, InputError> {
        let (text, origin, name, base) = if is_file_spec(spec) {
            let path = PathBuf::from(spec);
            let bytes = read_input_file(&path, "CASE")?;
            let text = String::from_utf8(bytes).map_err(|_| InputError::new("CASE", format!("{} is not UTF-8 text", path.display())))?;
            let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
            (std::borrow::Cow::Owned(text), path.display().to_string(), name_of_stem(&stem), base)
        } else if let Some(text) = builtin_case_text(spec) {
            (std::borrow::Cow::Borrowed(text), format!("the built-in case {spec}"), spec.to_string(), PathBuf::from("."))
        } else {
            return Err(InputError::new(
                "CASE",
                format!(
                    "`{}` is not a built-in case (see `granstokes cases`); a case file is named by a path with a `/` or a name ending in .toml",
                    clip(spec, 60)
                ),
            ));
        };
        let mut table: toml::Table = toml::from_str(&text).map_err(|e| InputError::new("CASE", format!("{origin} is not valid TOML: {}", toml_error(&e, &text))))?;
        if !table.contains_key("name") {
            table.insert("name".into(), toml::Value::String(name));
        }
        Self::from_table(table, sets, &base)
    }

    /// This case with `--set`-style overrides applied, validated again.
    pub fn with_sets(&self, sets: &[(String, toml::Value)]) -> Result<Case, InputError> {
        let table = toml::Table::try_from(self).map_err(|e| InputError::new("CASE", format!("cannot re-read the case: {e}")))?;
        Self::from_table(table, sets, Path::new("."))
    }

    /// Builds a case from a TOML table (an empty one gives the defaults),
    /// with the overrides applied, and validates it.
    pub fn from_table(mut table: toml::Table, sets: &[(String, toml::Value)], base: &Path) -> Result<Case, InputError> {
        for (k, v) in sets {
            set_path(&mut table, k, v.clone())?;
        }
        let solver = read_solver(&mut table);
        let case = deserialize_reporting_unknown::<Case>(table, "");
        let (solver, mut case) = match (solver, case) {
            (Ok(s), Ok(c)) => (s, c),
            // Unknown keys in and outside [solver]: all of them, at once.
            (Err(a), Err(b)) if a.reason.starts_with("unknown field") && b.reason.starts_with("unknown field") => {
                return Err(InputError::new(format!("{}, {}", b.key, a.key), format!("{}; {}", b.reason, a.reason)))
            }
            (Err(e), _) | (_, Err(e)) => return Err(e),
        };
        check_name(&case.name)?;
        case.solver = solver;
        // A relative profile path is the working directory's, else the case file's directory's.
        if let (InitialKind::File, Some(f)) = (case.initial.kind, &case.initial.file) {
            if f.is_relative() && !f.exists() {
                let beside = base.join(f);
                if !beside.exists() {
                    let tried = if base.as_os_str().is_empty() || base == Path::new(".") {
                        format!("{} does not exist", f.display())
                    } else {
                        format!("neither {} (from the working directory) nor {} (beside the case file) exists", f.display(), beside.display())
                    };
                    return Err(InputError::new("initial.file", tried));
                }
                case.initial.file = Some(beside);
            }
        }
        case.validate()?;
        case.output.times = case.output.expanded();
        Ok(case)
    }

    /// The check of a command that keeps every output time's profiles
    /// (`run` writes them to `profiles.csv`, Python's `run` returns them):
    /// at most about [`MAX_PROFILE_BYTES`].
    pub fn check_profile_size(&self) -> Result<(), InputError> {
        let times = self.output.times.len();
        let bytes = estimated_profile_bytes(self.grid.cells.max(0) as u64, times as u64);
        if bytes > MAX_PROFILE_BYTES {
            return Err(InputError::new(
                "grid.cells",
                format!(
                    "{} cells at {} output times would make about {:.1} GB of profiles (at most {:.0} GB): use fewer cells or output times",
                    self.grid.cells,
                    times,
                    bytes as f64 / 1e9,
                    MAX_PROFILE_BYTES as f64 / 1e9
                ),
            ));
        }
        Ok(())
    }

    /// The digest of the initial profile's file (`initial.kind = "file"`), in hex.
    pub fn initial_file_digest(&self) -> Result<Option<String>, InputError> {
        match (&self.initial.kind, &self.initial.file) {
            (InitialKind::File, Some(f)) => Ok(Some(format!("{:016x}", fnv1a(&read_input_file(f, "initial.file")?)))),
            _ => Ok(None),
        }
    }

    /// The initial concentration (a file's profile is read here).
    pub fn initial_profile(&self) -> Result<InitialProfile, InputError> {
        Ok(match self.initial.kind {
            InitialKind::File => {
                let path = self.initial.file.as_ref().ok_or_else(|| InputError::new("initial.file", "missing"))?;
                let (z_hat, phi) = read_profile(path)?;
                InitialProfile::Table { z_hat, phi }
            }
            kind => InitialProfile::Step { kind, phi: self.initial.phi },
        })
    }

    /// This validated case as the typed values the program runs on.
    pub fn scene(&self) -> Result<Scene, InputError> {
        Ok(Scene {
            name: self.name.clone(),
            params: self.params(),
            model: self.resolved_model(),
            initial: self.initial_profile()?,
            cells: self.grid.cells as usize,
            solver: self.solver.options.clone(),
            atol_u: self.solver.atol_u,
            atol_phi: self.solver.atol_phi,
            times: self.output.times.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{is_integer_key, KEYS};

    fn set(s: &str) -> (String, toml::Value) {
        parse_set(s).unwrap()
    }

    #[test]
    fn a_table_set_merges_into_its_section() {
        let c = Case::load("fig5-chimu-0.03", &[set("mixture={d_large=150e-6}")]).unwrap();
        assert_eq!((c.mixture.chi_mu, c.mixture.d_large), (-0.03, 150e-6));
        let c = Case::load("fig5-chimu-0.03", &[set("mixture.d_large=150e-6")]).unwrap();
        assert_eq!(c.mixture.chi_mu, -0.03);
        // A section the file does not have takes the table, the rest defaults.
        let c = Case::load("fig3-rd2", &[set("segregation={b=0.5}")]).unwrap();
        assert_eq!((c.segregation.b, c.segregation.e), (0.5, Case::default().segregation.e));
    }

    #[test]
    fn set_values_that_start_as_numbers_or_brackets_must_be_ones() {
        let e = parse_set("solver.max_steps=9223372036854775808").unwrap_err();
        assert_eq!(e.key, "solver.max_steps");
        assert!(e.reason.contains("too large for a whole number"), "{}", e.reason);
        assert!(parse_set("mixture=[").unwrap_err().reason.contains("not a valid TOML value"));
        assert_eq!(set("wall.condition=stress").1, toml::Value::String("stress".into()));
        assert_eq!(set("grid.cells=-9223372036854775808").1, toml::Value::Integer(i64::MIN));
    }

    #[test]
    fn whole_numbers_are_shown_whole_and_others_short() {
        let e = Case::load("fig3-rd2", &[set("grid.cells=-9223372036854775808")]).unwrap_err();
        assert!(e.reason.ends_with("got -9223372036854775808"), "{}", e.reason);
        let e = Case::load("fig3-rd2", &[set("rheology.i1=1e-11"), set("rheology.i_min=1e-8")]).unwrap_err();
        assert!(e.reason.len() < 80, "{}", e.reason);
        assert_eq!((show(1e-300), show(0.25), show(1e20), show(-3.0)), ("1e-300".into(), "0.25".into(), "1e20".into(), "-3".into()));
    }

    #[test]
    fn a_case_argument_is_a_file_only_with_a_separator_or_toml() {
        assert!(is_file_spec("./fig3-rd2") && is_file_spec("a/b") && is_file_spec("x.toml"));
        assert!(!is_file_spec("fig3-rd2") && !is_file_spec("mycase"));
        assert_eq!(name_of_stem("my case"), "my_case");
        assert_eq!(name_of_stem("café"), "café");
        assert_eq!(name_of_stem(".."), "case");
        assert!(check_name(&name_of_stem("a/b\\c:d e")).is_ok());
    }

    #[test]
    fn every_integer_key_takes_whole_numbers_only() {
        for k in KEYS.iter().filter(|k| k.integer()).map(|k| k.name) {
            let whole = Case::default().with_sets(&[(k.to_string(), toml::Value::Integer(2))]);
            assert!(whole.is_ok() || !whole.as_ref().unwrap_err().reason.contains("invalid type"), "{k}: {whole:?}");
            let e = Case::default().with_sets(&[(k.to_string(), toml::Value::Float(2.5))]).unwrap_err();
            assert!(e.reason.contains("invalid type: floating point"), "{k}: {}", e.reason);
        }
        let e = Case::default().with_sets(&[("mixture.chi_mu".into(), toml::Value::Float(0.01))]);
        assert!(e.is_ok() && !is_integer_key("mixture.chi_mu"));
    }

    #[test]
    fn input_files_must_be_regular_and_bounded() {
        for special in ["/dev/zero", "/dev/null", "/"] {
            let e = read_input_file(Path::new(special), "initial.file").unwrap_err();
            assert!(e.reason.contains("not a regular file"), "{special}: {}", e.reason);
        }
        let dir = std::env::temp_dir().join(format!("granstokes-profile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for (k, body) in ["z_hat,phi_s\nnan,0.5\n0,0.5\n1,0.5\n", "z_hat,phi_s\n0,0.5\ninf,0.5\n1,0.5\n", "z_hat,phi_s\n0,0.5\n0.5,nan\n1,0.5\n"].iter().enumerate() {
            let f = dir.join(format!("p{k}.csv"));
            std::fs::write(&f, body).unwrap();
            let e = read_profile(&f).unwrap_err();
            assert!(e.key == "initial.file" && e.reason.contains("not a finite number"), "{body:?}: {}", e.reason);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
