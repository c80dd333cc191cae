//! Output that never loses a file: every regular file is written to a temporary file in the
//! same folder and renamed over the target only when everything succeeded, so no reader ever
//! sees a half-written file and a failed write leaves the previous file untouched.
//!
//! - `-` is standard output; a character device, block device or FIFO (`/dev/null`,
//!   `/dev/stdout`, a named pipe) is written directly — no temporary beside it, no rename over
//!   it;
//! - a symbolic link is followed: the file it points to is replaced, the link stays;
//! - [`Outputs`] stages several files and renames them together at the end, so a command with
//!   several outputs writes all of them or none;
//! - the temporary files in flight are registered, so a signal handler can remove them
//!   ([`remove_temporaries`]).

use crate::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, PoisonError};

/// Where the bytes of an output go: a buffered writer over standard output, a device or a
/// temporary file.
pub struct Sink(BufWriter<Box<dyn Write + Send>>);

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.0.write_all(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

impl Sink {
    fn new(w: Box<dyn Write + Send>) -> Self {
        Self(BufWriter::with_capacity(1 << 20, w))
    }
}

/// Temporary files being written, for [`remove_temporaries`].
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// A temporary beside `target`, created and registered under one lock, so that a signal
/// handler running [`remove_temporaries`] sees every temporary that exists (none is created
/// between its removal and the exit).
fn registered_temporary(target: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let mut list = TEMPORARIES.lock().unwrap_or_else(PoisonError::into_inner);
    let tmp = temporary_beside(target)?;
    list.push(tmp.path().to_owned());
    Ok(tmp)
}

fn unregister(path: &Path) {
    TEMPORARIES
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .retain(|p| p != path);
}

/// Removes every temporary file an output is being written to, for a SIGINT/SIGTERM handler
/// that then exits: safe to call from any thread at any time, and after it no output can create
/// a temporary any more (the registry stays locked until the process ends, so none is created
/// between the removal and the exit).
pub fn remove_temporaries() {
    let mut list = TEMPORARIES.lock().unwrap_or_else(PoisonError::into_inner);
    for p in list.drain(..) {
        let _ = std::fs::remove_file(p);
    }
    std::mem::forget(list);
}

/// What an output path names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// `-`: standard output.
    Stdout,
    /// A character or block device or a FIFO: written directly.
    Device(PathBuf),
    /// A regular file (existing or not), links resolved: written atomically.
    File(PathBuf),
}

/// Resolves an output path: `-`, a device (directly or through links), or the regular file a
/// chain of links ends at (or the path itself).
///
/// # Errors
/// [`Error::Io`] for a folder, or a path whose links cannot be resolved.
pub fn resolve(path: &Path) -> Result<Target, Error> {
    if path.as_os_str() == "-" {
        return Ok(Target::Stdout);
    }
    let invalid = |what: &str| {
        Error::io(
            path,
            &std::io::Error::new(std::io::ErrorKind::InvalidInput, what.to_owned()),
        )
    };
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(invalid("is a folder, not a file")),
        Ok(m) if m.is_file() => {
            let target = std::fs::canonicalize(path).map_err(|e| Error::io(path, &e))?;
            Ok(Target::File(target))
        }
        Ok(_) => Ok(Target::Device(path.to_owned())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            // A link that points to nothing yet: write the file it names.
            let mut p = path.to_owned();
            for _ in 0..40 {
                match std::fs::read_link(&p) {
                    Ok(next) => {
                        p = match p.parent() {
                            Some(dir) if next.is_relative() => dir.join(next),
                            _ => next,
                        };
                    }
                    Err(_) => return Ok(Target::File(p)),
                }
            }
            Err(invalid("too many levels of symbolic links"))
        }
        Err(e) => Err(Error::io(path, &e)),
    }
}

/// A temporary file written and waiting for its rename.
struct Staged {
    tmp: tempfile::TempPath,
    target: PathBuf,
    named: PathBuf,
}

/// Outputs written together: each regular file is staged in a temporary file beside its target,
/// and [`Outputs::commit`] renames them all at the end. Dropping an `Outputs` that was not
/// committed (an error anywhere) removes the temporaries and leaves every previous file as it was.
/// Standard output and devices cannot be staged: they are written when staged.
#[derive(Default)]
pub struct Outputs {
    staged: Vec<Staged>,
}

impl Outputs {
    /// No outputs yet.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one output with `write` (into its temporary file, or directly for standard output
    /// and devices).
    ///
    /// # Errors
    /// [`Error::Io`] naming `path`, or the error of `write`.
    pub fn stage(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut Sink) -> std::io::Result<()>,
    ) -> Result<(), Error> {
        let io = |e: &std::io::Error| Error::io(path, e);
        match resolve(path)? {
            Target::Stdout => {
                let mut sink = Sink::new(Box::new(std::io::stdout()));
                write(&mut sink).map_err(|e| io(&e))?;
                sink.flush().map_err(|e| io(&e))
            }
            Target::Device(p) => {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .map_err(|e| io(&e))?;
                let mut sink = Sink::new(Box::new(f));
                write(&mut sink).map_err(|e| io(&e))?;
                sink.flush().map_err(|e| io(&e))
            }
            Target::File(target) => {
                let tmp = registered_temporary(&target).map_err(|e| {
                    // The operating system's error, without tempfile's name of the temporary.
                    let e = e
                        .raw_os_error()
                        .map_or(e, std::io::Error::from_raw_os_error);
                    io(&e)
                })?;
                let path_of_tmp = tmp.path().to_owned();
                let result = (|| {
                    let file: File = tmp.as_file().try_clone()?;
                    let mut sink = Sink::new(Box::new(file));
                    write(&mut sink)?;
                    sink.flush()
                })();
                let tmp = tmp.into_temp_path();
                if let Err(e) = result {
                    drop(tmp); // removes the temporary file
                    unregister(&path_of_tmp);
                    return Err(io(&e));
                }
                self.staged.push(Staged {
                    tmp,
                    target,
                    named: path.to_owned(),
                });
                Ok(())
            }
        }
    }

    /// Renames every staged temporary file over its target.
    ///
    /// # Errors
    /// [`Error::Io`] naming the output whose rename failed (the ones not yet renamed are removed).
    pub fn commit(mut self) -> Result<(), Error> {
        for s in std::mem::take(&mut self.staged) {
            let tmp_path = s.tmp.to_path_buf();
            let done = s.tmp.persist(&s.target);
            unregister(&tmp_path);
            done.map_err(|e| Error::io(&s.named, &e.error))?;
        }
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for s in self.staged.drain(..) {
            let p = s.tmp.to_path_buf();
            drop(s.tmp);
            unregister(&p);
        }
    }
}

/// A new temporary file beside `target` (same folder, so the rename is atomic), created as
/// `File::create` would: mode 0o666 less the umask (tempfile's default is 0o600).
fn temporary_beside(target: &Path) -> std::io::Result<tempfile::NamedTempFile> {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let dir = target
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let prefix = format!(".{name}.");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    builder.tempfile_in(dir)
}

/// Writes one output (see [`Outputs`]): atomically for a regular file, directly for standard
/// output (`-`) and devices.
///
/// # Errors
/// [`Error::Io`] naming `path`, or the error of `write`.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut Sink) -> std::io::Result<()>,
) -> Result<(), Error> {
    let mut out = Outputs::new();
    out.stage(path, write)?;
    out.commit()
}

/// Writes text (a JSON document, say) as [`write_atomic`] does.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write_text(path: &Path, text: &str) -> Result<(), Error> {
    write_atomic(path, |w| w.write_all(text.as_bytes()))
}

/// Stages text in `outputs`.
///
/// # Errors
/// As [`Outputs::stage`].
pub fn stage_text(outputs: &mut Outputs, path: &Path, text: &str) -> Result<(), Error> {
    outputs.stage(path, |w| w.write_all(text.as_bytes()))
}
