//! The crate's layers point one way. Every `crate::` and `super::` path in `src/`, grouped
//! (`crate::{a, b::{c, d}}`) or not, is read from the source text: a module may use its own
//! layer and those below (model < search < dynamic < request < export < service < the
//! binary), and no modules import one another in a cycle. Independent of the compiler's
//! view, so it also guards `cfg`'d code.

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

/// `text` with comments, string and character literals blanked (their braces and paths
/// are not code), lines kept.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if c == '"' {
            // A string (raw strings in this crate hold no quote before their end).
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                if chars[i] == '\\' {
                    i += 1;
                }
                if chars.get(i) == Some(&'\n') {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && chars.get(i + 2) == Some(&'\'') {
            i += 3;
        } else if c == '\'' && next == Some('\\') {
            i += 2;
            while i < chars.len() && chars[i] != '\'' {
                i += 1;
            }
            i += 1;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The paths a `use`-like tree names from `at` on (just past `crate::` or `super::`):
/// `a::b::{c, d::{e, f as g}}` is `a::b::c`, `a::b::d::e`, `a::b::d::f`.
fn tree_paths(code: &[char], at: usize) -> Vec<String> {
    fn skip_space(code: &[char], at: &mut usize) {
        while code.get(*at).is_some_and(|c| c.is_whitespace()) {
            *at += 1;
        }
    }
    fn tree(code: &[char], at: &mut usize, mut path: String, out: &mut Vec<String>) {
        while let Some(&c) = code
            .get(*at)
            .filter(|c| c.is_ascii_alphanumeric() || **c == '_' || **c == ':')
        {
            path.push(c);
            *at += 1;
        }
        if code.get(*at) != Some(&'{') {
            out.push(path);
            return;
        }
        *at += 1;
        loop {
            skip_space(code, at);
            if code.get(*at).is_none_or(|c| *c == '}') {
                *at += 1;
                return;
            }
            tree(code, at, path.clone(), out);
            // Past a renaming (`as name`) to the next item or the group's end.
            while code.get(*at).is_some_and(|c| *c != ',' && *c != '}') {
                *at += 1;
            }
            if code.get(*at) == Some(&',') {
                *at += 1;
            }
        }
    }
    let mut out = Vec::new();
    tree(code, &mut { at }, String::new(), &mut out);
    out
}

/// Whether `code` holds `word` at `at`, not as the end of a longer name.
fn word_at(code: &[char], at: usize, word: &str) -> bool {
    let fresh = at == 0 || !(code[at - 1].is_ascii_alphanumeric() || code[at - 1] == '_');
    fresh
        && word
            .chars()
            .enumerate()
            .all(|(k, w)| code.get(at + k) == Some(&w))
}

/// The module paths a file of `module` names, by `root` (`crate::`, or `uav_planner::` in
/// the binary) and by `super::` (from the file's module, or from an inline module in it such
/// as its tests), grouped or not, comments and literals left out, each cut to the longest
/// prefix that is a module of the crate.
fn imports(text: &str, module: &str, modules: &BTreeSet<String>, root: &str) -> BTreeSet<String> {
    let code: Vec<char> = code_only(text).chars().collect();
    let mut found = BTreeSet::new();
    let mut keep = |path: &str| {
        let segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
        if let Some(m) = (1..=segments.len())
            .rev()
            .map(|n| segments[..n].join("::"))
            .find(|m| modules.contains(m))
        {
            found.insert(m);
        }
    };
    // The brace depth each inline module (`mod tests {`) opened at: `super` there is one
    // level nearer the file's module.
    let (mut depth, mut inline): (usize, Vec<usize>) = (0, Vec::new());
    let mut at = 0;
    while at < code.len() {
        if word_at(&code, at, "mod ") {
            let mut end = at + 4;
            while code
                .get(end)
                .is_some_and(|c| c.is_ascii_alphanumeric() || *c == '_')
            {
                end += 1;
            }
            while code.get(end).is_some_and(|c| c.is_whitespace()) {
                end += 1;
            }
            if code.get(end) == Some(&'{') {
                inline.push(depth + 1);
            }
        }
        if word_at(&code, at, root) {
            for path in tree_paths(&code, at + root.len()) {
                keep(&path);
            }
        } else if word_at(&code, at, "super::") {
            let mut ups: usize = 0;
            while word_at(&code, at, "super::") {
                at += "super::".len();
                ups += 1;
            }
            let mut base: Vec<&str> = module.split("::").collect();
            base.truncate(base.len().saturating_sub(ups.saturating_sub(inline.len())));
            let prefix = base.join("::");
            for path in tree_paths(&code, at) {
                keep(&format!("{prefix}::{path}"));
            }
            continue;
        }
        match code[at] {
            '{' => depth += 1,
            '}' => {
                if inline.last() == Some(&depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            _ => {}
        }
        at += 1;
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
            let mut used = imports(&text, &module, &modules, root);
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
    modules: &'a BTreeMap<String, BTreeSet<String>>,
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
    for next in modules.get(m).into_iter().flatten() {
        if let Some(cycle) = visit(next, modules, grey, done) {
            return Some(cycle);
        }
    }
    grey.pop();
    done.insert(m);
    None
}

#[test]
fn the_modules_import_one_another_without_cycles() {
    let modules = graph();
    let (mut grey, mut done) = (Vec::new(), BTreeSet::new());
    for m in modules.keys() {
        if let Some(cycle) = visit(m, &modules, &mut grey, &mut done) {
            panic!("import cycle: {}", cycle.join(" -> "));
        }
    }
}
