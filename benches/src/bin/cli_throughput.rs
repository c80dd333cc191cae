//! Bench binary for the single-file target of issue "Many records at once" (`reconstruct` on
//! 10⁶ samples × 12 channels, 7 significant digits, ≈ 150 MB, in ≤ 0.6 s wall at ≤ 250 MB):
//! generates the file ([`gyrofree_benches::write_throughput_record`]), times the CLI's code path
//! stage by stage in-process (parse, compute, format alone, write) with the CPU time of each,
//! against a plain read of the input's bytes and a plain write of as many bytes as the output
//! has, measured in the same run; then times the real binary (when `target/release/gyrofree`
//! exists) on a new output and on an existing one, with its peak resident memory.
//!
//! `cargo run --release -p gyrofree-benches --bin cli_throughput [-- SAMPLES]`

use gyrofree::{Method, Options, Pipeline};
use gyrofree_io::{read_data, write_kinematics};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn peak_rss_mb(pid: Option<u32>) -> f64 {
    let file = pid.map_or("/proc/self/status".to_owned(), |p| {
        format!("/proc/{p}/status")
    });
    std::fs::read_to_string(file)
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

fn sync() {
    // The page cache written back, as before a single run.
    let _ = std::process::Command::new("sync").status();
}

/// One run of the binary: wall time, and its peak resident memory polled from /proc every
/// 2 ms (the high-water mark only grows; the last poll is within 2 ms of the exit).
fn run_binary(bin: &Path, args: &[&Path]) -> Result<(f64, f64), Box<dyn std::error::Error>> {
    let start = Instant::now();
    let mut child = std::process::Command::new(bin)
        .args(["reconstruct", "--array"])
        .arg(args[0])
        .arg("--data")
        .arg(args[1])
        .arg("--out")
        .arg(args[2])
        .stderr(std::process::Stdio::piped())
        .spawn()?;
    let mut peak = 0.0f64;
    let status = loop {
        let m = peak_rss_mb(Some(child.id()));
        if m.is_finite() {
            peak = peak.max(m);
        }
        if let Some(status) = child.try_wait()? {
            break status;
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let wall = start.elapsed().as_secs_f64();
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        std::io::Read::read_to_string(&mut e, &mut err)?;
    }
    if !status.success() {
        return Err(format!("gyrofree reconstruct failed: {status}: {err}").into());
    }
    if !err.is_empty() {
        return Err(format!("gyrofree reconstruct warned on the bench record: {err}").into());
    }
    Ok((wall, peak))
}

fn summary(v: &mut [f64]) -> String {
    v.sort_by(f64::total_cmp);
    format!(
        "min {:.3} s, median {:.3} s, max {:.3} s",
        v[0],
        v[v.len() / 2],
        v[v.len() - 1]
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: usize = std::env::args()
        .nth(1)
        .map_or(Ok(1_000_000), |s| s.parse())?;
    let dir = std::env::temp_dir().join("gyrofree-cli-throughput");
    std::fs::create_dir_all(&dir)?;
    let array_path = dir.join("array.json");
    std::fs::write(&array_path, gyrofree_io::builtin::ARRAY_JSON)?;
    let array = gyrofree_io::builtin::array();
    let data_path = dir.join("data.csv");
    let t0 = Instant::now();
    gyrofree_benches::write_throughput_record(&data_path, n)?;
    let size = std::fs::metadata(&data_path)?.len();
    println!(
        "generated {n} samples × {} channels: {:.1} MB in {:.2} s",
        array.len(),
        size as f64 / 1e6,
        t0.elapsed().as_secs_f64()
    );
    sync();
    let base = peak_rss_mb(None);
    let (c1, t1) = (cpu_s(), Instant::now());
    let readings = read_data(&data_path, &array)?;
    let (t_parse, c2, t2) = (t1.elapsed().as_secs_f64(), cpu_s(), Instant::now());
    let mut pipeline = Pipeline::new(
        &array,
        Options {
            method: Method::Fused,
            ..Options::default()
        },
    )?;
    let kin = pipeline.run(readings)?;
    let (t_compute, c3, t3) = (t2.elapsed().as_secs_f64(), cpu_s(), Instant::now());
    gyrofree_io::write_kinematics_to(&mut std::io::sink(), &kin.kinematics)?;
    let (t_format, c4) = (t3.elapsed().as_secs_f64(), cpu_s());
    let out = dir.join("kin.csv");
    let _ = std::fs::remove_file(&out);
    sync();
    let (c5, t5) = (cpu_s(), Instant::now());
    write_kinematics(&out, &kin.kinematics)?;
    let (t_write, c6) = (t5.elapsed().as_secs_f64(), cpu_s());
    println!(
        "in-process: parse {t_parse:.3} s (CPU {:.2} s), compute {t_compute:.3} s (CPU {:.2} s), \
         format alone {t_format:.3} s (CPU {:.2} s), write {t_write:.3} s (CPU {:.2} s); \
         parse + compute + write {:.3} s; peak RSS {:.0} MB (before parsing {base:.0} MB)",
        c2 - c1,
        c3 - c2,
        c4 - c3,
        c6 - c5,
        t_parse + t_compute + t_write,
        peak_rss_mb(None)
    );
    drop(kin);
    // The I/O limit, in the same run: a plain read of the input's bytes and a plain write of as
    // many bytes as the output has (the work is parsing and printing, not the I/O).
    let out_len = std::fs::metadata(&out)?.len() as usize;
    let t6 = Instant::now();
    let bytes = std::fs::read(&data_path)?;
    let t_read = t6.elapsed().as_secs_f64();
    let filler = vec![b'7'; out_len];
    let plain = dir.join("plain.bin");
    let _ = std::fs::remove_file(&plain);
    sync();
    let t7 = Instant::now();
    gyrofree_benches::plain_write(&plain, &filler)?;
    let t_plain_write = t7.elapsed().as_secs_f64();
    println!(
        "plain read of the {:.0} MB input {t_read:.3} s (parse / plain read: {:.1}); plain write of \
         the {:.0} MB output {t_plain_write:.3} s (write / plain write: {:.1})",
        bytes.len() as f64 / 1e6,
        t_parse / t_read,
        out_len as f64 / 1e6,
        t_write / t_plain_write
    );
    drop((bytes, filler));
    let _ = std::fs::remove_file(&plain);
    let bin = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/gyrofree");
    if bin.exists() {
        let cli_out = dir.join("kin_cli.csv");
        let args = [array_path.as_path(), data_path.as_path(), cli_out.as_path()];
        let (mut new, mut existing, mut peaks) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..9 {
            let _ = std::fs::remove_file(&cli_out);
            sync();
            let (wall, peak) = run_binary(&bin, &args)?;
            new.push(wall);
            peaks.push(peak);
        }
        for _ in 0..5 {
            sync();
            existing.push(run_binary(&bin, &args)?.0);
        }
        println!(
            "gyrofree reconstruct (binary), new output, 9 runs: {} wall; peak RSS {:.0} MB",
            summary(&mut new),
            peaks.iter().copied().fold(0.0, f64::max)
        );
        println!(
            "gyrofree reconstruct (binary), replacing the previous output, 5 runs: {} wall",
            summary(&mut existing)
        );
        let _ = std::fs::remove_file(&cli_out);
    } else {
        println!("(build the binary with `cargo build --release -p gyrofree-cli` to time it)");
    }
    Ok(())
}
