//! Outputs that would overwrite an input, or each other, are refused before anything is read or
//! written. One design for every command: every file a command will write, in every form
//! ([`crate::output_paths`]: a folder-form ISO-MME test's `Channel/` files too; the
//! report's PNGs), against every file it will read ([`crate::input_paths`]: an input
//! test's `.mme` and channel files) and against each other — by device and inode where the file
//! exists (another spelling, a symbolic or hard link), else by the path it resolves to (links
//! followed, folder made absolute), compared without case where that folder's file system folds
//! case.
//!
//! Each path is resolved once and looked up in hash maps, so the check costs O(files), not
//! O(files²) (a batch of 2000 records with `--kinematics-dir` checks 4000 paths).

use crate::Error;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What a path is compared by.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Key {
    /// Device and inode of an existing file (links followed).
    id: Option<(u64, u64)>,
    /// The regular file the path ends up naming, links resolved, its folder absolute; folded to
    /// lower case where the folder's file system folds case. `None` for standard output and
    /// devices (written in place, never replaced).
    target: Option<String>,
}

/// Resolutions made, for the test that the check stays linear.
#[cfg(test)]
static RESOLVED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Whether the file system of folder `dir` (absolute) folds case: the folder found again under
/// its own name in the other case.
fn folds_case(dir: &Path, cache: &mut HashMap<PathBuf, bool>) -> bool {
    if let Some(&f) = cache.get(dir) {
        return f;
    }
    use std::os::unix::fs::MetadataExt;
    let id = |p: &Path| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let folds = dir
        .file_name()
        .map(|n| n.to_string_lossy())
        .and_then(|name| {
            let swapped: String = name
                .chars()
                .map(|c| {
                    if c.is_lowercase() {
                        c.to_uppercase().next().unwrap_or(c)
                    } else {
                        c.to_lowercase().next().unwrap_or(c)
                    }
                })
                .collect();
            (swapped != name).then(|| dir.with_file_name(swapped))
        })
        .is_some_and(|other| id(&other).is_some() && id(&other) == id(dir));
    cache.insert(dir.to_owned(), folds);
    folds
}

fn key(p: &Path, cache: &mut HashMap<PathBuf, bool>) -> Key {
    #[cfg(test)]
    RESOLVED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    use std::os::unix::fs::MetadataExt;
    let id = std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let target = match crate::resolve(p) {
        Ok(crate::Target::File(t)) => {
            let dir = t
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_owned());
            let full = t.file_name().map_or(dir.clone(), |n| dir.join(n));
            let text = full.to_string_lossy().into_owned();
            Some(if folds_case(&dir, cache) {
                text.to_lowercase()
            } else {
                text
            })
        }
        _ => None,
    };
    Key { id, target }
}

/// Where keys were seen: by identity, and by target for the paths whose file does not exist
/// (an existing file is matched by identity; a missing one can only be the same file by name).
#[derive(Default)]
struct Seen {
    ids: HashMap<(u64, u64), usize>,
    targets: HashMap<String, usize>,
    targets_without_id: HashMap<String, usize>,
}

impl Seen {
    fn insert(&mut self, k: &Key, index: usize) {
        if let Some(id) = k.id {
            self.ids.entry(id).or_insert(index);
        }
        if let Some(t) = &k.target {
            self.targets.entry(t.clone()).or_insert(index);
            if k.id.is_none() {
                self.targets_without_id.entry(t.clone()).or_insert(index);
            }
        }
    }

    /// A seen path that is the same file as `k`: both exist and share device and inode, or one
    /// of them does not exist and both name the same file.
    fn find(&self, k: &Key) -> Option<usize> {
        let target = k.target.as_ref()?;
        match k.id {
            Some(id) => self
                .ids
                .get(&id)
                .or_else(|| self.targets_without_id.get(target))
                .copied(),
            None => self.targets.get(target).copied(),
        }
    }
}

/// Refuses ([`Error::SameFile`]; the command line's exit 2) when an output names an input or another output. Each path comes with the
/// flag that gave it, for the message. Every file is compared: an input is the files it consists
/// of ([`crate::input_paths`]: an ISO-MME test's `.mme` and channel files), an output the
/// files it writes ([`crate::output_paths`]: a folder-form test's `Channel/` files).
pub fn refuse_overwriting(
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> Result<(), Error> {
    let expand = |list: &[(&str, &Path)], files: fn(&Path) -> Vec<PathBuf>| {
        list.iter()
            .flat_map(|&(flag, p)| files(p).into_iter().map(move |f| (flag.to_owned(), f)))
            .collect::<Vec<(String, PathBuf)>>()
    };
    let inputs = expand(inputs, crate::input_paths);
    let outputs = expand(outputs, crate::output_paths);
    let mut cache = HashMap::new();
    let mut seen_inputs = Seen::default();
    for (i, (_, p)) in inputs.iter().enumerate() {
        seen_inputs.insert(&key(p, &mut cache), i);
    }
    let refused = |out: &(String, PathBuf), other: &(String, PathBuf), what| Error::SameFile {
        output: out.1.clone(),
        output_flag: out.0.clone(),
        other: other.1.clone(),
        other_flag: other.0.clone(),
        what,
    };
    let mut seen_outputs = Seen::default();
    for (j, out) in outputs.iter().enumerate() {
        let k = key(&out.1, &mut cache);
        if k.target.is_none() {
            continue;
        }
        if let Some(i) = seen_inputs.find(&k) {
            return Err(refused(out, &inputs[i], "input"));
        }
        if let Some(i) = seen_outputs.find(&k) {
            return Err(refused(&outputs[i], out, "output"));
        }
        seen_outputs.insert(&k, j);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::Ordering;

    /// Each path is resolved once: 2000 inputs and 2000 outputs cost 4000 resolutions, not
    /// 4 000 000 comparisons of resolved pairs; an output that is an input is still found.
    #[test]
    fn the_check_resolves_each_path_once() {
        let dir = tempfile::tempdir().unwrap();
        let ins: Vec<PathBuf> = (0..2000)
            .map(|i| dir.path().join(format!("r{i}.csv")))
            .collect();
        for p in &ins[..10] {
            std::fs::write(p, "t\n").unwrap();
        }
        let outs: Vec<PathBuf> = (0..2000)
            .map(|i| dir.path().join(format!("K/r{i}.csv")))
            .collect();
        let inputs: Vec<(&str, &Path)> = ins.iter().map(|p| ("INPUT", p.as_path())).collect();
        let outputs: Vec<(&str, &Path)> = outs
            .iter()
            .map(|p| ("--kinematics-dir", p.as_path()))
            .collect();
        let before = RESOLVED.load(Ordering::Relaxed);
        refuse_overwriting(&inputs, &outputs).unwrap();
        assert_eq!(RESOLVED.load(Ordering::Relaxed) - before, 4000);
        // An output spelled another way than its input is refused; so is a repeated output.
        let other = dir.path().join("./r3.csv");
        let mut outputs2 = outputs.clone();
        outputs2.push(("--out", other.as_path()));
        assert!(matches!(
            refuse_overwriting(&inputs, &outputs2),
            Err(Error::SameFile { what: "input", .. })
        ));
        let mut outputs3 = outputs.clone();
        outputs3.push(("--out", outs[7].as_path()));
        assert!(matches!(
            refuse_overwriting(&inputs, &outputs3),
            Err(Error::SameFile { what: "output", .. })
        ));
    }
}
