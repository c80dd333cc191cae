//! The command line's flags (clap). Nothing here knows about files or errors beyond parsing.

use clap::builder::TypedValueParser as _;
use clap::{Args, Parser, Subcommand, ValueEnum};
use gyrofree::Method;
use gyrofree::metrics::choice::Choice;
use gyrofree::metrics::filter::{Cfc, Padding};
use gyrofree::metrics::{BricConstants, DamageConvention};
use gyrofree::so3::Vec3;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "gyrofree",
    version,
    about = "Rigid-body motion from accelerometer arrays: angular velocity, angular acceleration, orientation and the acceleration field, without a gyroscope (or with one, carried through its saturation)."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Simulate the built-in helmet impact with the built-in mouthguard array (realistic sensor
    /// errors), reconstruct it with each method and print a table of peaks and errors.
    Demo(DemoArgs),
    /// Simulate a scenario and write the array's readings (and optionally the ground truth).
    Simulate(SimulateArgs),
    /// Reconstruct ω, α, orientation and the specific force at the reference point from readings.
    Reconstruct(ReconstructArgs),
    /// Compare a kinematics file with a truth file: peak errors as JSON.
    Compare(CompareArgs),
    /// A record's health sensor by sensor: each channel's noise and quantisation step, where it
    /// sat on a rail, the record's consistency with every sensor and with each left out, the
    /// fault of the sensor that does not fit the others (kind, size ± sd) and the verdict.
    Check(CheckArgs),
    /// Head-impact measures of a kinematics file (or any CSV with t and some of ω, α, the
    /// specific force): PLA, PRV, PRA, HIC15/36, 3 ms clip, BrIC, DAMAGE.
    Metrics(MetricsArgs),
    /// Many records at once: one summary row per record (measures, quality, errors), records on
    /// all cores, the array factored once.
    Batch(BatchArgs),
    /// Calibrate an array from its own records: gains, offsets and sensor turns from rest poses,
    /// sensor positions from records with rotation; writes the calibrated array file.
    Calibrate(CalibrateArgs),
    /// One self-contained HTML page with the measures and plots of a kinematics file (and, with
    /// a truth or other records, their overlays and errors).
    Report(ReportArgs),
    /// Filter the columns of any CSV with a t column by an SAE J211 channel frequency class (zero
    /// phase), keeping the header and the rows.
    Filter(FilterArgs),
    /// Peak acceleration (and its time) at every node of a point set or mesh: CSV x,y,z, OBJ, STL,
    /// legacy VTK in; VTK (with the input geometry) or CSV out.
    Field(FieldArgs),
    /// Kinematics into the inputs of brain models: an LS-DYNA keyword deck (curves and prescribed
    /// motion of a rigid part), an Abaqus input (amplitudes and boundary conditions of a
    /// reference node), or a MAT-file with the struct array `impact` of the deep-learning head
    /// models.
    Export(ExportArgs),
    /// Where to put the sensors: places triads or single-axis accelerometers on a device's
    /// surface for the least information limit of ω over the motions; writes the array file.
    Design(DesignArgs),
}

/// A library [`Choice`] as a flag's value: its names are the possible values (with their
/// help), parsed by the library's own parser — the one the Python package uses.
fn choice<T: Choice + Send + Sync>() -> impl clap::builder::TypedValueParser<Value = T> {
    clap::builder::PossibleValuesParser::new(
        T::ALL
            .iter()
            .map(|c| clap::builder::PossibleValue::new(c.name()).help(c.help())),
    )
    .map(|name| T::from_name(&name).unwrap_or_default())
}

/// Length unit of a points file (`--unit`).
#[derive(Clone, Copy, ValueEnum)]
pub enum UnitArg {
    /// Metres.
    M,
    /// Millimetres.
    Mm,
}

impl UnitArg {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Self::M => 1.0,
            Self::Mm => 1e-3,
        }
    }
}

#[derive(Args)]
pub struct FieldArgs {
    /// Array file (JSON); may be left out for a DTS export or an ISO-MME test whose ISO-coded
    /// channels form one triad at one location (the array is then that sensor).
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
    /// Data: a CSV file, a DTS SLICEWare CSV export, or an ISO-MME test.
    #[arg(long, value_name = "in.csv")]
    pub data: PathBuf,
    /// Points in body coordinates: .csv (x,y,z columns), .obj, .stl (ASCII or binary), .vtk
    /// (legacy ASCII POLYDATA or UNSTRUCTURED_GRID).
    #[arg(long, value_name = "P")]
    pub points: PathBuf,
    /// Output: .vtk (legacy VTK, input geometry with point data peak and t_peak) or .csv
    /// (x,y,z,peak,t_peak).
    #[arg(long, value_name = "F")]
    pub out: PathBuf,
    /// Length unit of the points file.
    #[arg(long, value_enum, default_value_t = UnitArg::M)]
    pub unit: UnitArg,
    /// Report the acceleration with gravity removed (needs the body at rest over the first 10 ms)
    /// instead of the specific force.
    #[arg(long)]
    pub gravity_removed: bool,
}

#[derive(Args)]
#[command(group(clap::ArgGroup::new("count").required(true).args(["triads", "single"])))]
pub struct DesignArgs {
    /// The surface sensors can sit on, body frame: .stl, .obj, .vtk (a mesh: on its faces) or
    /// .csv (x,y,z points: at them).
    #[arg(long, value_name = "S")]
    pub surface: PathBuf,
    /// Place N triaxial accelerometers.
    #[arg(long, value_name = "N")]
    pub triads: Option<usize>,
    /// Place N single-axis accelerometers (position and direction each; nine: the 3-2-2-2
    /// structure).
    #[arg(long, value_name = "N")]
    pub single: Option<usize>,
    /// Add a gyroscope triad (noise 0.017 rad/s, bias sd 0.05 rad/s) at the reference point.
    #[arg(long)]
    pub rate_sensor: bool,
    /// Motions to judge the design on: `demo` (the built-in impact, turned to each body axis)
    /// or scenario files (repeatable). Default: demo.
    #[arg(long, value_name = "demo|SCENARIO.json", num_args = 1..)]
    pub motion: Vec<String>,
    /// Accelerometer noise per channel, m/s².
    #[arg(long, value_name = "SIGMA", default_value_t = 0.5)]
    pub noise: f64,
    /// Sample rate, Hz (default: each motion's own).
    #[arg(long, value_name = "HZ")]
    pub rate: Option<f64>,
    /// Length unit of the surface file.
    #[arg(long, value_enum, default_value_t = UnitArg::M)]
    pub unit: UnitArg,
    /// An array to start from and compare with.
    #[arg(long, value_name = "A.json")]
    pub start: Option<PathBuf>,
    /// Least distance between sensors, mm (single-axis sensors sharing a site excepted).
    #[arg(long, value_name = "MM", default_value_t = 5.0)]
    pub min_spacing: f64,
    /// The array file's reference point, in the surface's unit.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub reference_point: Option<Vec3>,
    /// Seed of the candidate sites and the search's starts.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// The array file to write.
    #[arg(long, value_name = "A.json")]
    pub out: PathBuf,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args)]
pub struct MetricsArgs {
    /// Kinematics file, or any CSV with t and some of omega_x..z, alpha_x..z, acc_x..z (or
    /// acc_mag).
    pub kinematics: PathBuf,
    /// BrIC critical values.
    #[arg(long, value_parser = choice::<BricConstants>(), default_value = "mps")]
    pub bric: BricConstants,
    /// BrIC critical values about x, y, z, rad/s (instead of a named set).
    #[arg(long, value_name = "WX,WY,WZ", value_parser = parse_positive3)]
    pub bric_critical: Option<Vec3>,
    /// HIC with the window ends anywhere (the signal linear between samples): the exact
    /// maximum instead of the search over sample points.
    #[arg(long)]
    pub hic_interpolate: bool,
    /// A further HIC window, ms (repeatable): adds hic<MS>, hic<MS>_t1, hic<MS>_t2.
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub hic_window: Vec<u32>,
    /// How α drives DAMAGE: reference (default: the developers' convention, α_z negated) or as-is.
    #[arg(long, value_parser = choice::<DamageConvention>(), default_value = "reference")]
    pub damage_convention: DamageConvention,
    /// DAMAGE evaluation window T0,T1 in seconds (the model starts at rest at T0).
    #[arg(long, value_name = "T0,T1", value_parser = parse_window, allow_hyphen_values = true)]
    pub damage_window: Option<(f64, f64)>,
    /// CFC class ω is filtered with before α is derived from it (only when the file has ω but
    /// not α).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, default_value = "180", allow_hyphen_values = true)]
    pub omega_cfc: Cfc,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Array file whose `anatomical_from_body` rotates the body frame to the SAE J211 head frame
    /// (BrIC, DAMAGE); default: the body frame is the anatomical frame.
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
}

#[derive(Args)]
pub struct CalibrateArgs {
    /// The nominal array file (JSON); its records are read raw (any gains and offsets it has are
    /// ignored and fitted anew). May be left out when the records are DTS exports or ISO-MME
    /// tests whose ISO-coded channels form one triad (with or without three angular-rate
    /// channels) at one location: the first record's codes then make the nominal array.
    #[arg(long, value_name = "NOMINAL.json")]
    pub array: Option<PathBuf>,
    /// Records of the body at rest in different orientations (several after one flag, or the
    /// flag repeated; a record may hold several rest intervals separated by motion).
    #[arg(long = "static", value_name = "REST.csv", num_args = 1..)]
    pub statics: Vec<PathBuf>,
    /// Records with rotation (a tumble, a spin by hand), for the sensor positions (several
    /// after one flag, or the flag repeated).
    #[arg(long = "dynamic", value_name = "MOVING.csv", num_args = 1..)]
    pub dynamics: Vec<PathBuf>,
    /// The calibrated array file (JSON) to write.
    #[arg(long, value_name = "CALIBRATED.json")]
    pub out: PathBuf,
    /// The channels were already filtered with this SAE J211 class before gyrofree read them
    /// (60, 180, 600, 1000): the filter is undone before the reconstruction and ω, α and the
    /// specific force are filtered with it after (over what an ISO-MME test's `Channel
    /// frequency class` says).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub input_cfc: Option<Cfc>,
    /// Print the result as one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub exclude: Exclude,
}

#[derive(Args)]
pub struct BatchArgs {
    /// Array file (JSON); may be left out when the records are DTS exports or ISO-MME tests
    /// whose ISO-coded channels form one triad (with or without three angular-rate channels) at
    /// one location: the first record's codes then make the array of all.
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
    /// Summary: .csv or .json (one row or object per record, in input order).
    #[arg(long, value_name = "SUMMARY.csv|SUMMARY.json")]
    pub out: PathBuf,
    /// Also write each record's kinematics CSV into this folder (named after the input).
    #[arg(long, value_name = "DIR")]
    pub kinematics_dir: Option<PathBuf>,
    /// Records processed at once (default: every core; at most 4 per core and one per record).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1024), allow_hyphen_values = true)]
    pub jobs: Option<u32>,
    #[command(flatten)]
    pub run: RunArgs,
    /// Add each measure's standard deviation (`pla_g_sd`, `prv_sd`, `pra_sd`, `hic15_sd`,
    /// `hic36_sd`, `bric_sd`, `damage_sd`, after `damage`) from draws of the record's
    /// trajectory; the measures are then bias-corrected (a peak of a noisy estimate is biased
    /// upward). Kinematics files get the `_sd` columns.
    #[arg(long)]
    pub uncertainty: bool,
    #[command(flatten)]
    pub exclude: Exclude,
    /// Data files, or folders (every *.csv in them, sorted by name).
    #[arg(required = true, value_name = "INPUT")]
    pub inputs: Vec<PathBuf>,
}

#[derive(Args)]
pub struct ReportArgs {
    /// Kinematics file (CSV).
    pub kinematics: PathBuf,
    /// The ground truth (kinematics CSV at the same times): overlaid, errors against it.
    #[arg(long, value_name = "T.csv", conflicts_with = "compare")]
    pub truth: Option<PathBuf>,
    /// Other kinematics files to overlay and compare with (several after one flag, or the flag
    /// repeated).
    #[arg(long, value_name = "OTHER.csv", num_args = 1..)]
    pub compare: Vec<PathBuf>,
    /// The array the record was reconstructed with: its file, whose `anatomical_from_body`
    /// gives the SAE J211 head frame (BrIC, DAMAGE) — or, for a record reconstructed without
    /// `--array`, the DTS export or ISO-MME test whose ISO codes made the array. The page says
    /// which array it is.
    #[arg(long, value_name = "A.json|DATA")]
    pub array: Option<PathBuf>,
    /// The record KIN.csv was reconstructed from (CSV, DTS export, ISO-MME): the page then shows
    /// `gyrofree check`'s table of it, judged with `--array`'s array file (or, without one, the
    /// array its ISO codes make).
    #[arg(long, value_name = "D.csv|TEST.mme|TEST/|TEST.zip")]
    pub data: Option<PathBuf>,
    /// The channels of `--data` were filtered with this SAE J211 class before gyrofree read
    /// them (as `reconstruct --input-cfc`).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true, requires = "data")]
    pub input_cfc: Option<Cfc>,
    /// Page title (default: the file name).
    #[arg(long, value_name = "T")]
    pub title: Option<String>,
    /// Output HTML file.
    #[arg(long, value_name = "REPORT.html")]
    pub out: PathBuf,
    /// Also write each plot as PNG into this folder.
    #[arg(long, value_name = "DIR")]
    pub png: Option<PathBuf>,
}

/// `--exclude` (reconstruct, batch, check, calibrate): sensors or channels left out.
#[derive(Args)]
pub struct Exclude {
    /// Leave these sensors, or single channels such as s1_y, out (several after one flag, or
    /// comma-separated); refused when the rest no longer determines the motion.
    #[arg(long = "exclude", value_name = "NAME[,NAME]", value_delimiter = ',', num_args = 1..)]
    pub names: Vec<String>,
}

/// A library option parsed by its own `FromStr` (the one the Python package uses).
fn from_str<T: std::str::FromStr<Err = gyrofree_io::OptionError>>(s: &str) -> Result<T, String> {
    s.parse::<T>().map_err(|e| e.message)
}

#[derive(Args)]
pub struct ExportArgs {
    /// Kinematics files as `reconstruct` writes them (several for `--to mat`: one element of
    /// `impact` each, in order).
    #[arg(required = true, value_name = "KIN.csv")]
    pub inputs: Vec<PathBuf>,
    /// The model's format: lsdyna, abaqus or mat.
    #[arg(long, value_name = "lsdyna|abaqus|mat", value_parser = from_str::<gyrofree_io::ExportTarget>)]
    pub to: gyrofree_io::ExportTarget,
    /// Output file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// The model's units (LS-DYNA, Abaqus): m-s-kg, mm-ms-kg (ms, mm, rad/ms), mm-s-t.
    #[arg(long, value_name = "m-s-kg|mm-ms-kg|mm-s-t", default_value = "m-s-kg", value_parser = from_str::<gyrofree_io::Units>)]
    pub units: gyrofree_io::Units,
    /// Array file whose `anatomical_from_body` turns the body frame into the SAE J211 head frame.
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
    /// The model's own axes as signed input axes, e.g. `--axes=-y,x,z` (output x = −input y, …).
    #[arg(long, value_name = "MAP", allow_hyphen_values = true, value_parser = from_str::<gyrofree_io::AxisMap>)]
    pub axes: Option<gyrofree_io::AxisMap>,
    /// Rotations prescribed as velocity (default) or acceleration.
    #[arg(long, value_name = "velocity|acceleration", default_value = "velocity", value_parser = from_str::<gyrofree_io::RotationAs>)]
    pub rotation: gyrofree_io::RotationAs,
    /// Rotations only: needed for a record that does not begin at rest (gravity cannot be found).
    #[arg(long)]
    pub no_translation: bool,
    /// Components along axes fixed in space (the frame at the first sample) instead of axes that
    /// turn with the head: exact for Abaqus nodal boundary conditions; LS-DYNA then gets
    /// `*BOUNDARY_PRESCRIBED_MOTION_RIGID` (global axes) instead of `…_RIGID_LOCAL`.
    #[arg(long)]
    pub fixed_axes: bool,
    /// LS-DYNA: the rigid part driven.
    #[arg(long, value_name = "PID", default_value_t = 1)]
    pub part: u64,
    /// LS-DYNA: the first curve's LCID (the others follow).
    #[arg(long, value_name = "LCID", default_value_t = 1001)]
    pub first_curve: u64,
    /// Abaqus: the node number or node set driven.
    #[arg(long, value_name = "NAME", default_value = "HEAD_REF")]
    pub node: String,
}

#[derive(Args)]
pub struct FilterArgs {
    /// SAE J211 channel frequency class (60, 180, 600, 1000).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub cfc: Cfc,
    /// Input CSV with a t column (uniformly sampled).
    #[arg(long, value_name = "IN.csv")]
    pub data: PathBuf,
    /// Output CSV: the same header and rows, the filtered columns at full precision.
    #[arg(long, value_name = "OUT.csv")]
    pub out: PathBuf,
    /// The columns to filter (default: every column but t).
    #[arg(long, value_name = "a,b", value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// End padding.
    #[arg(long, value_parser = choice::<Padding>(), default_value = "odd")]
    pub padding: Padding,
}

#[derive(Args)]
pub struct DemoArgs {
    /// Also write the files used (scenario, array, data, truth, one kinematics file per method) to
    /// this folder, so every step can be rerun by hand.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
}

#[derive(Args)]
pub struct SimulateArgs {
    /// Scenario file (JSON).
    #[arg(long, value_name = "S.json")]
    pub scenario: PathBuf,
    /// Array file (JSON).
    #[arg(long, value_name = "A.json")]
    pub array: PathBuf,
    /// Output data file (CSV): t, one column per channel in the array's unit, clipped.
    #[arg(long, value_name = "out.csv")]
    pub data: PathBuf,
    /// Also write the ground truth as a kinematics file (CSV).
    #[arg(long, value_name = "truth.csv")]
    pub truth: Option<PathBuf>,
}

/// How a record is reconstructed and filtered: the flags `reconstruct` and `batch` share.
#[derive(Args)]
pub struct RunArgs {
    /// How ω is obtained.
    #[arg(long, value_parser = choice::<Method>(), default_value = "fused")]
    pub method: Method,
    /// The channels were already filtered with this SAE J211 class before gyrofree read them
    /// (60, 180, 600, 1000): the filter is undone before the reconstruction and ω, α and the
    /// specific force are filtered with it after (over what an ISO-MME test's `Channel
    /// frequency class` says).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub input_cfc: Option<Cfc>,
    /// Filter the raw channels with this SAE J211 channel frequency class (60, 180, 600, 1000)
    /// before reconstruction.
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub cfc: Option<Cfc>,
    /// Filter ω, α and the specific force with this class after reconstruction.
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub output_cfc: Option<Cfc>,
    /// End padding for --cfc/--output-cfc.
    #[arg(long, value_parser = choice::<Padding>(), default_value = "odd")]
    pub padding: Padding,
}

#[derive(Args)]
pub struct ReconstructArgs {
    /// Array file (JSON); may be left out when the data are a DTS export or an ISO-MME test
    /// whose ISO-coded channels form one triad (with or without three angular-rate channels)
    /// at one location: the array is then that sensor, on the axes the codes name.
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
    /// Data: a CSV file, a DTS SLICEWare CSV export, or an ISO-MME test (its .mme file, its
    /// folder or a .zip; the array's columns name the channels by their 16-character codes).
    #[arg(long, value_name = "in.csv|TEST.mme|TEST.zip")]
    pub data: PathBuf,
    /// Output kinematics file (CSV), or an ISO-MME test (NAME.mme with a Channel folder beside
    /// it, or NAME.zip) with the head's AV, AA and AC channels at the reference point.
    #[arg(long, value_name = "kin.csv|NAME.mme|NAME.zip")]
    pub out: PathBuf,
    #[command(flatten)]
    pub run: RunArgs,
    /// Body-frame ω at the first sample, rad/s, for --method integrate (default 0, a body at
    /// rest); the initial sign guess for --method sqrt; for fused, the sign of ω when the
    /// record fixes none (a steady spin about the vertical).
    #[arg(long, value_name = "WX,WY,WZ", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub omega0: Option<Vec3>,
    /// Append a `quality` column: per sample, the rigid-consistency figure over its limit
    /// (sym P − S₀ against hat(ω)², and with redundant channels the readings against every
    /// rigid field, over what the record's noise explains); above 1 where the record does not
    /// fit a rigid motion (and a warning is written).
    #[arg(long)]
    pub quality: bool,
    /// Append `omega_*_sd`, `alpha_*_sd`, `acc_*_sd`: one standard deviation of each value per
    /// sample, from the record's own noise and the uncertainty of every fitted constant (after
    /// `quality` when both are asked; CSV outputs only).
    #[arg(long)]
    pub uncertainty: bool,
    #[command(flatten)]
    pub exclude: Exclude,
}

#[derive(Args)]
pub struct CheckArgs {
    /// Array file (JSON); may be left out when the data are a DTS export or an ISO-MME test
    /// whose ISO-coded channels form one triad (with or without three angular-rate channels)
    /// at one location: the array is then that sensor, on the axes the codes name.
    #[arg(long, value_name = "A.json")]
    pub array: Option<PathBuf>,
    /// Data: a CSV file, a DTS SLICEWare CSV export, or an ISO-MME test (its .mme file, its
    /// folder or a .zip).
    #[arg(long, value_name = "D.csv|TEST.mme|TEST/|TEST.zip")]
    pub data: PathBuf,
    /// The channels were already filtered with this SAE J211 class before gyrofree read them
    /// (60, 180, 600, 1000).
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc, allow_hyphen_values = true)]
    pub input_cfc: Option<Cfc>,
    #[command(flatten)]
    pub exclude: Exclude,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Write the array file with the identified orientation, position, gain, polarity or axis
    /// order corrected (refused when nothing is identified).
    #[arg(long, value_name = "FIXED.json")]
    pub fixed_array: Option<PathBuf>,
}

#[derive(Args)]
pub struct CompareArgs {
    /// Estimated kinematics (CSV).
    pub estimate: PathBuf,
    /// True kinematics (CSV), sampled at the same times.
    pub truth: PathBuf,
}

fn parse_cfc(s: &str) -> Result<Cfc, String> {
    let n: u32 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a channel frequency class (60, 180, 600 or 1000)"))?;
    Cfc::from_number(n).map_err(|e| e.to_string())
}

fn parse_positive3(s: &str) -> Result<Vec3, String> {
    let v = parse_vec3(s)?;
    if v.iter().all(|&x| x > 0.0) {
        Ok(v)
    } else {
        Err(format!("{s:?}: each critical value must be positive"))
    }
}

fn parse_window(s: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [a, b] = parts.as_slice() else {
        return Err(format!("expected T0,T1 in seconds, got {s:?}"));
    };
    let num = |p: &str| {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{p:?} is not a finite number"))
    };
    let (t0, t1) = (num(a)?, num(b)?);
    if t1 <= t0 {
        return Err(format!(
            "the window end {t1} must come after its start {t0}"
        ));
    }
    Ok((t0, t1))
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three comma-separated numbers WX,WY,WZ, got {s:?}"
        ));
    }
    let mut v = [0.0; 3];
    for (o, p) in v.iter_mut().zip(&parts) {
        *o = p
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{p:?} is not a finite number"))?;
    }
    Ok(Vec3::from(v))
}
