//! Outputs that would overwrite an input, or each other, are refused before anything is read or
//! written: the same file by another spelling (`./data.csv`), a symbolic link or a hard link to
//! it — compared by device and inode, and by resolved path.

use crate::error::CliError;
use std::path::{Path, PathBuf};

/// Device and inode of an existing file (links followed).
fn identity(p: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()))
}

/// The regular file an output path ends up writing, links resolved and its folder made
/// absolute; `None` for standard output and devices (written in place, never replaced).
fn file_target(p: &Path) -> Option<PathBuf> {
    match gyrofree_io::resolve(p).ok()? {
        gyrofree_io::Target::File(t) => {
            let dir = t
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_owned());
            Some(t.file_name().map_or(dir.clone(), |n| dir.join(n)))
        }
        _ => None,
    }
}

fn same(a: &Path, b: &Path) -> bool {
    if let (Some(x), Some(y)) = (identity(a), identity(b)) {
        return x == y;
    }
    matches!((file_target(a), file_target(b)), (Some(x), Some(y)) if x == y)
}

/// Refuses (exit 2) when an output names an input or another output. Each path comes with the
/// flag that gave it, for the message. Every file is compared: an input is the files it consists
/// of ([`gyrofree_io::input_paths`]: an ISO-MME test's `.mme` and channel files), an output the
/// files it writes ([`gyrofree_io::output_paths`]: a folder-form test's `Channel/` files).
pub fn refuse_overwriting(
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> Result<(), CliError> {
    let inputs: Vec<(&str, PathBuf)> = inputs
        .iter()
        .flat_map(|&(flag, p)| {
            gyrofree_io::input_paths(p)
                .into_iter()
                .map(move |f| (flag, f))
        })
        .collect();
    let outputs: Vec<(&str, PathBuf)> = outputs
        .iter()
        .flat_map(|&(flag, p)| {
            gyrofree_io::output_paths(p)
                .into_iter()
                .map(move |f| (flag, f))
        })
        .collect();
    for (i, (oflag, out)) in outputs.iter().enumerate() {
        let (oflag, out) = (*oflag, out.as_path());
        if file_target(out).is_none() {
            continue;
        }
        for (iflag, input) in &inputs {
            let (iflag, input) = (*iflag, input.as_path());
            if same(out, input) {
                return Err(CliError::SameFile {
                    output: out.to_owned(),
                    output_flag: oflag.to_owned(),
                    other: input.to_owned(),
                    other_flag: iflag.to_owned(),
                    what: "input",
                });
            }
        }
        for (flag2, out2) in &outputs[i + 1..] {
            let (flag2, out2) = (*flag2, out2.as_path());
            if same(out, out2) {
                return Err(CliError::SameFile {
                    output: out.to_owned(),
                    output_flag: oflag.to_owned(),
                    other: out2.to_owned(),
                    other_flag: flag2.to_owned(),
                    what: "output",
                });
            }
        }
    }
    Ok(())
}
