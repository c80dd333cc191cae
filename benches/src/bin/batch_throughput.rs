//! Bench binary for the `gyrofree batch` target (1000 records × 1201 samples, 12 channels,
//! 7 significant digits): generates the records, then times, in the same run, (1) a plain read of
//! the same bytes (every file read whole, the reference), (2) `gyrofree batch` on them, and (3) a
//! shell-style loop of `gyrofree reconstruct` + `gyrofree metrics --json` over a sample of the
//! files, scaled to all of them. Needs `target/release/gyrofree`.
//!
//! `cargo run --release -p gyrofree-benches --bin batch_throughput [-- RECORDS]`

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let records: usize = std::env::args().nth(1).map_or(Ok(1000), |a| a.parse())?;
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let bin = root.join("target/release/gyrofree");
    if !bin.exists() {
        return Err("build the binary first: cargo build --release -p gyrofree-cli".into());
    }
    let dir = std::env::temp_dir().join(format!("gyrofree-batch-bench-{}", std::process::id()));
    let recs = dir.join("recs");
    std::fs::create_dir_all(&recs)?;
    let array = dir.join("array.json");
    std::fs::write(&array, gyrofree_io::builtin::ARRAY_JSON)?;
    // One simulated impact, scaled a little per record, printed with 7 significant digits.
    let mut scenario = gyrofree_io::builtin::scenario();
    scenario.duration = 0.06;
    let geo = gyrofree_io::builtin::array();
    let (_, r) = gyrofree::simulate_readings(&scenario, &geo)?;
    let k = r.channels();
    let names = geo.columns().join(",");
    for i in 0..records {
        let s = 1.0 + 0.001 * (i % 50) as f64;
        let mut w =
            std::io::BufWriter::new(std::fs::File::create(recs.join(format!("r{i:05}.csv")))?);
        writeln!(w, "t,{names}")?;
        for (n, t) in r.t().iter().enumerate() {
            write!(w, "{t:.7e}")?;
            for v in &r.values()[n * k..(n + 1) * k] {
                write!(w, ",{:.6e}", v * s)?;
            }
            writeln!(w)?;
        }
    }
    let files: Vec<PathBuf> = {
        let mut f: Vec<PathBuf> = std::fs::read_dir(&recs)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        f.sort();
        f
    };
    let bytes: u64 = files
        .iter()
        .map(|f| f.metadata().map_or(0, |m| m.len()))
        .sum();
    println!("{records} records, {:.1} MB", bytes as f64 / 1e6);
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    // (1) the plain read of the same bytes.
    let reads: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let n: usize = files
                .iter()
                .map(|f| std::fs::read(f).map_or(0, |b| b.len()))
                .sum();
            std::hint::black_box(n);
            t.elapsed().as_secs_f64()
        })
        .collect();
    // (2) gyrofree batch.
    let out = dir.join("summary.csv");
    let batch: Vec<f64> = (0..5)
        .map(|_| {
            let t = Instant::now();
            let _ = Command::new(&bin)
                .args(["batch", "--array"])
                .arg(&array)
                .arg("--out")
                .arg(&out)
                .arg(&recs)
                .output();
            t.elapsed().as_secs_f64()
        })
        .collect();
    // (3) the shell loop, on every 10th file, scaled.
    let kin = dir.join("k.csv");
    let t = Instant::now();
    let sample: Vec<&PathBuf> = files.iter().step_by(10).collect();
    for f in &sample {
        let _ = Command::new(&bin)
            .args(["reconstruct", "--array"])
            .arg(&array)
            .arg("--data")
            .arg(f)
            .arg("--out")
            .arg(&kin)
            .output();
        let _ = Command::new(&bin)
            .arg("metrics")
            .arg(&kin)
            .arg("--json")
            .output();
    }
    let per = t.elapsed().as_secs_f64() / sample.len() as f64;
    let (read, b) = (median(reads), median(batch));
    println!("plain read of the files: {read:.3} s");
    println!(
        "gyrofree batch: median {b:.3} s ({:.1}× the plain read)",
        b / read
    );
    println!(
        "shell loop reconstruct + metrics: {:.3} s per record → {:.2} s for all ({:.1}× batch)",
        per,
        per * records as f64,
        per * records as f64 / b
    );
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
