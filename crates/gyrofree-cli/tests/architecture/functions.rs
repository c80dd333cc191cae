//! The function-length rule: no function under a crate's `src/` (test modules aside) longer
//! than [`MAX_FUNCTION_LINES`] lines from its `fn` line to its closing brace.

use std::path::{Path, PathBuf};

/// The most lines a function may span (its `fn` line to its closing brace).
pub const MAX_FUNCTION_LINES: usize = 120;

/// The text with comments and the contents of string and character literals blanked (each
/// blanked character a space, newlines kept), so that braces and `fn` are counted in code only.
fn code(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let blank = |out: &mut String, ch: char| out.push(if ch == '\n' { '\n' } else { ' ' });
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                blank(&mut out, c[i]);
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                    continue;
                }
                blank(&mut out, c[i]);
                i += 1;
            }
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // A raw string r#…"…"#…: ends at a quote followed by as many hashes.
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            out.push('"');
            for _ in i + 1..=j {
                out.push(' ');
            }
            out.pop();
            i = j + 1;
            while i < c.len() {
                if c[i] == '"' && (1..=hashes).all(|h| c.get(i + h) == Some(&'#')) {
                    out.push('"');
                    for _ in 0..hashes {
                        out.push(' ');
                    }
                    i += 1 + hashes;
                    break;
                }
                blank(&mut out, c[i]);
                i += 1;
            }
        } else if c[i] == '"' {
            out.push('"');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    blank(&mut out, c[i]);
                    i += 1;
                }
                if i < c.len() {
                    blank(&mut out, c[i]);
                    i += 1;
                }
            }
            out.push('"');
            i += 1;
        } else if c[i] == '\'' && next == Some('\\') {
            // An escaped character literal.
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '\'' {
                blank(&mut out, c[i]);
                i += 1;
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' && c.get(i + 2) == Some(&'\'') {
            out.push_str("   ");
            i += 3;
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// Functions of `text` (one source file) over the limit, with their spans: `(name, lines)`.
/// Test modules (`#[cfg(test)] mod …`) are left out.
pub fn long_functions_of(text: &str) -> Vec<(String, usize)> {
    let code = code(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    let mut test_attr = false;
    while i < lines.len() {
        let l = lines[i].trim_start();
        if l.starts_with("#[cfg(test)]") {
            test_attr = true;
            i += 1;
            continue;
        }
        if test_attr && (l.starts_with("mod ") || l.starts_with("pub mod ")) {
            // Skip the test module whole.
            i = block_end(&lines, i) + 1;
            test_attr = false;
            continue;
        }
        if !l.is_empty() && !l.starts_with("#[") {
            test_attr = false;
        }
        if let Some(name) = fn_name(l) {
            let end = block_end(&lines, i);
            let span = end - i + 1;
            if span > MAX_FUNCTION_LINES {
                out.push((name, span));
            }
        }
        i += 1;
    }
    out
}

/// The name of the function a code line declares, if it does (`fn name` after its qualifiers).
fn fn_name(line: &str) -> Option<String> {
    let words: Vec<&str> = line
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| !w.is_empty())
        .collect();
    let qualifiers = [
        "pub", "crate", "super", "in", "const", "async", "unsafe", "extern",
    ];
    let k = words.iter().position(|w| !qualifiers.contains(w))?;
    (words[k] == "fn").then(|| words.get(k + 1).map(|w| (*w).to_owned()))?
}

/// The line of the brace that closes the block opened at or after line `start` (`start` itself
/// for a declaration that ends in `;` before any brace).
fn block_end(lines: &[&str], start: usize) -> usize {
    let mut depth = 0usize;
    let mut opened = false;
    for (j, l) in lines.iter().enumerate().skip(start) {
        for ch in l.chars() {
            match ch {
                '{' => {
                    depth += 1;
                    opened = true;
                }
                '}' => depth = depth.saturating_sub(1),
                ';' if !opened => return j,
                _ => {}
            }
            if opened && depth == 0 {
                return j;
            }
        }
    }
    lines.len().saturating_sub(1)
}

/// Every function over the limit in `sources` (relative to `root`): `(file, name, lines)`.
pub fn long_functions(root: &Path, sources: &[PathBuf]) -> Vec<(String, String, usize)> {
    let mut out = Vec::new();
    for p in sources {
        let text = std::fs::read_to_string(root.join(p)).unwrap();
        for (name, n) in long_functions_of(&text) {
            out.push((p.display().to_string(), name, n));
        }
    }
    out
}
