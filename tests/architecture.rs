//! The layers of docs/design.md hold: each layer is a folder of `src/`
//! whose modules are private behind its face (`mod.rs`), and it imports
//! only the layers below it — the physics none (and never SUNDIALS), the
//! integration the physics, input and output both, the commands all —
//! judged from every path its code names, in every form a `use` can take
//! (`crate::{io::Case, physics::{Model, Params}}`, `super::`, inline
//! `crate::x::y(...)`); no module imports, through any chain, a module that
//! imports it; nothing in the repository points outside it; and every
//! citation of the model in the code names a section of docs/model.md.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The layers, bottom up (docs/design.md), and what each may import.
const LAYERS: [(&str, &[&str]); 4] = [
    ("physics", &["physics"]),
    ("integration", &["physics", "integration"]),
    ("io", &["physics", "integration", "io"]),
    ("commands", &["physics", "integration", "io", "commands"]),
];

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

/// The module path of a file of `src/`: `physics::fv` for
/// `src/physics/fv.rs`, `physics::fv::jacobian` for its `fv/jacobian.rs`,
/// `commands` for `src/commands/mod.rs`, `` for `lib.rs` and `main.rs`.
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(Path::new(ROOT).join("src")).unwrap();
    let mut parts: Vec<String> = rel.with_extension("").iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib" || p == "main") {
        parts.pop();
    }
    parts
}

/// The code of a file without its comments and string literals (so that
/// prose and messages do not count).
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b: Vec<char> = text.chars().collect();
    let (mut i, mut depth) = (0, 0usize);
    while i < b.len() {
        let next = b.get(i + 1).copied();
        if depth > 0 {
            if b[i] == '*' && next == Some('/') {
                depth -= 1;
                i += 2;
            } else if b[i] == '/' && next == Some('*') {
                depth += 1;
                i += 2;
            } else {
                i += 1;
            }
            continue;
        }
        match (b[i], next) {
            ('/', Some('/')) => {
                while i < b.len() && b[i] != '\n' {
                    i += 1;
                }
            }
            ('/', Some('*')) => {
                depth = 1;
                i += 2;
            }
            ('"', _) => {
                i += 1;
                while i < b.len() && b[i] != '"' {
                    i += if b[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
                out.push_str("\"\"");
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    out
}

/// Every path a `use` tree names, expanded: `crate::{io::Case, physics::{A, B}}`
/// gives `crate::io::Case`, `crate::physics::A`, `crate::physics::B`.
fn expand(prefix: &str, tree: &str, out: &mut Vec<String>) {
    let tree = tree.trim();
    let join = |a: &str, b: &str| if a.is_empty() { b.to_string() } else { format!("{a}::{b}") };
    match tree.find('{') {
        None => out.push(join(prefix, tree.split(" as ").next().unwrap_or("").trim())),
        Some(open) => {
            let head = tree[..open].trim().trim_end_matches("::");
            let inner = &tree[open + 1..tree.rfind('}').expect("a closing brace")];
            let (mut level, mut from) = (0, 0);
            let mut items = Vec::new();
            for (k, c) in inner.char_indices() {
                match c {
                    '{' => level += 1,
                    '}' => level -= 1,
                    ',' if level == 0 => {
                        items.push(&inner[from..k]);
                        from = k + 1;
                    }
                    _ => {}
                }
            }
            items.push(&inner[from..]);
            for item in items.into_iter().filter(|i| !i.trim().is_empty()) {
                expand(&join(prefix, head), item, out);
            }
        }
    }
}

/// Every path that starts at `crate`, `super` or `self` in a file's code:
/// those of its `use` trees, expanded, and those written inline.
fn paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find("use ") {
        let before = rest[..k].chars().last();
        let after = &rest[k + 4..];
        if before.is_none_or(|c| !(c.is_alphanumeric() || c == '_')) {
            if let Some(end) = after.find(';') {
                expand("", &after[..end], &mut out);
            }
        }
        rest = after;
    }
    let b = code.as_bytes();
    for root in ["crate::", "super::", "self::"] {
        for (k, _) in code.match_indices(root) {
            if k > 0 && (b[k - 1].is_ascii_alphanumeric() || b[k - 1] == b'_' || b[k - 1] == b':') {
                continue;
            }
            let len = code[k..].find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':')).unwrap_or(code.len() - k);
            out.push(code[k..k + len].trim_end_matches(':').to_string());
        }
    }
    out.retain(|p| p.contains("::") && (p.starts_with("crate") || p.starts_with("super") || p.starts_with("self")));
    out.sort();
    out.dedup();
    out
}

/// The module path `path` names from `module`'s file (`super` resolved;
/// `crate::` dropped).
fn resolve(module: &[String], path: &str) -> Vec<String> {
    let parts: Vec<&str> = path.split("::").collect();
    let mut at: Vec<String> = match parts[0] {
        "crate" => Vec::new(),
        _ => module.to_vec(),
    };
    let mut rest = &parts[1.min(parts.len())..];
    if parts[0] == "super" {
        at.pop();
    }
    while rest.first() == Some(&"super") {
        at.pop();
        rest = &rest[1..];
    }
    at.extend(rest.iter().map(|s| s.to_string()));
    at
}

/// Each file's module, layer and the layers its code names.
fn files() -> Vec<(PathBuf, Vec<String>, String, BTreeSet<String>)> {
    let mut files = Vec::new();
    rust_files(&Path::new(ROOT).join("src"), &mut files);
    let layers: BTreeSet<&str> = LAYERS.iter().map(|(l, _)| *l).collect();
    files
        .into_iter()
        .map(|f| {
            let module = module_of(&f);
            let layer = module.first().cloned().unwrap_or_default();
            let text = code(&std::fs::read_to_string(&f).unwrap());
            let named = paths(&text)
                .iter()
                .filter_map(|p| resolve(&module, p).first().cloned())
                .filter(|l| layers.contains(l.as_str()))
                .collect();
            (f, module, layer, named)
        })
        .collect()
}

#[test]
fn the_path_parser_sees_every_form_of_use() {
    let text = "use crate::{io::Case, physics::{Model, Params as P}};\nuse super::run;\nfn f() { crate::integration::run(x); }\n// crate::commands::no\nlet s = \"crate::commands::no\";";
    let got = paths(&code(text));
    assert_eq!(got, ["crate::integration::run", "crate::io::Case", "crate::physics::Model", "crate::physics::Params", "super::run"]);
    let m = vec!["commands".to_string(), "run".to_string()];
    assert_eq!(resolve(&m, "super::batch::Shard"), ["commands", "batch", "Shard"]);
    assert_eq!(resolve(&["physics".into(), "fv".into(), "jacobian".into()], "super::super::lanes"), ["physics", "lanes"]);
}

#[test]
fn each_layer_imports_only_the_layers_below_it() {
    let all = files();
    assert!(all.len() > 30, "{} files", all.len());
    for (file, _, layer, named) in &all {
        let Some((_, may)) = LAYERS.iter().find(|(l, _)| l == layer) else {
            // lib.rs and main.rs stand above the layers.
            continue;
        };
        for n in named {
            assert!(may.contains(&n.as_str()), "{} (layer {layer}) imports the layer {n}", file.display());
        }
    }
    let names = |l: &str| all.iter().filter(|f| f.2 == l).flat_map(|f| f.3.iter().cloned()).collect::<BTreeSet<_>>();
    assert!(names("commands").contains("io") && names("io").contains("integration") && names("integration").contains("physics"), "the parser sees the layers");
    for (file, _, layer, _) in &all {
        if layer == "physics" {
            let text = code(&std::fs::read_to_string(file).unwrap());
            assert!(!text.contains("sundials_wrap"), "{} (physics) names sundials_wrap", file.display());
        }
    }
}

#[test]
fn each_layers_modules_are_private_behind_its_face() {
    for (layer, _) in LAYERS.iter().take(3) {
        let face = std::fs::read_to_string(Path::new(ROOT).join("src").join(layer).join("mod.rs")).unwrap();
        let code = code(&face);
        assert!(!code.contains("pub mod") && !code.contains("pub(crate) mod"), "src/{layer}/mod.rs makes a module public: its face is its re-exports");
        assert!(code.contains("pub use"), "src/{layer}/mod.rs re-exports nothing");
        let mut found = Vec::new();
        rust_files(&Path::new(ROOT).join("src").join(layer), &mut found);
        for f in found.iter().filter(|f| f.parent() == Some(&Path::new(ROOT).join("src").join(layer)) && !f.ends_with("mod.rs")) {
            let stem = f.file_stem().unwrap().to_string_lossy();
            assert!(code.contains(&format!("mod {stem};")), "src/{layer}/mod.rs does not declare {stem}");
        }
    }
    let lib = code(&std::fs::read_to_string(Path::new(ROOT).join("src/lib.rs")).unwrap());
    let mods: Vec<&str> = lib.lines().filter_map(|l| l.trim().strip_prefix("pub mod ")).map(|m| m.trim_end_matches(';')).collect();
    assert_eq!(mods, ["commands", "integration", "io", "physics"], "src/ is the four layers");
}

#[test]
fn no_module_imports_itself_through_a_chain() {
    // The graph of modules (a layer's module, e.g. `physics::fv`) and the
    // modules their paths name.
    let all = files();
    let key = |m: &[String]| m.iter().take(2).cloned().collect::<Vec<_>>().join("::");
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let modules: BTreeSet<String> = all.iter().map(|f| key(&f.1)).collect();
    for (file, module, _, _) in &all {
        let text = code(&std::fs::read_to_string(file).unwrap());
        let me = key(module);
        for p in paths(&text) {
            let r = resolve(module, &p);
            for n in [2, 1] {
                let target = r.iter().take(n).cloned().collect::<Vec<_>>().join("::");
                if modules.contains(&target) {
                    if target != me && !me.starts_with(&format!("{target}::")) && !target.is_empty() {
                        edges.entry(me.clone()).or_default().insert(target);
                    }
                    break;
                }
            }
        }
    }
    // A layer's face (`physics`) stands for the modules it re-exports: an
    // edge into a face is an edge into the layer, which the layer test
    // judges; here the modules' own chains.
    fn visit(n: &str, edges: &BTreeMap<String, BTreeSet<String>>, stack: &mut Vec<String>, done: &mut BTreeSet<String>) {
        if let Some(at) = stack.iter().position(|s| s == n) {
            panic!("import cycle: {} -> {n}", stack[at..].join(" -> "));
        }
        if done.contains(n) {
            return;
        }
        stack.push(n.to_string());
        for d in edges.get(n).into_iter().flatten().filter(|d| d.contains("::")) {
            visit(d, edges, stack, done);
        }
        stack.pop();
        done.insert(n.to_string());
    }
    let mut done = BTreeSet::new();
    for n in edges.keys() {
        visit(n, &edges, &mut Vec::new(), &mut done);
    }
    assert!(edges["commands::plot"].contains("commands::run"), "the graph sees sibling commands: {:?}", edges.get("commands::plot"));
    assert!(edges["integration::solve"].contains("integration::diagnosis"), "the graph sees a layer's own modules: {:?}", edges.get("integration::solve"));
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
