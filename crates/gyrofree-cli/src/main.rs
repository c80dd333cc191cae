//! The `gyrofree` command line (FORMATS.md): `demo`, `simulate`, `reconstruct`, `compare`,
//! `metrics`, `field`.
//!
//! Exit codes: 0 success, 2 bad input or usage (one line on stderr), 1 internal failure.

use clap::{Args, Parser, Subcommand};
use gyrofree::array::STANDARD_GRAVITY;
use gyrofree::io::{
    read_array, read_data, read_kinematics, read_scenario, write_data, write_kinematics, write_text,
};
use gyrofree::metrics::BricConstants;
use gyrofree::metrics::filter::{Cfc, Padding};
use gyrofree::so3::Vec3;
use gyrofree::{
    Comparison, Error, Kinematics, Method, Options, compare, reconstruct, truth_kinematics,
};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gyrofree",
    version,
    about = "Rigid-body motion from accelerometer arrays alone: angular velocity, angular acceleration, orientation and the acceleration field, without a gyroscope."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate the built-in helmet impact with the built-in mouthguard array (realistic sensor
    /// errors), reconstruct it with each method and print a table of peaks and errors.
    Demo(DemoArgs),
    /// Simulate a scenario and write the array's readings (and optionally the ground truth).
    Simulate(SimulateArgs),
    /// Reconstruct ω, α, orientation and the specific force at the reference point from readings.
    Reconstruct(ReconstructArgs),
    /// Compare a kinematics file with a truth file: peak errors as JSON.
    Compare(CompareArgs),
    /// Head-impact measures of a kinematics file: PLA, PRV, PRA, HIC15/36, BrIC, DAMAGE.
    Metrics(MetricsArgs),
    /// Peak acceleration (and its time) at every node of a point set or mesh: CSV x,y,z, OBJ, STL,
    /// legacy VTK in; VTK (with the input geometry) or CSV out.
    Field(FieldArgs),
}

#[derive(Args)]
struct FieldArgs {
    /// Array file (JSON).
    #[arg(long, value_name = "A.json")]
    array: PathBuf,
    /// Data file (CSV).
    #[arg(long, value_name = "in.csv")]
    data: PathBuf,
    /// Points in body coordinates: .csv (x,y,z columns), .obj, .stl (ASCII or binary), .vtk
    /// (legacy ASCII POLYDATA or UNSTRUCTURED_GRID).
    #[arg(long, value_name = "P")]
    points: PathBuf,
    /// Output: .vtk (legacy VTK, input geometry with point data peak and t_peak) or .csv
    /// (x,y,z,peak,t_peak).
    #[arg(long, value_name = "F")]
    out: PathBuf,
    /// Length unit of the points file: m (default) or mm.
    #[arg(long, default_value = "m", value_parser = ["m", "mm"])]
    unit: String,
    /// Report the acceleration with gravity removed (needs the body at rest over the first 10 ms)
    /// instead of the specific force.
    #[arg(long)]
    gravity_removed: bool,
}

#[derive(Args)]
struct MetricsArgs {
    /// Kinematics file (CSV).
    kinematics: PathBuf,
    /// BrIC critical values: mps (default; 66.30, 53.80, 41.50 rad/s) or csdm (66.20, 59.10, 44.25).
    #[arg(long, default_value = "mps", value_parser = parse_bric)]
    bric: BricConstants,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    /// Array file whose `anatomical_from_body` rotates the body frame to the SAE J211 head frame
    /// (BrIC, DAMAGE); default: the body frame is the anatomical frame.
    #[arg(long, value_name = "A.json")]
    array: Option<PathBuf>,
}

fn parse_bric(s: &str) -> Result<BricConstants, String> {
    match s {
        "mps" => Ok(BricConstants::Mps),
        "csdm" => Ok(BricConstants::Csdm),
        other => Err(format!(
            "unknown BrIC constants {other:?} (expected mps or csdm)"
        )),
    }
}

fn parse_padding(s: &str) -> Result<Padding, String> {
    match s {
        "odd" => Ok(Padding::Odd(0.010)),
        "mirror" => Ok(Padding::Mirror(0.010)),
        "none" => Ok(Padding::None),
        other => Err(format!(
            "unknown padding {other:?} (expected odd, mirror or none)"
        )),
    }
}

fn parse_cfc(s: &str) -> Result<Cfc, String> {
    let n: u32 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a channel frequency class (60, 180, 600 or 1000)"))?;
    Cfc::from_number(n).map_err(|e| e.to_string())
}

#[derive(Args)]
struct DemoArgs {
    /// Also write the files used (scenario, array, data, truth, one kinematics file per method) to
    /// this folder, so every step can be rerun by hand.
    #[arg(long, value_name = "DIR")]
    out_dir: Option<PathBuf>,
}

#[derive(Args)]
struct SimulateArgs {
    /// Scenario file (JSON).
    #[arg(long, value_name = "S.json")]
    scenario: PathBuf,
    /// Array file (JSON).
    #[arg(long, value_name = "A.json")]
    array: PathBuf,
    /// Output data file (CSV): t, one column per channel in the array's unit, clipped.
    #[arg(long, value_name = "out.csv")]
    data: PathBuf,
    /// Also write the ground truth as a kinematics file (CSV).
    #[arg(long, value_name = "truth.csv")]
    truth: Option<PathBuf>,
}

#[derive(Args)]
struct ReconstructArgs {
    /// Array file (JSON).
    #[arg(long, value_name = "A.json")]
    array: PathBuf,
    /// Data file (CSV).
    #[arg(long, value_name = "in.csv")]
    data: PathBuf,
    /// Output kinematics file (CSV).
    #[arg(long, value_name = "kin.csv")]
    out: PathBuf,
    /// fused (default: needs no ω(0)), integrate (Algorithm II from --omega0) or sqrt (Algorithm I).
    #[arg(long, default_value = "fused", value_parser = parse_method)]
    method: Method,
    /// Body-frame ω at the first sample, rad/s, for --method integrate (default 0, a body at
    /// rest); the initial sign guess for --method sqrt.
    #[arg(long, value_name = "WX,WY,WZ", value_parser = parse_vec3, allow_hyphen_values = true)]
    omega0: Option<Vec3>,
    /// Filter the raw channels with this SAE J211 channel frequency class (60, 180, 600, 1000)
    /// before reconstruction.
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc)]
    cfc: Option<Cfc>,
    /// Filter ω, α and the specific force with this class after reconstruction.
    #[arg(long, value_name = "CLASS", value_parser = parse_cfc)]
    output_cfc: Option<Cfc>,
    /// End padding for --cfc/--output-cfc: odd (default; 10 ms odd extension, keeps level and
    /// slope), mirror (10 ms even extension) or none.
    #[arg(long, default_value = "odd", value_parser = parse_padding)]
    padding: Padding,
    /// Append a `quality` column: per-sample consistency of ω with sym P,
    /// ‖sym P − S₀ − hat(ω)²‖ / (|ω|² + rms) (≲ 1 where the record fits a rigid motion).
    #[arg(long)]
    quality: bool,
}

#[derive(Args)]
struct CompareArgs {
    /// Estimated kinematics (CSV).
    estimate: PathBuf,
    /// True kinematics (CSV), sampled at the same times.
    truth: PathBuf,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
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

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                let _ = e.print();
                return ExitCode::SUCCESS;
            }
            // One clear line: clap's message up to its usage section, joined.
            let text = e.render().to_string();
            let parts: Vec<&str> = text
                .lines()
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            let line = parts.join(" ");
            eprintln!("gyrofree: {}", line.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    match std::panic::catch_unwind(|| run(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("gyrofree: {e}");
            ExitCode::from(2)
        }
        Err(_) => {
            eprintln!(
                "gyrofree: internal error (please report it with the command and input files)"
            );
            ExitCode::from(1)
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    match cli.command {
        Command::Demo(a) => demo(&a),
        Command::Simulate(a) => simulate(&a),
        Command::Reconstruct(a) => reconstruct_cmd(&a),
        Command::Metrics(a) => metrics_cmd(&a),
        Command::Field(a) => field_cmd(&a),
        Command::Compare(a) => {
            let est = read_kinematics(&a.estimate)?;
            let truth = read_kinematics(&a.truth)?;
            let c = compare(&est, &truth)?;
            println!("{}", comparison_json(&c));
            Ok(())
        }
    }
}

fn comparison_json(c: &Comparison) -> String {
    serde_json::to_string_pretty(c).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

/// Progress on stderr, only when it is a terminal.
fn progress(label: &str) -> impl FnMut(f64) {
    let tty = std::io::stderr().is_terminal();
    let label = label.to_owned();
    let mut last = -1i32;
    move |fraction: f64| {
        if !tty {
            return;
        }
        let pct = (fraction * 100.0).floor() as i32;
        if pct != last {
            last = pct;
            eprint!("\r{label} {pct:3}%");
            if pct >= 100 {
                eprintln!();
            }
        }
    }
}

fn simulate(a: &SimulateArgs) -> Result<(), Error> {
    let scenario = read_scenario(&a.scenario)?;
    let array = read_array(&a.array)?;
    let mut bar = progress("simulating");
    let tr = gyrofree::sim::simulate_with_progress(&scenario, &mut bar).map_err(|source| {
        Error::Scenario {
            path: a.scenario.clone(),
            source,
        }
    })?;
    let rec = gyrofree::sim::record(&tr, &array, &scenario.sensor_errors);
    // Write the truth first into a temporary name only if both succeed? Each file is atomic on its
    // own; the data file is written last so a failure leaves no data without its truth.
    if let Some(truth) = &a.truth {
        write_kinematics(truth, &truth_kinematics(&tr, &array.reference_point))?;
    }
    write_data(&a.data, &array, &rec.t, &rec.values, &rec.clipped)
}

fn reconstruct_cmd(a: &ReconstructArgs) -> Result<(), Error> {
    let array = read_array(&a.array)?;
    // Check the geometry before reading a large data file.
    gyrofree::array::Reconstructor::new(&array).map_err(|source| Error::Array {
        path: a.array.clone(),
        source,
    })?;
    let mut readings = read_data(&a.data, &array)?;
    if let Some(cfc) = a.cfc {
        warn(
            gyrofree::filter_readings(&mut readings, cfc, a.padding)
                .map_err(|e| with_data_path(e, &a.data))?,
        );
    }
    let opts = Options {
        method: a.method,
        omega0: a.omega0,
        skip_quality: !a.quality,
        ..Options::default()
    };
    let mut kin = gyrofree::reconstruct_owned(&array, readings, &opts)
        .map_err(|e| with_data_path(e, &a.data))?;
    if let Some(cfc) = a.output_cfc {
        warn(
            gyrofree::filter_kinematics(&mut kin, cfc, a.padding)
                .map_err(|e| with_data_path(e, &a.data))?,
        );
    }
    write_kinematics(&a.out, &kin)
}

fn warn(w: Option<gyrofree::metrics::filter::LowRateWarning>) {
    if let Some(w) = w {
        eprintln!("gyrofree: warning: {w}");
    }
}

fn field_cmd(a: &FieldArgs) -> Result<(), Error> {
    let ext = a
        .out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if ext != "vtk" && ext != "csv" {
        return Err(Error::Record(format!(
            "{}: output must end in .vtk or .csv",
            a.out.display()
        )));
    }
    let array = read_array(&a.array)?;
    gyrofree::array::Reconstructor::new(&array).map_err(|source| Error::Array {
        path: a.array.clone(),
        source,
    })?;
    let mesh = gyrofree::mesh::read_mesh(&a.points)?;
    let scale = if a.unit == "mm" { 1e-3 } else { 1.0 };
    let body: Vec<Vec3> = mesh.points.iter().map(|p| p * scale).collect();
    let points = gyrofree::array::field::Points::from_vecs(&body);
    let readings = read_data(&a.data, &array)?;
    let peaks = gyrofree::field_peaks(&array, &readings, &points, a.gravity_removed)
        .map_err(|e| with_data_path(e, &a.data))?;
    if ext == "vtk" {
        gyrofree::mesh::write_field_vtk(&a.out, &mesh, &peaks.peak, &peaks.t_peak)
    } else {
        gyrofree::mesh::write_field_csv(&a.out, &mesh, &peaks.peak, &peaks.t_peak)
    }
}

fn metrics_cmd(a: &MetricsArgs) -> Result<(), Error> {
    let kin = read_kinematics(&a.kinematics)?;
    let frame = match &a.array {
        Some(p) => read_array(p)?.anatomical_from_body,
        None => gyrofree::so3::Mat3::identity(),
    };
    let m = gyrofree::kinematics_measures(&kin, &frame, a.bric)
        .map_err(|e| with_data_path(e, &a.kinematics))?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&m).unwrap_or_default());
    } else {
        print_measures_header();
        print_measures("record", &m);
        println!(
            "\nPLA is the peak specific force at the reference point (gravity not removed); BrIC with the {} constants",
            match a.bric {
                BricConstants::Mps => "MPS",
                BricConstants::Csdm => "CSDM",
            }
        );
    }
    Ok(())
}

fn print_measures_header() {
    println!(
        "{:<10} {:>9} {:>11} {:>12} {:>9} {:>9} {:>7} {:>8}",
        "", "PLA [g]", "PRV [rad/s]", "PRA [rad/s²]", "HIC15", "HIC36", "BrIC", "DAMAGE"
    );
}

fn print_measures(label: &str, m: &gyrofree::metrics::Measures) {
    println!(
        "{label:<10} {:>9.2} {:>11.2} {:>12.0} {:>9.2} {:>9.2} {:>7.3} {:>8.4}",
        m.pla_g, m.prv, m.pra, m.hic15, m.hic36, m.bric, m.damage
    );
}

/// Record-level errors name the data file they come from.
fn with_data_path(e: Error, data: &Path) -> Error {
    match e {
        Error::Record(m) => Error::Record(format!("{}: {m}", data.display())),
        Error::Omega(o) => Error::Record(format!("{}: {o}", data.display())),
        other => other,
    }
}

fn peaks(k: &Kinematics) -> (f64, f64, f64) {
    let m = |v: &[Vec3]| v.iter().map(|x| x.norm()).fold(0.0, f64::max);
    (m(&k.acc) / STANDARD_GRAVITY, m(&k.omega), m(&k.alpha))
}

fn demo(a: &DemoArgs) -> Result<(), Error> {
    let scenario = gyrofree::builtin::scenario();
    let array = gyrofree::builtin::array();
    let mut bar = progress("simulating");
    let tr = gyrofree::sim::simulate_with_progress(&scenario, &mut bar).map_err(|source| {
        Error::Scenario {
            path: PathBuf::from("built-in scenario"),
            source,
        }
    })?;
    let rec = gyrofree::sim::record(&tr, &array, &scenario.sensor_errors);
    let readings = gyrofree::Readings {
        t: rec.t.clone(),
        values: rec.values.clone(),
        channels: rec.channels,
    };
    let truth = truth_kinematics(&tr, &array.reference_point);
    let e = &scenario.sensor_errors;
    println!("gyrofree demo: built-in helmet impact read by the built-in mouthguard array");
    println!(
        "  {} samples at {} Hz over {} s; {} channels; sensor noise {} m/s², bias ±{} m/s² per channel (seed {})",
        readings.len(),
        scenario.sample_rate,
        scenario.duration,
        array.len(),
        e.noise_std,
        e.bias,
        e.seed
    );
    println!("  peaks are of the specific force at the reference point (gravity not removed)\n");
    println!(
        "{:<10} {:>9} {:>11} {:>12} {:>9} {:>9} {:>9} {:>12}",
        "", "PLA [g]", "PRV [rad/s]", "PRA [rad/s²]", "ω err", "α err", "acc err", "Q err [mrad]"
    );
    let (pla, prv, pra) = peaks(&truth);
    println!(
        "{:<10} {pla:>9.2} {prv:>11.2} {pra:>12.0} {:>9} {:>9} {:>9} {:>12}",
        "truth", "–", "–", "–", "–"
    );
    let mut results = Vec::new();
    for method in [Method::Fused, Method::Integrate, Method::Sqrt] {
        let kin = reconstruct(
            &array,
            &readings,
            &Options {
                method,
                ..Options::default()
            },
        )?;
        let c = compare(&kin, &truth)?;
        let (pla, prv, pra) = peaks(&kin);
        println!(
            "{:<10} {pla:>9.2} {prv:>11.2} {pra:>12.0} {:>8.3}% {:>8.3}% {:>8.3}% {:>12.3}",
            method.to_string(),
            100.0 * c.omega,
            100.0 * c.alpha,
            100.0 * c.acc,
            1e3 * c.orientation_rad
        );
        // Written as `reconstruct` writes it by default (no quality column), so the files match.
        let mut kin = kin;
        kin.quality = None;
        results.push((method, kin));
    }
    println!(
        "\nerrors: peak error norm over peak true norm (ω, α, acc); peak orientation angle (Q)"
    );
    println!(
        "integrate starts from ω(0) = 0 (the truth here); sqrt from the + sign; fused needs neither"
    );
    println!("\nhead-impact measures (PLA of the specific force; BrIC with the MPS constants):");
    print_measures_header();
    let frame = array.anatomical_from_body;
    print_measures(
        "truth",
        &gyrofree::kinematics_measures(&truth, &frame, BricConstants::Mps)?,
    );
    for (method, kin) in &results {
        print_measures(
            &method.to_string(),
            &gyrofree::kinematics_measures(kin, &frame, BricConstants::Mps)?,
        );
    }
    if let Some(dir) = &a.out_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::Io {
            path: dir.clone(),
            message: e.to_string(),
        })?;
        write_text(&dir.join("scenario.json"), gyrofree::builtin::SCENARIO_JSON)?;
        write_text(&dir.join("array.json"), gyrofree::builtin::ARRAY_JSON)?;
        write_data(
            &dir.join("data.csv"),
            &array,
            &rec.t,
            &rec.values,
            &rec.clipped,
        )?;
        write_kinematics(&dir.join("truth.csv"), &truth)?;
        for (method, kin) in &results {
            write_kinematics(&dir.join(format!("kin_{method}.csv")), kin)?;
        }
        println!(
            "\nwrote scenario.json, array.json, data.csv, truth.csv and kin_<method>.csv to {}",
            dir.display()
        );
        println!(
            "rerun by hand:\n  gyrofree simulate --scenario {d}/scenario.json --array {d}/array.json --data {d}/data.csv --truth {d}/truth.csv\n  gyrofree reconstruct --array {d}/array.json --data {d}/data.csv --out {d}/kin_fused.csv\n  gyrofree compare {d}/kin_fused.csv {d}/truth.csv",
            d = dir.display()
        );
    }
    Ok(())
}
