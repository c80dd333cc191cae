//! `gyrofree batch`: many records at once, one summary row each; a bad record never stops the
//! others.

use crate::cli::BatchArgs;
use crate::error::CliError;
use gyrofree::metrics::{MeasureOptions, Measures};
use gyrofree::{Options, Pipeline};
use gyrofree_io::refuse_overwriting;
use gyrofree_io::{batch_output, write_kinematics, write_text};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The summary columns, in order (FORMATS.md).
pub const COLUMNS: [&str; 21] = [
    "file",
    "samples",
    "rate_hz",
    "duration_s",
    "pla_g",
    "pla_t",
    "prv",
    "prv_t",
    "pra",
    "pra_t",
    "hic15",
    "hic15_t1",
    "hic15_t2",
    "hic36",
    "bric",
    "damage",
    "quality_max",
    "sign_margin",
    "warnings",
    "suspect",
    "error",
];

/// The measures' standard deviations of `--uncertainty`, after `damage` (FORMATS.md).
pub const SD_COLUMNS: [&str; 7] = [
    "pla_g_sd",
    "prv_sd",
    "pra_sd",
    "hic15_sd",
    "hic36_sd",
    "bric_sd",
    "damage_sd",
];

/// `--jobs` is capped at this many workers per core (and at the number of records).
const JOBS_PER_CORE: usize = 4;

/// One record's row: numbers (or none), the warnings and the error.
#[derive(Debug, Default)]
struct Row {
    file: String,
    numbers: [Option<f64>; 16],
    /// The measures' standard deviations (`--uncertainty`), in [`SD_COLUMNS`]' order.
    sd: [Option<f64>; 7],
    sign_margin: Option<f64>,
    warnings: Vec<String>,
    /// The sensor or channel that does not fit the others (FORMATS.md `suspect`).
    suspect: Option<String>,
    error: Option<String>,
}

/// The inputs: files as given; a folder that is an ISO-MME test (one `.mme` in it) as one record;
/// other folders expanded to their `*.csv` files, ISO-MME `.mme`/`.zip` files and test
/// sub-folders, sorted by name.
fn expand(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for p in inputs {
        if p.is_dir() && gyrofree_io::isomme::mme_path(p).is_none() {
            let ext_is =
                |f: &Path, e: &str| f.extension().is_some_and(|x| x.eq_ignore_ascii_case(e));
            let mut files: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| gyrofree_io::Error::io(p, &e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    ext_is(f, "csv")
                        || (f.is_dir() && gyrofree_io::isomme::mme_path(f).is_some())
                        || (!f.is_dir() && (ext_is(f, "mme") || ext_is(f, "zip")))
                })
                .collect();
            files.sort();
            out.extend(files);
        } else {
            out.push(p.clone());
        }
    }
    Ok(out)
}

fn process(
    pipeline: &mut Pipeline,
    array: &gyrofree::array::ArrayGeometry,
    path: &Path,
    a: &BatchArgs,
    kin_out: Option<&Path>,
) -> Row {
    let mut row = Row {
        file: path.display().to_string(),
        ..Row::default()
    };
    let result = (|| -> Result<(), CliError> {
        // A FIFO, socket or device would block the worker or never end: not read.
        let regular = std::fs::metadata(path).map(|m| m.is_file() || m.is_dir());
        if matches!(regular, Ok(false)) {
            return Err(CliError::Usage(format!(
                "{}: not a regular file (a FIFO, socket or device): skipped, not read",
                path.display()
            )));
        }
        let mut readings = gyrofree_io::open_record(path, array)?.readings;
        super::declare_input_cfc(&mut readings, a.run.input_cfc);
        let (rec, warnings) =
            pipeline.run_filtered(readings, a.run.cfc, a.run.output_cfc, a.run.padding)?;
        row.warnings
            .extend(warnings.iter().map(ToString::to_string));
        row.warnings
            .extend(rec.diagnostics.warnings.iter().cloned());
        row.suspect.clone_from(&rec.diagnostics.suspect);
        let m: Measures = match &rec.posterior {
            Some(posterior) => {
                let (m, sd) = gyrofree::measures_with_uncertainty(
                    &rec.kinematics,
                    posterior,
                    &array.anatomical_from_body(),
                    &MeasureOptions::default(),
                    gyrofree::DEFAULT_DRAWS,
                )?;
                row.sd = [
                    sd.pla_g, sd.prv, sd.pra, sd.hic15, sd.hic36, sd.bric, sd.damage,
                ];
                m
            }
            None => gyrofree::kinematics_measures(
                &rec.kinematics,
                &array.anatomical_from_body(),
                &MeasureOptions::default(),
            )?,
        };
        let kin = rec.kinematics;
        let n = kin.len();
        let (t0, t1) = (kin.t[0], kin.t[n - 1]);
        // Every sample examined: the record's figure is the quality column's largest value.
        let quality_max = Some(rec.diagnostics.consistency / gyrofree::FIGURE_LIMIT);
        row.numbers = [
            Some(n as f64),
            Some((n - 1) as f64 / (t1 - t0)),
            Some(t1 - t0),
            m.pla_g,
            m.pla_time,
            m.prv,
            m.prv_time,
            m.pra,
            m.pra_time,
            m.hic15,
            m.hic15_t1,
            m.hic15_t2,
            m.hic36,
            m.bric,
            m.damage,
            quality_max,
        ];
        row.sign_margin = rec.sign_margin;
        if let Some(dir) = kin_out {
            write_kinematics(&batch_output(dir, path), &kin)?;
        }
        Ok(())
    })();
    if let Err(e) = result {
        row.error = Some(e.to_string());
    }
    row
}

impl Row {
    /// The row's numbers under their column names (between `file` and `warnings`), the
    /// standard deviations after `damage` when `sd`.
    fn named(&self, sd: bool) -> Vec<(&'static str, Option<f64>)> {
        let mut out: Vec<(&'static str, Option<f64>)> = COLUMNS[1..16]
            .iter()
            .copied()
            .zip(self.numbers[..15].iter().copied())
            .collect();
        if sd {
            out.extend(SD_COLUMNS.iter().copied().zip(self.sd));
        }
        out.push((COLUMNS[16], self.numbers[15]));
        out.push((COLUMNS[17], self.sign_margin));
        out
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn number(x: Option<f64>) -> String {
    x.filter(|v| v.is_finite()).map_or_else(String::new, |v| {
        let mut s = String::new();
        gyrofree_io::push_f64(&mut s, v);
        s
    })
}

pub fn run(a: &BatchArgs) -> super::Result {
    let files = expand(&a.inputs)?;
    let mut inputs: Vec<(&str, &Path)> = a.array.iter().map(|p| ("--array", p.as_path())).collect();
    inputs.extend(files.iter().map(|f| ("INPUT", f.as_path())));
    let mut outputs = vec![("--out", a.out.as_path())];
    let kin_paths: Vec<PathBuf> = match &a.kinematics_dir {
        Some(dir) => files.iter().map(|f| batch_output(dir, f)).collect(),
        None => Vec::new(),
    };
    // Two inputs whose kinematics files get one name (`r.csv` and `r.zip`, or `a/r.csv` and
    // `b/r.csv`; compared without case, as a case-folding file system would): refused before
    // anything is written.
    let mut seen = std::collections::HashMap::new();
    for (f, p) in files.iter().zip(&kin_paths) {
        let key = p.to_string_lossy().to_lowercase();
        if let Some(first) = seen.insert(key, f) {
            return Err(CliError::Usage(format!(
                "--kinematics-dir: {} and {} would both write {}; nothing was written",
                first.display(),
                f.display(),
                p.display()
            )));
        }
    }
    outputs.extend(kin_paths.iter().map(|p| ("--kinematics-dir", p.as_path())));
    refuse_overwriting(&inputs, &outputs)?;
    if let Some(dir) = &a.kinematics_dir {
        std::fs::create_dir_all(dir).map_err(|e| gyrofree_io::Error::io(dir, &e))?;
    }
    let ext = a
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "csv" && ext != "json" {
        return Err(CliError::Usage(format!(
            "{}: the summary must end in .csv or .json",
            a.out.display()
        )));
    }
    // Without --array, the first record's ISO codes make the array of all of them.
    let first = files.first().map_or(Path::new(""), PathBuf::as_path);
    let (array, array_path, _) = super::resolve_array(a.array.as_deref(), first, &a.exclude.names)?;
    // The summary's `quality_max` is the largest per-sample quality: every sample is examined,
    // and the record's figure is that largest value, without each sample's own.
    let options = Options {
        examine_every_sample: true,
        ..Options::asked(a.run.method, None, false, a.uncertainty)
    };
    // The array is factored once; each worker clones the factored pipeline.
    let pipeline = Pipeline::new(&array, options).map_err(|e| e.in_file(Some(&array_path)))?;
    // Each worker is CPU-bound and starts up to two reader threads of its own: more workers than
    // JOBS_PER_CORE × cores, or than records, only add threads (and, under a process limit,
    // threads that cannot start).
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    let jobs = a
        .jobs
        .map_or(cores, |j| j as usize)
        .min(JOBS_PER_CORE * cores)
        .min(files.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Usage(format!("--jobs {jobs}: {e}")))?;
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(files.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} records ({eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let kin_dir = a.kinematics_dir.as_deref();
    let rows: Vec<Row> = pool.install(|| {
        files
            .par_iter()
            .map_init(
                || pipeline.clone(),
                |p, f| {
                    let row = process(p, &array, f, a, kin_dir);
                    if let Some(b) = &bar {
                        b.inc(1);
                    }
                    row
                },
            )
            .collect()
    });
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let failed = rows.iter().filter(|r| r.error.is_some()).count();
    let text = if ext == "json" {
        summary_json(&rows, a.uncertainty)
    } else {
        summary_csv(&rows, a.uncertainty)
    };
    write_text(&a.out, &text)?;
    if failed > 0 {
        // The first three failed files by name, and how many more.
        let bad: Vec<&str> = rows
            .iter()
            .filter(|r| r.error.is_some())
            .map(|r| r.file.as_str())
            .collect();
        let mut named = bad[..bad.len().min(3)].join(", ");
        if bad.len() > 3 {
            named.push_str(&format!(" and {} more", bad.len() - 3));
        }
        return Err(CliError::Usage(format!(
            "{failed} of {} records failed ({named}); their rows in {} carry the errors",
            rows.len(),
            a.out.display()
        )));
    }
    Ok(())
}

/// The summary as JSON: one object per record, in input order.
fn summary_json(rows: &[Row], uncertainty: bool) -> String {
    let list: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let mut o = serde_json::Map::new();
            o.insert("file".into(), r.file.clone().into());
            for (k, v) in r.named(uncertainty) {
                let value = v
                    .filter(|x| x.is_finite())
                    .map_or(serde_json::Value::Null, |x| {
                        if k == "samples" {
                            (x as u64).into()
                        } else {
                            x.into()
                        }
                    });
                o.insert(k.into(), value);
            }
            o.insert("warnings".into(), r.warnings.join("; ").into());
            o.insert(
                "suspect".into(),
                r.suspect.clone().unwrap_or_default().into(),
            );
            o.insert(
                "error".into(),
                r.error.clone().map_or(serde_json::Value::Null, Into::into),
            );
            serde_json::Value::Object(o)
        })
        .collect();
    serde_json::to_string_pretty(&list).unwrap_or_else(|e| unreachable!("{e}")) + "\n"
}

/// The summary as CSV: a header, then one row per record, in input order.
fn summary_csv(rows: &[Row], uncertainty: bool) -> String {
    let names: Vec<&str> = Row::default()
        .named(uncertainty)
        .into_iter()
        .map(|(k, _)| k)
        .collect();
    let mut s = format!("file,{},warnings,suspect,error\n", names.join(","));
    for r in rows {
        s.push_str(&csv_field(&r.file));
        for (k, v) in r.named(uncertainty) {
            s.push(',');
            if k == "samples" {
                s.push_str(&v.map_or_else(String::new, |x| format!("{}", x as u64)));
            } else {
                s.push_str(&number(v));
            }
        }
        s.push(',');
        s.push_str(&csv_field(&r.warnings.join("; ")));
        s.push(',');
        s.push_str(&csv_field(r.suspect.as_deref().unwrap_or("")));
        s.push(',');
        s.push_str(&csv_field(r.error.as_deref().unwrap_or("")));
        s.push('\n');
    }
    s
}
