//! Bench binary for the `gyrofree reconstruct` target (issue: 10⁶ samples, 12 channels, 7
//! significant digits, ≈ 150 MB): generates the file, then times the CLI's own code path phase by
//! phase (parse, compute, write) in-process and reports the peak resident memory, and finally
//! times the real binary when `target/release/gyrofree` exists.
//!
//! `cargo run --release -p gyrofree-benches --bin cli_throughput [-- SAMPLES]`

use gyrofree::{Method, Options, Pipeline};
use gyrofree_io::{read_data, write_kinematics};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of the process (all threads, user + system) so far, s (clock ticks of 10 ms).
fn cpu_s() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

/// SplitMix64 → uniform in [−1, 1).
struct Rng(gyrofree_truth::SplitMix64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0.uniform(-1.0, 1.0)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(Ok(1_000_000), |s| s.parse())?;
    let dir = std::env::temp_dir().join("gyrofree-cli-throughput");
    std::fs::create_dir_all(&dir)?;
    let array_path = dir.join("array.json");
    std::fs::write(&array_path, gyrofree::builtin::ARRAY_JSON)?;
    let array = gyrofree::builtin::array();
    let data_path = dir.join("data.csv");
    let t0 = Instant::now();
    {
        // A spinning, shaking body: readings with 7 significant digits.
        let mut w = std::io::BufWriter::new(std::fs::File::create(&data_path)?);
        write!(w, "t")?;
        for c in array.columns() {
            write!(w, ",{c}")?;
        }
        writeln!(w)?;
        let mut rng = Rng(gyrofree_truth::SplitMix64::new(1));
        for k in 0..n {
            let t = k as f64 / 20_000.0;
            write!(w, "{t:.7e}")?;
            for ch in 0..array.len() {
                let v = 9.80665 * (3.0 * t + ch as f64).sin()
                    + 40.0 * (50.0 * t).cos()
                    + 0.5 * rng.next();
                write!(w, ",{v:.6e}")?;
            }
            writeln!(w)?;
        }
    }
    let size = std::fs::metadata(&data_path)?.len();
    println!(
        "generated {n} samples × {} channels: {:.1} MB in {:.2} s",
        array.len(),
        size as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    let base = peak_rss_mb();
    let c1 = cpu_s();
    let t1 = Instant::now();
    let readings = read_data(&data_path, &array)?;
    let t_parse = t1.elapsed().as_secs_f64();
    let c2 = cpu_s();
    let t2 = Instant::now();
    let mut pipeline = Pipeline::new(
        &array,
        Options {
            method: Method::Fused,
            ..Options::default()
        },
    )?;
    let kin = pipeline.run(readings)?;
    let t_compute = t2.elapsed().as_secs_f64();
    let c3 = cpu_s();
    let out = dir.join("kin.csv");
    let t7 = Instant::now();
    gyrofree_io::write_kinematics_to(&mut std::io::sink(), &kin)?;
    eprintln!(
        "format only (to io::sink) {:.3} s",
        t7.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_file(&out);
    let t3 = Instant::now();
    write_kinematics(&out, &kin)?;
    let t_write = t3.elapsed().as_secs_f64();
    let c4 = cpu_s();
    println!(
        "CPU time: parse {:.2} s, compute {:.2} s, write {:.2} s",
        c2 - c1,
        c3 - c2,
        c4 - c3
    );
    println!(
        "in-process: parse {t_parse:.3} s, compute {t_compute:.3} s, write {t_write:.3} s, total {:.3} s; peak RSS {:.0} MB (before parsing {base:.0} MB)",
        t_parse + t_compute + t_write,
        peak_rss_mb()
    );
    // The I/O limit, in the same run: a plain read of the input's bytes and a plain write of as
    // many bytes as the output has (the work is parsing and printing, not the I/O).
    let out_len = std::fs::metadata(&out)?.len() as usize;
    let t5 = Instant::now();
    let bytes = std::fs::read(&data_path)?;
    let t_read = t5.elapsed().as_secs_f64();
    let filler = vec![b'7'; out_len];
    let t6 = Instant::now();
    std::fs::write(dir.join("plain.bin"), &filler)?;
    let t_plain_write = t6.elapsed().as_secs_f64();
    println!(
        "plain read of the {:.0} MB input {t_read:.3} s (parse: {:.1}×); plain write of the {:.0} MB output {t_plain_write:.3} s (write: {:.1}×)",
        bytes.len() as f64 / 1e6,
        t_parse / t_read,
        out_len as f64 / 1e6,
        t_write / t_plain_write
    );
    drop((bytes, filler));
    let bin = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/gyrofree");
    if bin.exists() {
        let mut walls = Vec::new();
        // Let the page cache write back what the steps above wrote, so it does not compete.
        let _ = std::process::Command::new("sync").status();
        std::thread::sleep(std::time::Duration::from_secs(2));
        for _ in 0..9 {
            // A new output each run (a first run's case): replacing an existing 300 MB file
            // costs the rename more (below).
            let _ = std::fs::remove_file(dir.join("kin_cli.csv"));
            // Each run starts with the page cache written back, as a single run would.
            let _ = std::process::Command::new("sync").status();
            let t4 = Instant::now();
            let status = std::process::Command::new(&bin)
                .args(["reconstruct", "--array"])
                .arg(&array_path)
                .arg("--data")
                .arg(&data_path)
                .arg("--out")
                .arg(dir.join("kin_cli.csv"))
                .stderr(std::process::Stdio::null())
                .status()?;
            if !status.success() {
                return Err(format!("gyrofree reconstruct failed: {status}").into());
            }
            walls.push(t4.elapsed().as_secs_f64());
        }
        walls.sort_by(f64::total_cmp);
        println!(
            "gyrofree reconstruct (binary), 9 runs: min {:.3} s, median {:.3} s, max {:.3} s wall",
            walls[0], walls[4], walls[8]
        );
    }
    Ok(())
}
