//! The module rules inside each crate: no import cycle between modules (a module may use its
//! ancestors' and descendants' items; two modules neither of which contains the other must not
//! use each other, directly or through others), and no glob import (`use …::*`, an external
//! crate's designated `prelude::*` excepted) outside test modules, so a reader sees what each
//! file uses.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A source file's module path in its crate (`src/lib.rs` → `[]`, `src/a/mod.rs` → `[a]`,
/// `src/a/b.rs` → `[a, b]`), from its path under `crates/<crate>/src/`.
fn module_of(rel: &Path) -> Option<(String, Vec<String>)> {
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    let src = parts.iter().position(|p| p == "src")?;
    let krate = parts.get(src - 1)?.clone();
    let mut m: Vec<String> = parts[src + 1..].to_vec();
    let last = m.pop()?;
    let stem = last.strip_suffix(".rs")?.to_owned();
    if !(stem == "lib" || stem == "main" || stem == "mod") {
        m.push(stem);
    }
    Some((krate, m))
}

/// The file's code outside test modules: comments and string contents blanked (by
/// `code_of`), and everything from a `#[cfg(test)]` line on cut (the test modules sit at
/// the end of a file); a file named `tests.rs` is a test module whole.
fn code_outside_tests(rel: &Path, text: &str, code_of: fn(&str) -> String) -> String {
    if rel.file_name().is_some_and(|n| n == "tests.rs") {
        return String::new();
    }
    let mut out = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            // An inline test module (`mod tests {`) runs to the end; a declaration
            // (`mod tests;`) is one line.
            let next = lines.peek().map_or("", |l| l.trim());
            if next.ends_with('{') {
                break;
            }
            lines.next();
            out.push('\n');
            out.push('\n');
            continue;
        }
        out.push_str(&code_of(line));
        out.push('\n');
    }
    out
}

/// The paths a piece of code names from `crate::` or `super::` (groups `{a, b::c}` expanded;
/// `super` resolved against `here`, the module of the file: for `mod.rs` and `lib.rs` files
/// `here` is the module itself). Each path as module segments, as far as they go.
fn referenced(code: &str, here: &[String]) -> Vec<Vec<String>> {
    let bytes: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    while i < bytes.len() {
        // A word boundary, then `crate::` or `super::`.
        if i > 0 && (is_ident(bytes[i - 1]) || bytes[i - 1] == ':') {
            i += 1;
            continue;
        }
        let at = |j: usize, word: &str| {
            word.chars()
                .enumerate()
                .all(|(k, c)| bytes.get(j + k) == Some(&c))
        };
        let (mut base, mut j) = if at(i, "crate::") {
            (Vec::new(), i + 7)
        } else if at(i, "super::") {
            let mut b = here.to_vec();
            b.pop();
            (b, i + 7)
        } else {
            i += 1;
            continue;
        };
        // Further `super::`.
        while at(j, "super::") {
            base.pop();
            j += 7;
        }
        let (paths, end) = parse_tree(&bytes, j);
        for p in paths {
            let mut full = base.clone();
            full.extend(p);
            out.push(full);
        }
        i = end.max(i + 1);
    }
    out
}

/// A use tree at `bytes[j..]`: `a::b::c`, `a::{b, c::d}`, `{a, b}`; its paths and where it
/// ends.
fn parse_tree(bytes: &[char], mut j: usize) -> (Vec<Vec<String>>, usize) {
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let skip_ws = |j: &mut usize| {
        while *j < bytes.len() && bytes[*j].is_whitespace() {
            *j += 1;
        }
    };
    let mut prefix: Vec<String> = Vec::new();
    loop {
        skip_ws(&mut j);
        if j < bytes.len() && bytes[j] == '{' {
            j += 1;
            let mut all = Vec::new();
            loop {
                skip_ws(&mut j);
                if j >= bytes.len() || bytes[j] == '}' {
                    j += 1;
                    break;
                }
                let (sub, end) = parse_tree(bytes, j);
                for s in sub {
                    let mut p = prefix.clone();
                    p.extend(s);
                    all.push(p);
                }
                j = end;
                skip_ws(&mut j);
                if j < bytes.len() && bytes[j] == ',' {
                    j += 1;
                }
            }
            return (all, j);
        }
        let start = j;
        while j < bytes.len() && is_ident(bytes[j]) {
            j += 1;
        }
        if j == start {
            return (vec![prefix], j);
        }
        prefix.push(bytes[start..j].iter().collect());
        if bytes.len() > j + 1 && bytes[j] == ':' && bytes[j + 1] == ':' {
            j += 2;
            continue;
        }
        // Past `as name`, up to the tree's end.
        while j < bytes.len() && !matches!(bytes[j], ',' | '}' | ';' | '\n') {
            j += 1;
        }
        return (vec![prefix], j);
    }
}

/// Every crate's module graph: `(crate, module) → modules it uses` (the longest module prefix
/// of each path), edges between a module and its ancestors or descendants left out.
fn module_graph(
    root: &Path,
    sources: &[PathBuf],
    code_of: fn(&str) -> String,
) -> BTreeMap<(String, Vec<String>), BTreeSet<Vec<String>>> {
    let modules: BTreeSet<(String, Vec<String>)> =
        sources.iter().filter_map(|p| module_of(p)).collect();
    let mut graph: BTreeMap<(String, Vec<String>), BTreeSet<Vec<String>>> = BTreeMap::new();
    for p in sources {
        let Some((krate, here)) = module_of(p) else {
            continue;
        };
        let text = std::fs::read_to_string(root.join(p)).unwrap_or_default();
        let code = code_outside_tests(p, &text, code_of);
        let entry = graph.entry((krate.clone(), here.clone())).or_default();
        for path in referenced(&code, &here) {
            // The longest prefix that is a module of the crate.
            let Some(target) = (0..=path.len())
                .rev()
                .map(|n| path[..n].to_vec())
                .find(|m| modules.contains(&(krate.clone(), m.clone())))
            else {
                continue;
            };
            let related = target.starts_with(&here) || here.starts_with(&target);
            if !related {
                entry.insert(target);
            }
        }
    }
    graph
}

/// The import cycles between modules: each as `crate: a → b → a`, the shortest found from each
/// module (one per set of modules).
pub fn module_cycles(root: &Path, sources: &[PathBuf], code_of: fn(&str) -> String) -> Vec<String> {
    let graph = module_graph(root, sources, code_of);
    let mut seen: BTreeSet<BTreeSet<Vec<String>>> = BTreeSet::new();
    let mut out = Vec::new();
    for (krate, start) in graph.keys() {
        // Breadth-first from `start` back to itself.
        let mut parent: BTreeMap<Vec<String>, Vec<String>> = BTreeMap::new();
        let mut queue = std::collections::VecDeque::from([start.clone()]);
        let mut found = None;
        while let Some(m) = queue.pop_front() {
            let Some(next) = graph.get(&(krate.clone(), m.clone())) else {
                continue;
            };
            for n in next {
                if n == start {
                    found = Some(m.clone());
                    break;
                }
                if !parent.contains_key(n) {
                    parent.insert(n.clone(), m.clone());
                    queue.push_back(n.clone());
                }
            }
            if found.is_some() {
                break;
            }
        }
        let Some(last) = found else { continue };
        let mut chain = vec![last.clone()];
        let mut at = last;
        while &at != start {
            at = parent[&at].clone();
            chain.push(at.clone());
        }
        chain.reverse();
        let set: BTreeSet<Vec<String>> = chain.iter().cloned().collect();
        if seen.insert(set) {
            let name = |m: &Vec<String>| {
                if m.is_empty() {
                    "crate".to_owned()
                } else {
                    m.join("::")
                }
            };
            let mut text: Vec<String> = chain.iter().map(name).collect();
            text.push(name(start));
            out.push(format!("{krate}: {}", text.join(" → ")));
        }
    }
    out
}

/// `file:line` of each glob import (`use …::*;`, also inside a group) outside test modules, an
/// external crate's `prelude::*` excepted.
pub fn glob_imports(root: &Path, sources: &[PathBuf], code_of: fn(&str) -> String) -> Vec<String> {
    let mut out = Vec::new();
    for p in sources {
        let text = std::fs::read_to_string(root.join(p)).unwrap_or_default();
        let code = code_outside_tests(p, &text, code_of);
        let mut in_use = false;
        for (i, line) in code.lines().enumerate() {
            let t = line.trim_start();
            if t.starts_with("use ")
                || t.starts_with("pub use ")
                || t.starts_with("pub(crate) use ")
                || t.starts_with("pub(super) use ")
            {
                in_use = true;
            }
            // A crate's designated prelude (`rayon::prelude::*`, `pyo3::prelude::*`) is how
            // that crate is meant to be used; every other glob hides what the file takes.
            let glob = line.contains("::*") || line.contains("{*") || line.contains(", *");
            if in_use && glob && !line.contains("prelude::*") {
                out.push(format!("{}:{}", p.display(), i + 1));
            }
            if line.contains(';') {
                in_use = false;
            }
        }
    }
    out
}

/// The crates of the engine: their messages reach Python and library users as well as the
/// command line, so none names a command-line flag (the CLI adds those).
pub const ENGINE_CRATES: [&str; 9] = [
    "gyrofree",
    "gyrofree-array",
    "gyrofree-metrics",
    "gyrofree-omega",
    "gyrofree-record",
    "gyrofree-sim",
    "gyrofree-so3",
    "gyrofree-stats",
    "gyrofree-truth",
];

/// The contents of the string literals of a line (not inside a `//` comment).
fn strings_of(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur: Option<String> = None;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (&mut cur, c) {
            (None, '/') if chars.peek() == Some(&'/') => break,
            (None, '"') => cur = Some(String::new()),
            (Some(s), '\\') => {
                s.push('\\');
                if let Some(n) = chars.next() {
                    s.push(n);
                }
            }
            (Some(_), '"') => out.push(cur.take().unwrap_or_default()),
            (Some(s), c) => s.push(c),
            (None, _) => {}
        }
    }
    out
}

/// `file:line` of each string literal of an engine crate (outside test modules) that names a
/// command-line flag (`--` and a lower-case letter).
pub fn flag_names(root: &Path, sources: &[PathBuf]) -> Vec<String> {
    let mut out = Vec::new();
    for p in sources {
        let Some((krate, _)) = module_of(p) else {
            continue;
        };
        if !ENGINE_CRATES.contains(&krate.as_str())
            || p.file_name().is_some_and(|n| n == "tests.rs")
        {
            continue;
        }
        let text = std::fs::read_to_string(root.join(p)).unwrap_or_default();
        for (i, line) in text.lines().enumerate() {
            if line.trim_start().starts_with("#[cfg(test)]") {
                break;
            }
            let flag = strings_of(line).iter().any(|s| {
                s.as_bytes()
                    .windows(3)
                    .any(|w| w[0] == b'-' && w[1] == b'-' && w[2].is_ascii_lowercase())
            });
            if flag {
                out.push(format!("{}:{}", p.display(), i + 1));
            }
        }
    }
    out
}

/// The CLI's subcommands (the variants of `cli.rs`'s `enum Command`, in kebab case) that
/// ARCHITECTURE.md's "## Entry points" does not list as `` - `name` `` (or in a list after one).
pub fn missing_entry_points(cli: &str, architecture: &str) -> Vec<String> {
    let Some(start) = cli.find("enum Command {") else {
        return vec!["no enum Command in cli.rs".into()];
    };
    let body = &cli[start..cli[start..].find("\n}").map_or(cli.len(), |e| start + e)];
    let commands: Vec<String> = body
        .lines()
        .filter_map(|l| {
            let t = l.trim();
            let name = t.split('(').next()?;
            (t.contains('(') && name.chars().next()?.is_ascii_uppercase() && !t.starts_with("#["))
                .then(|| name.to_ascii_lowercase())
        })
        .collect();
    let section = architecture
        .split_once("## Entry points")
        .map_or("", |(_, rest)| rest.split("\n## ").next().unwrap_or(""));
    let listed: Vec<String> = section
        .lines()
        .filter_map(|l| l.strip_prefix("- "))
        .flat_map(|l| {
            let head = l.split(':').next().unwrap_or("");
            head.split(',')
                .map(|c| c.trim().trim_matches('`').to_owned())
                .collect::<Vec<_>>()
        })
        .collect();
    commands
        .into_iter()
        .filter(|c| !listed.contains(c))
        .collect()
}
