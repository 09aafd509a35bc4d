//! The layers of docs/design.md hold: the physics modules import neither
//! the case file, nor the integration layer, nor SUNDIALS; no module of the
//! crate imports, through any chain, a module that imports it; nothing in
//! the repository points outside it; and every citation of the model in the
//! code names a section of docs/model.md.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The physics and discretisation (docs/design.md, layer 1).
const PHYSICS: [&str; 8] = ["analytic", "fv", "initial", "lanes", "params", "rheology", "roots", "scales"];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module a file of `src/` belongs to: `fv` for `src/fv.rs` and
/// `src/fv/jacobian.rs`, `commands::run` for `src/commands/run.rs`,
/// `commands` for `src/commands/mod.rs`.
fn module_of(file: &Path) -> String {
    let rel = file.strip_prefix(Path::new(ROOT).join("src")).unwrap();
    let parts: Vec<String> = rel.with_extension("").iter().map(|s| s.to_string_lossy().into_owned()).collect();
    match parts.as_slice() {
        [one] => one.clone(),
        [dir, file] if dir == "commands" && file == "mod" => "commands".into(),
        [dir, file] if dir == "commands" => format!("commands::{file}"),
        [dir, _] => dir.clone(),
        _ => panic!("unexpected layout: {}", rel.display()),
    }
}

/// The code of a file without its comments (so that prose does not count).
fn code(text: &str) -> String {
    text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n")
}

/// The crate modules a file's code names: `crate::x`, and in `commands/*`
/// `super::x` (a sibling command, or `commands` itself).
fn imports(module: &str, text: &str, modules: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let src = code(text);
    let word = |s: &str| s.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect::<String>();
    for (k, _) in src.match_indices("crate::") {
        let a = word(&src[k + 7..]);
        let name = if a == "commands" {
            let sub = format!("commands::{}", word(&src[k + 17..]));
            if modules.contains(&sub) {
                sub
            } else {
                a
            }
        } else {
            a
        };
        // Items of the crate root (lib.rs) are no module.
        if modules.contains(&name) && name != module {
            out.insert(name);
        }
    }
    if let Some(parent) = module.strip_prefix("commands::").map(|_| "commands") {
        for (k, _) in src.match_indices("super::") {
            let rest = &src[k + 7..];
            let names: Vec<String> = if let Some(list) = rest.strip_prefix('{') {
                list.split('}').next().unwrap_or("").split(',').map(|s| word(s.trim())).collect()
            } else {
                vec![word(rest)]
            };
            for n in names {
                let sibling = format!("{parent}::{n}");
                out.insert(if modules.contains(&sibling) { sibling } else { parent.to_string() });
            }
        }
    }
    out
}

fn graph() -> (BTreeMap<String, BTreeSet<String>>, BTreeMap<String, String>) {
    let mut files = Vec::new();
    rust_files(&Path::new(ROOT).join("src"), &mut files);
    files.retain(|f| !f.ends_with("main.rs") && !f.ends_with("lib.rs"));
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(f)).collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut texts: BTreeMap<String, String> = BTreeMap::new();
    for f in &files {
        let m = module_of(f);
        let text = std::fs::read_to_string(f).unwrap();
        edges.entry(m.clone()).or_default().extend(imports(&m, &text, &modules));
        texts.entry(m).or_default().push_str(&code(&text));
    }
    (edges, texts)
}

#[test]
fn the_physics_imports_no_case_no_integration_layer_and_no_sundials() {
    let (edges, texts) = graph();
    for m in PHYSICS {
        let deps = &edges[m];
        for forbidden in ["case", "scene", "solve", "oracle", "diagnosis", "batch", "output", "chart"] {
            assert!(!deps.contains(forbidden), "the physics module `{m}` imports `{forbidden}`: {deps:?}");
        }
        assert!(!deps.iter().any(|d| d.starts_with("commands")), "the physics module `{m}` imports a command: {deps:?}");
        assert!(!texts[m].contains("sundials_wrap"), "the physics module `{m}` names sundials_wrap");
    }
    assert!(!texts["case"].contains("crate::solve") && !edges["case"].iter().any(|d| d.starts_with("commands")));
}

#[test]
fn no_module_imports_itself_through_a_chain() {
    let (edges, _) = graph();
    // Depth-first search; a node met again while on the stack closes a cycle.
    fn visit(n: &str, edges: &BTreeMap<String, BTreeSet<String>>, stack: &mut Vec<String>, done: &mut BTreeSet<String>) {
        if let Some(at) = stack.iter().position(|s| s == n) {
            panic!("import cycle: {} -> {n}", stack[at..].join(" -> "));
        }
        if done.contains(n) {
            return;
        }
        stack.push(n.to_string());
        for d in edges.get(n).into_iter().flatten() {
            visit(d, edges, stack, done);
        }
        stack.pop();
        done.insert(n.to_string());
    }
    let mut done = BTreeSet::new();
    for n in edges.keys() {
        visit(n, &edges, &mut Vec::new(), &mut done);
    }
    assert!(edges["commands::plot"].contains("commands::run"), "the graph sees sibling commands: {:?}", edges["commands::plot"]);
    assert!(edges["solve"].contains("fv") && edges["case"].contains("scene"), "the graph sees crate:: imports");
}

/// The repository's text files (tracked by git).
fn tracked_text_files() -> Vec<PathBuf> {
    let out = std::process::Command::new("git").args(["ls-files"]).current_dir(ROOT).output().expect("git ls-files");
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| Path::new(ROOT).join(l))
        .filter(|p| std::fs::read_to_string(p).is_ok())
        .collect()
}

#[test]
fn nothing_points_outside_the_repository_and_model_citations_resolve() {
    let model = std::fs::read_to_string(Path::new(ROOT).join("docs/model.md")).expect("docs/model.md exists");
    // Sections are `## §N ...`, subsections `**§N.M ...**`.
    let mut sections = BTreeSet::new();
    for (k, _) in model.match_indices('§') {
        let label: String = model[k + '§'.len_utf8()..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
        let before = &model[..k];
        if before.ends_with("## ") || before.ends_with("**") {
            sections.insert(label.trim_end_matches('.').to_string());
        }
    }
    assert!(sections.contains("4.2") && sections.contains("7"), "{sections:?}");
    let mut citations = 0;
    for f in tracked_text_files() {
        let text = std::fs::read_to_string(&f).unwrap();
        let name = f.strip_prefix(ROOT).unwrap().display().to_string();
        // Spelt in pieces, so that this file does not name them itself.
        let (shared, model) = ([".", ".", "/shared"].concat(), ["MODEL", ".md"].concat());
        for bad in [shared.as_str(), model.as_str()] {
            assert!(!text.contains(bad), "{name} points outside the repository (`{bad}`)");
        }
        let cite = ["docs/model.md", " §"].concat();
        for (k, _) in text.match_indices(cite.as_str()) {
            let rest = &text[k + cite.len()..];
            let label: String = rest.chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
            let label = label.trim_end_matches('.');
            assert!(sections.contains(label), "{name} cites {cite}{label}, which is not a section");
            citations += 1;
        }
    }
    assert!(citations >= 30, "only {citations} citations of docs/model.md found");
}
