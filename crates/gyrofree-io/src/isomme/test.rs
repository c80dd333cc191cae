//! An ISO-MME test opened as a folder, a `.mme` file or a `.zip`: its keys, its channel list, and
//! its channels read one at a time.

use super::channel::ChannelSource;
use super::{
    Entry, Error, MAX_KEYS_FILE, Path, PathBuf, check_header_lines, decode, find, format_err,
    lower, mme_err, mme_files, parse_keys, quote, read_capped, read_keys_text,
};

/// A channel as the `.chn` file lists it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelEntry {
    /// Its number (`001` → 1).
    pub number: usize,
    /// The 16-character channel code.
    pub code: String,
    /// The text after ` / `, if any.
    pub text: String,
}

/// One channel read in full.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelFile {
    /// The channel code (from the channel file's header, else the `.chn`).
    pub code: String,
    /// The header's `Key :Value` lines.
    pub header: Vec<Entry>,
    /// Unit text as written.
    pub unit: String,
    /// Time of the first sample, s.
    pub t0: f64,
    /// Sampling interval, s.
    pub dt: f64,
    /// The values as written, in the channel's unit (NaN for NOVALUE).
    pub values: Vec<f64>,
    /// The line of the first NOVALUE, if any.
    pub missing: Option<usize>,
    /// The file, for messages.
    pub file: PathBuf,
    /// The line of the first value.
    pub first_line: usize,
    /// The channel code of the times when they are explicit (`Reference channel`).
    pub reference: Option<String>,
}

enum Store {
    Dir(PathBuf),
    Zip {
        archive: Box<zip::ZipArchive<std::fs::File>>,
        path: PathBuf,
        /// Entry names in the channel folder.
        names: Vec<String>,
        dir: String,
    },
}

/// An opened ISO-MME test: its `.mme` keys and its channel list; channels are read on demand.
pub struct Test {
    /// The test's name (the `.mme` file's stem).
    pub name: String,
    /// The path given.
    pub source: PathBuf,
    /// The `.mme` file's `Key :Value` lines.
    pub keys: Vec<Entry>,
    /// The channels of the `.chn` file.
    pub channels: Vec<ChannelEntry>,
    store: Store,
    /// The channel files present (names).
    files: Vec<String>,
    /// The stem of the `.chn` file read: the channel files are `<stem>.001` … (the test's name,
    /// or the one `.chn` of a folder that holds no file of that name).
    channel_stem: String,
}

impl std::fmt::Debug for Test {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Test")
            .field("name", &self.name)
            .field("source", &self.source)
            .field("channels", &self.channels)
            .finish_non_exhaustive()
    }
}

impl Test {
    /// Opens the test at `path`: its `.mme` file, its folder, or a `.zip` of it.
    ///
    /// # Errors
    /// [`Error::Io`] naming the path when no (or more than one) `.mme` file, no channel folder
    /// or no `.chn` file is found, or a file cannot be read; [`Error::Csv`] naming the `.chn`
    /// file and line for a malformed channel list.
    pub fn open(path: &Path) -> Result<Self, Error> {
        let ext = path.extension().map(|e| lower(&e.to_string_lossy()));
        if ext.as_deref() == Some("zip") {
            return Self::open_zip(path);
        }
        let mme = if ext.as_deref() == Some("mme") {
            path.to_owned()
        } else {
            let mut found = mme_files(path).map_err(|e| Error::io(path, &e))?;
            match found.len() {
                1 => found.remove(0),
                0 => {
                    return Err(format_err(
                        path,
                        "no .mme file in this folder: not an ISO-MME test",
                    ));
                }
                _ => {
                    return Err(format_err(
                        path,
                        format!(
                            "{} .mme files in this folder: give one of them",
                            found.len()
                        ),
                    ));
                }
            }
        };
        let file = std::fs::File::open(&mme).map_err(|e| Error::io(&mme, &e))?;
        let keys = parse_keys(&read_keys_text(file, &mme)?, false).0;
        let dir = mme.parent().unwrap_or(Path::new("."));
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let name = mme
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let chan_dir = std::fs::read_dir(dir)
            .map_err(|e| Error::io(dir, &e))?
            .filter_map(Result::ok)
            .map(|e| e.path())
            .find(|p| {
                p.is_dir()
                    && p.file_name()
                        .is_some_and(|n| lower(&n.to_string_lossy()) == "channel")
            })
            .ok_or_else(|| format_err(&mme, "no Channel folder beside the .mme file"))?;
        let mut files: Vec<String> = std::fs::read_dir(&chan_dir)
            .map_err(|e| Error::io(&chan_dir, &e))?
            .filter_map(Result::ok)
            .filter(|e| e.path().is_file())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        let mut test = Self {
            name,
            source: path.to_owned(),
            keys,
            channels: Vec::new(),
            store: Store::Dir(chan_dir),
            files,
            channel_stem: String::new(),
        };
        test.read_chn()?;
        Ok(test)
    }

    fn open_zip(path: &Path) -> Result<Self, Error> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
        let mut archive = zip::ZipArchive::new(file)
            .map_err(|e| format_err(path, format!("not a readable zip archive: {e}")))?;
        let names: Vec<String> = archive
            .file_names()
            .filter_map(Result::ok)
            .map(|n| n.into_owned())
            .collect();
        let mut mmes: Vec<&String> = names
            .iter()
            .filter(|n| lower(n).ends_with(".mme") && !n.ends_with('/'))
            .collect();
        mmes.sort();
        let mme = match mmes.len() {
            1 => mmes[0].clone(),
            0 => {
                return Err(format_err(
                    path,
                    "no .mme file in the archive: not an ISO-MME test",
                ));
            }
            n => return Err(format_err(path, format!("{n} .mme files in the archive"))),
        };
        let prefix = mme
            .rsplit_once('/')
            .map_or(String::new(), |(p, _)| format!("{p}/"));
        let name = mme
            .rsplit('/')
            .next()
            .unwrap_or(&mme)
            .rsplit_once('.')
            .map_or(mme.clone(), |(s, _)| s.to_owned());
        let shown = path.join(&mme);
        let keys = {
            let f = archive
                .by_name(&mme)
                .map_err(|e| format_err(&shown, e.to_string()))?;
            parse_keys(&read_keys_text(f, &shown)?, false).0
        };
        let dir = names
            .iter()
            .filter_map(|n| n.strip_prefix(&prefix))
            .filter_map(|rest| rest.split_once('/').map(|(d, _)| d))
            .find(|d| lower(d) == "channel")
            .map(|d| format!("{prefix}{d}/"))
            .ok_or_else(|| {
                format_err(
                    path,
                    "no Channel folder in the archive beside the .mme file",
                )
            })?;
        let files: Vec<String> = names
            .iter()
            .filter_map(|n| n.strip_prefix(&dir))
            .filter(|rest| !rest.is_empty() && !rest.contains('/'))
            .map(str::to_owned)
            .collect();
        let mut test = Self {
            name,
            source: path.to_owned(),
            keys,
            channels: Vec::new(),
            store: Store::Zip {
                archive: Box::new(archive),
                path: path.to_owned(),
                names,
                dir,
            },
            files,
            channel_stem: String::new(),
        };
        test.read_chn()?;
        Ok(test)
    }

    /// The path shown in messages for the channel-folder file `name`.
    fn shown(&self, name: &str) -> PathBuf {
        match &self.store {
            Store::Dir(d) => d.join(name),
            Store::Zip { path, dir, .. } => path.join(dir).join(name),
        }
    }

    /// The bytes of the channel-folder file `name`, at most `cap`.
    fn read_file(&mut self, name: &str, cap: u64) -> Result<Vec<u8>, Error> {
        let shown = self.shown(name);
        match &mut self.store {
            Store::Dir(d) => {
                let p = d.join(name);
                let f = std::fs::File::open(&p).map_err(|e| Error::io(&p, &e))?;
                read_capped(f, &p, cap)
            }
            Store::Zip {
                archive,
                dir,
                names,
                ..
            } => {
                let full = format!("{dir}{name}");
                if !names.contains(&full) {
                    return Err(format_err(&shown, "missing from the archive"));
                }
                let f = archive
                    .by_name(&full)
                    .map_err(|e| format_err(&shown, e.to_string()))?;
                read_capped(f, &shown, cap)
            }
        }
    }

    fn read_chn(&mut self) -> Result<(), Error> {
        // The test's own `NAME.chn` (the name as it is, else the one `.chn` that differs from it
        // in case only); never another name: a `Channel/` folder that holds only another test's
        // `OTHER.chn` is that test's, not this one's.
        let stem = lower(&self.name);
        let chns: Vec<&String> = self
            .files
            .iter()
            .filter(|f| lower(f).ends_with(".chn"))
            .collect();
        let folded: Vec<&String> = chns
            .iter()
            .copied()
            .filter(|f| lower(f) == format!("{stem}.chn"))
            .collect();
        let own: Option<&String> = chns
            .iter()
            .copied()
            .find(|f| f.rsplit_once('.').is_some_and(|(s, _)| s == self.name))
            .or((folded.len() == 1).then(|| folded[0]));
        let chn = match own {
            Some(f) => f.clone(),
            None if chns.is_empty() => {
                return Err(format_err(
                    &self.shown(""),
                    "no .chn file in the Channel folder",
                ));
            }
            None => {
                let list: Vec<&str> = chns.iter().map(|f| f.as_str()).collect();
                return Err(format_err(
                    &self.shown(""),
                    format!(
                        "no {}.chn in the Channel folder (it has {}): the test's channel list is missing",
                        self.name,
                        list.join(", ")
                    ),
                ));
            }
        };
        chn.rsplit_once('.')
            .map_or(chn.as_str(), |(s, _)| s)
            .clone_into(&mut self.channel_stem);
        let shown = self.shown(&chn);
        let bytes = self.read_file(&chn, MAX_KEYS_FILE)?;
        check_header_lines(&bytes, &shown)?;
        let text = decode(&bytes);
        let (entries, _) = parse_keys(&text, false);
        let mut channels = Vec::new();
        for e in &entries {
            let k = lower(&e.key);
            if let Some(num) = k.strip_prefix("name of channel") {
                let number: usize = num.trim().parse().map_err(|_| {
                    mme_err(
                        &shown,
                        e.line,
                        None,
                        format!("cannot read the channel number in {}", quote(&e.key)),
                    )
                })?;
                let (code, text) = e
                    .value
                    .split_once('/')
                    .map_or((e.value.trim(), ""), |(c, t)| (c.trim(), t.trim()));
                channels.push(ChannelEntry {
                    number,
                    code: code.to_owned(),
                    text: text.to_owned(),
                });
            }
        }
        if let Some(n) = find(&entries, "Number of channels") {
            let want: usize = n.value.parse().map_err(|_| {
                mme_err(
                    &shown,
                    n.line,
                    None,
                    format!("Number of channels: cannot read {}", quote(&n.value)),
                )
            })?;
            if want != channels.len() {
                return Err(mme_err(
                    &shown,
                    n.line,
                    None,
                    format!(
                        "Number of channels is {want}, but {} channels are named",
                        channels.len()
                    ),
                ));
            }
        }
        self.channels = channels;
        Ok(())
    }

    /// The file name of channel number `number` (`TEST.003`, the `.chn` file's stem), found
    /// ignoring case.
    fn channel_file(&self, number: usize) -> Option<String> {
        // Only the `.chn` file's own channel files, never another test's `OTHER.00N`: the name
        // as it is, else the one file that differs from it in case only.
        let want = format!("{}.{number:03}", self.channel_stem);
        if let Some(f) = self.files.iter().find(|f| **f == want) {
            return Some(f.clone());
        }
        let folded: Vec<&String> = self
            .files
            .iter()
            .filter(|f| lower(f) == lower(&want))
            .collect();
        (folded.len() == 1).then(|| folded[0].clone())
    }

    /// Reads channel `index` of [`Test::channels`] whole, parsing it as it is read.
    ///
    /// # Errors
    /// [`Error::Io`] for a missing or unreadable file or one past [`MAX_CHANNEL_FILE`](super::MAX_CHANNEL_FILE);
    /// [`Error::Csv`] naming the channel file and line for a value that is not a number, a
    /// missing or malformed header key (`Time of first sample`, `Sampling interval`, `Number of
    /// samples`), a sample count that differs from the header's, a line past
    /// [`MAX_HEADER_LINE`](super::MAX_HEADER_LINE) or more than [`MAX_CHANNEL_SAMPLES`](super::MAX_CHANNEL_SAMPLES) values.
    pub fn read_channel(&mut self, index: usize) -> Result<ChannelFile, Error> {
        let (file, code, source) = self.channel_source(index)?;
        source.parse(file, &code)
    }

    /// The file (as shown in messages), the `.chn` code and where channel `index` is.
    pub(super) fn channel_source(
        &self,
        index: usize,
    ) -> Result<(PathBuf, String, ChannelSource), Error> {
        let entry = &self.channels[index];
        let name = self.channel_file(entry.number).ok_or_else(|| {
            format_err(
                &self.shown(&format!("{}.{:03}", self.name, entry.number)),
                format!(
                    "channel {:03} ({}) is listed in the .chn file but its file is missing",
                    entry.number, entry.code
                ),
            )
        })?;
        let file = self.shown(&name);
        let source = match &self.store {
            Store::Dir(d) => ChannelSource::File(d.join(&name)),
            Store::Zip {
                path, dir, names, ..
            } => {
                let entry = format!("{dir}{name}");
                if !names.contains(&entry) {
                    return Err(format_err(&file, "missing from the archive"));
                }
                ChannelSource::Zip {
                    archive: path.clone(),
                    entry,
                }
            }
        };
        Ok((file, entry.code.clone(), source))
    }

    /// The index in [`Test::channels`] of the one channel matching `pattern` (a 16-character
    /// code, `?` matching any character; case ignored).
    ///
    /// # Errors
    /// A message saying that no channel, or which several, match.
    pub fn find_channel(&self, pattern: &str) -> Result<usize, String> {
        let matching: Vec<usize> = (0..self.channels.len())
            .filter(|&i| code_matches(pattern, &self.channels[i].code))
            .collect();
        match matching.as_slice() {
            [i] => Ok(*i),
            [] => Err(format!("no channel of the test matches {}", quote(pattern))),
            many => Err(format!(
                "{} channels match {}: {}",
                many.len(),
                quote(pattern),
                many.iter()
                    .map(|&i| self.channels[i].code.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )),
        }
    }
}

/// `true` when `code` matches `pattern` (`?` any character, case ignored, same length).
#[must_use]
pub fn code_matches(pattern: &str, code: &str) -> bool {
    let (p, c): (Vec<char>, Vec<char>) = (pattern.chars().collect(), code.chars().collect());
    p.len() == c.len()
        && p.iter()
            .zip(&c)
            .all(|(a, b)| *a == '?' || a.eq_ignore_ascii_case(b))
}
