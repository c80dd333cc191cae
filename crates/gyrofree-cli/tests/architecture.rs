//! The architecture's rules, checked (docs/ARCHITECTURE.md): run with
//! `cargo test --workspace architecture`.
//!
//! - no file under a crate's `src/` over [`MAX_LINES`] lines;
//! - `unsafe` only in the kernel module (`crates/gyrofree-array/src/kernels.rs`);
//! - every normal or build dependency of a workspace crate on another workspace crate is an
//!   edge of the crate map in ARCHITECTURE.md (section "Crate map"), read from
//!   `cargo metadata`. Dev-dependencies may reach up (tests of a low crate use the formats);
//! - no import cycle between the modules of a crate (a module may use its ancestors' and
//!   descendants' items; two unrelated modules must not reach each other), and no glob import
//!   outside test modules (an external crate's `prelude::*` excepted): `architecture/modules.rs`;
//! - every numeric constant of the threshold modules in THEORY.md's table "Thresholds";
//! - no function over `functions::MAX_FUNCTION_LINES` lines but those listed as not yet split
//!   (a list that may only shrink): `architecture/functions.rs`.
//!
//! Each checker is a function of a tree, so the tests below also run it on a made-up tree that
//! breaks the rule, and see it fail.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

#[path = "architecture/functions.rs"]
mod functions;
#[path = "architecture/modules.rs"]
mod modules;

/// The most lines a source file under a crate's `src/` may have.
const MAX_LINES: usize = 800;

/// The one file where `unsafe` may appear (relative to the workspace root).
const UNSAFE_HOME: &str = "crates/gyrofree-array/src/kernels.rs";

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `.rs` file under `crates/*/src`, relative to `root`.
fn sources(root: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    for krate in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        walk(&krate.path().join("src"), &mut out);
    }
    out.sort();
    out.into_iter()
        .map(|p| p.strip_prefix(root).unwrap().to_owned())
        .collect()
}

/// Files over the line limit, with their line counts.
fn long_files(root: &Path) -> Vec<(PathBuf, usize)> {
    sources(root)
        .into_iter()
        .filter_map(|p| {
            let n = std::fs::read_to_string(root.join(&p))
                .unwrap()
                .lines()
                .count();
            (n > MAX_LINES).then_some((p, n))
        })
        .collect()
}

/// A line's code: comments and the contents of string and character literals blanked.
fn code_of(line: &str) -> String {
    let mut out = String::new();
    let mut chars = line.chars().peekable();
    let mut in_str = false;
    while let Some(c) = chars.next() {
        if in_str {
            match c {
                '\\' => {
                    chars.next();
                }
                '"' => {
                    in_str = false;
                    out.push('"');
                }
                _ => {}
            }
            continue;
        }
        match c {
            '/' if chars.peek() == Some(&'/') => break,
            '"' => {
                in_str = true;
                out.push('"');
            }
            _ => out.push(c),
        }
    }
    out
}

/// `file:line` of each `unsafe` outside [`UNSAFE_HOME`].
fn stray_unsafe(root: &Path) -> Vec<String> {
    let mut found = Vec::new();
    for p in sources(root) {
        if p == Path::new(UNSAFE_HOME) {
            continue;
        }
        let text = std::fs::read_to_string(root.join(&p)).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = code_of(line);
            let word = code
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|w| w == "unsafe" || w == "unsafe_code");
            if word {
                found.push(format!("{}:{}", p.display(), i + 1));
            }
        }
    }
    found
}

/// The crate map of ARCHITECTURE.md: the fenced block after the heading "## Crate map", one
/// line per crate, `crate → dep, dep` (nothing after the arrow: no workspace dependency).
fn crate_map(architecture: &str) -> BTreeMap<String, BTreeSet<String>> {
    let section = architecture
        .split_once("## Crate map")
        .expect("ARCHITECTURE.md has a section \"## Crate map\"")
        .1;
    let block = section
        .split_once("```text\n")
        .expect("the crate map is a ```text block")
        .1
        .split_once("```")
        .unwrap()
        .0;
    block
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, deps) = l.split_once('→').unwrap_or_else(|| panic!("no → in {l:?}"));
            let deps = deps
                .split(',')
                .map(|d| d.split_whitespace().next().unwrap_or("").to_owned())
                .filter(|d| !d.is_empty())
                .collect();
            (name.trim().to_owned(), deps)
        })
        .collect()
}

/// Each workspace crate's normal and build dependencies on workspace crates, from
/// `cargo metadata` (optional ones included: a feature may turn them on).
fn workspace_edges(root: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(root)
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let names: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_owned())
        .collect();
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].as_str() != Some("dev"))
                .map(|d| d["name"].as_str().unwrap().to_owned())
                .filter(|d| names.contains(d))
                .collect();
            (p["name"].as_str().unwrap().to_owned(), deps)
        })
        .collect()
}

/// Edges the map does not allow, and crates it does not list.
fn forbidden_edges(
    map: &BTreeMap<String, BTreeSet<String>>,
    edges: &BTreeMap<String, BTreeSet<String>>,
) -> Vec<String> {
    let mut bad = Vec::new();
    for (krate, deps) in edges {
        let Some(allowed) = map.get(krate) else {
            bad.push(format!("{krate} is not in the crate map"));
            continue;
        };
        for d in deps.difference(allowed) {
            bad.push(format!("{krate} → {d}"));
        }
    }
    bad
}

/// The modules whose numeric constants (thresholds) THEORY.md's table "Thresholds" must list
/// (relative to the workspace root; a folder stands for every file in it).
const THRESHOLD_MODULES: [&str; 7] = [
    "crates/gyrofree/src/noise",
    "crates/gyrofree/src/health",
    "crates/gyrofree/src/diagnostics.rs",
    "crates/gyrofree/src/pipeline/clipping.rs",
    "crates/gyrofree/src/pipeline/isolate.rs",
    "crates/gyrofree/src/pipeline/rest.rs",
    "crates/gyrofree/src/pipeline/rates.rs",
];

/// The names of the numeric constants (`const NAME: f64`, `usize`, arrays and tuples of them)
/// declared in the threshold modules under `root`, with the file each is in.
fn threshold_constants(root: &Path) -> Vec<(String, PathBuf)> {
    let mut files = Vec::new();
    for m in THRESHOLD_MODULES {
        let p = root.join(m);
        if p.is_dir() {
            for e in std::fs::read_dir(&p).unwrap().flatten() {
                if e.path().extension().is_some_and(|x| x == "rs") {
                    files.push(e.path());
                }
            }
        } else if p.exists() {
            files.push(p);
        }
    }
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        for line in text.lines() {
            let code = code_of(line);
            let Some(rest) = code.split_once("const ").map(|x| x.1) else {
                continue;
            };
            let Some((name, ty)) = rest.split_once(':') else {
                continue;
            };
            let name = name.trim();
            let numeric = ["f64", "usize", "u64", "u32", "[f64", "(f64"]
                .iter()
                .any(|t| ty.trim_start().starts_with(t));
            if numeric
                && name
                    .chars()
                    .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
            {
                out.push((
                    name.to_owned(),
                    f.strip_prefix(root).unwrap_or(&f).to_owned(),
                ));
            }
        }
    }
    out
}

/// The constants THEORY.md's table "### Thresholds" lists (the first column's backticked name).
fn threshold_table(theory: &str) -> BTreeSet<String> {
    let Some(section) = theory.split_once("### Thresholds") else {
        return BTreeSet::new();
    };
    let body = section.1.split("\n## ").next().unwrap_or("");
    body.lines()
        .filter_map(|l| l.strip_prefix("| `"))
        .filter_map(|l| l.split_once('`').map(|x| x.0.to_owned()))
        .collect()
}

/// Constants of the threshold modules that the table does not list.
fn unlisted_thresholds(root: &Path) -> Vec<String> {
    let theory = std::fs::read_to_string(root.join("docs/THEORY.md")).unwrap_or_default();
    let listed = threshold_table(&theory);
    threshold_constants(root)
        .into_iter()
        .filter(|(n, _)| !listed.contains(n))
        .map(|(n, f)| format!("{n} ({})", f.display()))
        .collect()
}

mod architecture {
    use super::*;

    #[test]
    fn every_threshold_is_in_the_theory_table() {
        let missing = unlisted_thresholds(&root());
        assert!(
            missing.is_empty(),
            "constants of noise, diagnostics, clipping, isolation, rest or rate disagreement missing from THEORY.md's table \"Thresholds\" (value, where, why, measured): {missing:?}"
        );
    }

    #[test]
    fn no_module_cycle_and_no_glob_import() {
        let src = sources(&root());
        let cycles = modules::module_cycles(&root(), &src, code_of);
        let globs = modules::glob_imports(&root(), &src, code_of);
        assert!(
            cycles.is_empty() && globs.is_empty(),
            "import cycles between modules (move what both use to a module of its own): {cycles:?}; glob imports outside test modules (name what the file uses): {globs:?}"
        );
    }

    #[test]
    fn no_flag_name_in_the_engine_and_every_command_an_entry_point() {
        let flags = modules::flag_names(&root(), &sources(&root()));
        assert!(
            flags.is_empty(),
            "engine messages naming a command-line flag (they reach Python and library users; say what, not which flag): {flags:?}"
        );
        let cli = std::fs::read_to_string(root().join("crates/gyrofree-cli/src/cli.rs")).unwrap();
        let arch = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
        let missing = modules::missing_entry_points(&cli, &arch);
        assert!(
            missing.is_empty(),
            "subcommands missing from ARCHITECTURE.md's \"Entry points\": {missing:?}"
        );
    }

    #[test]
    fn no_source_file_over_the_line_limit() {
        let long = long_files(&root());
        assert!(
            long.is_empty(),
            "files over {MAX_LINES} lines (split them along their concepts): {long:?}"
        );
    }

    #[test]
    fn no_function_over_the_line_limit() {
        let long = functions::long_functions(&root(), &sources(&root()));
        assert!(
            long.is_empty(),
            "functions over {} lines (split them where a stage ends): {long:?}",
            functions::MAX_FUNCTION_LINES
        );
    }

    #[test]
    fn unsafe_only_in_the_kernel_module() {
        let stray = stray_unsafe(&root());
        assert!(stray.is_empty(), "unsafe outside {UNSAFE_HOME}: {stray:?}");
    }

    #[test]
    fn every_crate_edge_is_in_the_map() {
        let text = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
        let map = crate_map(&text);
        let edges = workspace_edges(&root());
        let bad = forbidden_edges(&map, &edges);
        assert!(
            bad.is_empty(),
            "dependencies ARCHITECTURE.md's crate map does not allow: {bad:?}"
        );
        // The map lists no crate that does not exist.
        for k in map.keys() {
            assert!(
                edges.contains_key(k),
                "the crate map lists {k}, which is not a workspace crate"
            );
        }
    }

    /// The checkers fail on a tree that breaks each rule.
    #[test]
    fn checkers_catch_a_broken_tree() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("crates/demo/src");
        std::fs::create_dir_all(&src).unwrap();
        std::fs::write(src.join("ok.rs"), "fn f() {}\n".repeat(MAX_LINES)).unwrap();
        assert!(long_files(dir.path()).is_empty());
        std::fs::write(src.join("long.rs"), "fn f() {}\n".repeat(MAX_LINES + 1)).unwrap();
        let long = long_files(dir.path());
        assert_eq!(
            long,
            vec![(PathBuf::from("crates/demo/src/long.rs"), MAX_LINES + 1)]
        );
        // unsafe in code is found; in a comment or a string it is not.
        std::fs::write(
            src.join("ok.rs"),
            "// unsafe here is prose\nconst S: &str = \"unsafe\";\n",
        )
        .unwrap();
        assert!(stray_unsafe(dir.path()).is_empty());
        std::fs::write(src.join("bad.rs"), "fn g() { unsafe { h() } }\n").unwrap();
        assert_eq!(stray_unsafe(dir.path()), vec!["crates/demo/src/bad.rs:1"]);
        // An edge the map does not have.
        let map = crate_map("## Crate map\n```text\na →\nb → a\n```\n");
        let mut edges = BTreeMap::new();
        edges.insert("a".to_owned(), BTreeSet::from(["b".to_owned()]));
        edges.insert("b".to_owned(), BTreeSet::from(["a".to_owned()]));
        assert_eq!(forbidden_edges(&map, &edges), vec!["a → b"]);
        // A module cycle (a → b → a, one of them through a use group) and a glob import are
        // found; a glob in a test module, a prelude and a parent–child use are not.
        let cyc = dir.path().join("crates/cyc/src");
        std::fs::create_dir_all(cyc.join("p")).unwrap();
        std::fs::write(cyc.join("lib.rs"), "mod a;\nmod b;\nmod p;\n").unwrap();
        std::fs::write(cyc.join("a.rs"), "use crate::b::f;\npub fn g() {}\n").unwrap();
        std::fs::write(cyc.join("b.rs"), "use crate::{a::g, p};\npub fn f() {}\n").unwrap();
        std::fs::write(
            cyc.join("p/mod.rs"),
            "mod q;\nuse q::h;\nuse rayon::prelude::*;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
        )
        .unwrap();
        std::fs::write(cyc.join("p/q.rs"), "use super::*;\npub fn h() {}\n").unwrap();
        let src = sources(dir.path());
        assert_eq!(
            modules::module_cycles(dir.path(), &src, code_of),
            vec!["cyc: a → b → a"]
        );
        assert_eq!(
            modules::glob_imports(dir.path(), &src, code_of),
            vec!["crates/cyc/src/p/q.rs:1"]
        );
        // A flag name in an engine crate's message; a subcommand without an entry point.
        let engine = dir.path().join("crates/gyrofree/src");
        std::fs::create_dir_all(&engine).unwrap();
        std::fs::write(
            engine.join("lib.rs"),
            "// --method in a comment is prose\nfn e() -> String { format!(\"give --method fused\") }\n",
        )
        .unwrap();
        assert_eq!(
            modules::flag_names(dir.path(), &sources(dir.path())),
            vec!["crates/gyrofree/src/lib.rs:2"]
        );
        assert_eq!(
            modules::missing_entry_points(
                "enum Command {\n    Demo(DemoArgs),\n    Export(ExportArgs),\n}\n",
                "## Entry points\n- `demo`: demo.rs\n## Next\n- `export`: not here\n"
            ),
            vec!["export"]
        );
        // A function over the limit is found (its braces in code only: a brace in a string,
        // a character or a comment does not count); one at the limit and a test module's are not.
        let body = |n: usize| "    let x = 1;\n".repeat(n);
        let at_limit = format!(
            "fn short() {{\n{}}}\n",
            body(functions::MAX_FUNCTION_LINES - 2)
        );
        let over = format!(
            "pub(crate) fn long(a: &str) -> char {{\n    let s = \"}}\"; // }}\n{}    '}}'\n}}\n",
            body(functions::MAX_FUNCTION_LINES - 3)
        );
        let tests = format!(
            "#[cfg(test)]\nmod tests {{\n    fn t() {{\n{}    }}\n}}\n",
            body(200)
        );
        assert!(functions::long_functions_of(&(at_limit.clone() + &tests)).is_empty());
        assert_eq!(
            functions::long_functions_of(&(at_limit + &over)),
            vec![("long".to_owned(), functions::MAX_FUNCTION_LINES + 1)]
        );
        // A threshold constant missing from THEORY's table.
        let noise = dir.path().join("crates/gyrofree/src/noise");
        std::fs::create_dir_all(&noise).unwrap();
        std::fs::write(
            noise.join("mod.rs"),
            "pub(crate) const LISTED: f64 = 1.0;\nconst PLANTED: usize = 3;\nconst S: &str = \"x\";\n",
        )
        .unwrap();
        std::fs::create_dir_all(dir.path().join("docs")).unwrap();
        std::fs::write(
            dir.path().join("docs/THEORY.md"),
            "### Thresholds\n| constant | value |\n|---|---|\n| `LISTED` | 1 |\n",
        )
        .unwrap();
        assert_eq!(
            unlisted_thresholds(dir.path()),
            vec!["PLANTED (crates/gyrofree/src/noise/mod.rs)"]
        );
    }
}
