//! The crate's layers point one way. Every `crate::` path in `src/` is read from the source
//! text: a module may use its own layer and those below (model < search < dynamic < request
//! < export < service < the binary), and the planning core's modules import one another
//! without cycles. Independent of the compiler's view, so it also guards `cfg`'d code.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom first, by a module path's first segment.
const LAYERS: &[&[&str]] = &[
    &["error", "model"],
    &["search"],
    &["dynamic"],
    &["request"],
    &["export"],
    &["service"],
    &["main"],
];

fn layer(module: &str) -> Option<usize> {
    let first = module.split("::").next()?;
    LAYERS.iter().position(|names| names.contains(&first))
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module a file defines: `src/model/world/mod.rs` is `model::world`.
fn module_of(src: &Path, file: &Path) -> String {
    let relative = file.strip_prefix(src).expect("under src");
    let mut parts: Vec<String> = relative
        .iter()
        .map(|p| p.to_string_lossy().trim_end_matches(".rs").to_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts.join("::")
}

/// The module paths a file names with `crate::` (or `uav_planner::` in the binary), comments
/// left out, each cut to the longest prefix that is a module of the crate.
fn imports(text: &str, modules: &BTreeSet<String>, root: &str) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find(root) {
            let tail = &rest[at + root.len()..];
            let path: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            if let Some(module) = (1..=segments.len())
                .rev()
                .map(|n| segments[..n].join("::"))
                .find(|m| modules.contains(m))
            {
                found.insert(module);
            }
            rest = tail;
        }
    }
    found
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let modules: BTreeSet<String> = files.iter().map(|f| module_of(&src, f)).collect();
    files
        .iter()
        .filter(|f| !f.ends_with("lib.rs"))
        .map(|file| {
            let module = module_of(&src, file);
            let text = std::fs::read_to_string(file).expect("a readable source");
            let root = if module == "main" {
                "uav_planner::"
            } else {
                "crate::"
            };
            let mut used = imports(&text, &modules, root);
            used.remove(&module);
            (module, used)
        })
        .collect()
}

#[test]
fn every_import_points_down_or_sideways() {
    let mut upward = Vec::new();
    for (module, used) in graph() {
        let from = layer(&module).unwrap_or_else(|| panic!("{module} is in no layer"));
        for target in used {
            let to = layer(&target).unwrap_or_else(|| panic!("{target} is in no layer"));
            if to > from {
                upward.push(format!("{module} -> {target}"));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports: {upward:#?}");
}

// Depth-first search with colours: a grey module met again closes a cycle.
fn visit<'a>(
    m: &'a str,
    core: &'a BTreeMap<String, BTreeSet<String>>,
    grey: &mut Vec<&'a str>,
    done: &mut BTreeSet<&'a str>,
) -> Option<Vec<String>> {
    if done.contains(m) {
        return None;
    }
    if let Some(at) = grey.iter().position(|g| *g == m) {
        let mut cycle: Vec<String> = grey[at..].iter().map(|s| (*s).to_owned()).collect();
        cycle.push(m.to_owned());
        return Some(cycle);
    }
    grey.push(m);
    for next in core.get(m).into_iter().flatten() {
        if let Some(cycle) = visit(next, core, grey, done) {
            return Some(cycle);
        }
    }
    grey.pop();
    done.insert(m);
    None
}

#[test]
fn the_core_modules_import_one_another_without_cycles() {
    let core: BTreeMap<String, BTreeSet<String>> = graph()
        .into_iter()
        .filter(|(m, _)| layer(m).is_some_and(|l| l <= layer("request").unwrap()))
        .collect();
    let (mut grey, mut done) = (Vec::new(), BTreeSet::new());
    for m in core.keys() {
        if let Some(cycle) = visit(m, &core, &mut grey, &mut done) {
            panic!("import cycle: {}", cycle.join(" -> "));
        }
    }
}
