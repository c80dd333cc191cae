//! Every record format behind one entry each way, so that no caller dispatches on a path:
//!
//! - [`open_record`] opens any data input (a data CSV, an ISO-MME test as its `.mme` file, its
//!   folder or a `.zip`) once, and keeps of it what an output test takes ([`Origin`]);
//! - [`write_output`] writes kinematics to any target (`-` or a device, a CSV, `NAME.mme` with
//!   its `Channel/` folder, `NAME.zip`);
//! - [`output_paths`] and [`input_paths`] list every file an output will write and an input
//!   consists of, for the commands' guard against overwriting;
//! - [`batch_output`] names the kinematics file of each record of a batch, for the guard and
//!   the writer alike.

use crate::isomme::{self, Meta};
use crate::{Error, write_kinematics};
use gyrofree_array::ArrayGeometry;
use gyrofree_record::{Kinematics, Readings};
use std::path::{Path, PathBuf};

/// Where a record came from, as far as an output needs to know.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Origin {
    /// A data CSV (or a record made in memory).
    #[default]
    Csv,
    /// An ISO-MME test: its `.mme` keys and the object, position and dummy of its codes.
    Test(Meta),
}

impl Origin {
    /// The metadata an output test takes (the defaults for a CSV input).
    #[must_use]
    pub fn meta(&self) -> Meta {
        match self {
            Self::Csv => Meta::default(),
            Self::Test(m) => m.clone(),
        }
    }
}

/// A record read from any input form.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenedRecord {
    /// The readings in SI, raw (the geometry's gains and offsets are the pipeline's to apply).
    pub readings: Readings,
    /// Where they came from.
    pub origin: Origin,
}

/// Opens any data input read by `geometry`: an ISO-MME test (`.mme`, folder, `.zip`, opened
/// once), a DTS SLICEWare CSV export (its first line starts with `Headers`), else a data CSV.
///
/// # Errors
/// As [`crate::data::read_data`], [`crate::dts::read_dts`] and [`isomme::read_data`].
pub fn open_record(path: &Path, geometry: &ArrayGeometry) -> Result<OpenedRecord, Error> {
    if isomme::is_test(path) {
        let (readings, meta) = isomme::read_test(path, geometry)?;
        return Ok(OpenedRecord {
            readings,
            origin: Origin::Test(meta),
        });
    }
    let readings = if crate::dts::is_dts(path) {
        crate::dts::read_dts(path, geometry)?
    } else {
        crate::data::read_data(path, geometry)?
    };
    Ok(OpenedRecord {
        readings,
        origin: Origin::Csv,
    })
}

/// The readings of any data input ([`open_record`] without the origin): what `--data` of
/// `reconstruct`, `field` and `batch` read.
///
/// # Errors
/// As [`open_record`].
pub fn read_data(path: &Path, geometry: &ArrayGeometry) -> Result<Readings, Error> {
    open_record(path, geometry).map(|r| r.readings)
}

/// Writes `kin` to `path` in the form its name asks for: an ISO-MME test for `NAME.mme`
/// (folder form) or `NAME.zip`, taking `origin`'s metadata and the filter class `cfc`, else a
/// kinematics CSV (`-` is standard output). All files or none.
///
/// # Errors
/// As [`write_kinematics`] and [`isomme::write_test`].
pub fn write_output(
    path: &Path,
    kin: &Kinematics,
    origin: &Origin,
    cfc: Option<u32>,
) -> Result<(), Error> {
    if isomme::is_output(path) {
        isomme::write_test(path, kin, &origin.meta(), cfc)
    } else {
        write_kinematics(path, kin)
    }
}

/// Every file an output at `path` writes: the path itself, and for the folder form of an
/// ISO-MME test also `Channel/NAME.chn` and `Channel/NAME.001` … `.012` beside it.
#[must_use]
pub fn output_paths(path: &Path) -> Vec<PathBuf> {
    let mut files = vec![path.to_owned()];
    let folder_form = isomme::is_output(path)
        && path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mme"));
    if let (true, Some(stem)) = (folder_form, path.file_stem()) {
        let dir = path.parent().unwrap_or(Path::new(""));
        files.extend(
            isomme::channel_file_names(&stem.to_string_lossy())
                .iter()
                .map(|n| dir.join(n)),
        );
    }
    files
}

/// Every file an input at `path` consists of: the path itself, and for an ISO-MME test given
/// as a folder or its `.mme` file also the `.mme` file and every file of its `Channel/` folder.
#[must_use]
pub fn input_paths(path: &Path) -> Vec<PathBuf> {
    let mut files = vec![path.to_owned()];
    let test_form = path.is_dir()
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mme"));
    let Some(mme) = test_form.then(|| isomme::mme_path(path)).flatten() else {
        return files;
    };
    let chan = mme.parent().unwrap_or(Path::new("")).join("Channel");
    if mme != path {
        files.push(mme);
    }
    if let Ok(entries) = std::fs::read_dir(&chan) {
        let mut channel: Vec<PathBuf> = entries
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        channel.sort();
        files.extend(channel);
    }
    files
}

/// The kinematics file of a batch record `input` in folder `dir`: `dir/<input's name with its
/// extension replaced by .csv>` (`r.csv` → `r.csv`, `T.zip`, `T.mme` or the test folder `T` →
/// `T.csv`). Two inputs that get one name are refused by the batch before anything is written.
#[must_use]
pub fn batch_output(dir: &Path, input: &Path) -> PathBuf {
    let stem = input
        .file_stem()
        .filter(|s| !s.is_empty())
        .map_or_else(|| "record".into(), ToOwned::to_owned);
    let mut name = stem;
    name.push(".csv");
    dir.join(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_names_differ_by_stem_only() {
        let k = Path::new("K");
        assert_eq!(batch_output(k, Path::new("m/r.csv")), k.join("r.csv"));
        assert_eq!(batch_output(k, Path::new("m/r.zip")), k.join("r.csv"));
        assert_eq!(batch_output(k, Path::new("m/T")), k.join("T.csv"));
        assert_eq!(batch_output(k, Path::new("m/T.MME")), k.join("T.csv"));
    }

    #[test]
    fn folder_form_output_lists_its_channel_files() {
        let files = output_paths(Path::new("out/H.MME"));
        assert_eq!(files[0], Path::new("out/H.MME"));
        assert_eq!(files[1], Path::new("out/Channel/H.chn"));
        assert_eq!(files.len(), 2 + isomme::OUTPUT_CHANNELS);
        assert_eq!(files.last().unwrap(), Path::new("out/Channel/H.012"));
        assert_eq!(
            output_paths(Path::new("k.zip")),
            vec![PathBuf::from("k.zip")]
        );
        assert_eq!(
            output_paths(Path::new("k.csv")),
            vec![PathBuf::from("k.csv")]
        );
    }
}
