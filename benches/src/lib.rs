//! criterion benchmarks of the gyrofree workspace; see `benches/`. The library holds what the
//! benches and the bench binaries share.

pub mod faults;
pub mod mild;

use gyrofree_so3::{Vec3, hat, hat_squared};
use std::io::Write;
use std::path::Path;

/// Sampling rate of [`write_throughput_record`], Hz.
pub const THROUGHPUT_RATE_HZ: f64 = 20_000.0;

/// Writes the single-file throughput record (issue "Many records at once"): `n` samples at
/// 20 kHz of the built-in array ([`gyrofree_io::builtin::array`]) on a tumbling body (ω up to
/// ≈ 28 rad/s, a 50 Hz vibration in the specific force), each reading with uniform noise of
/// ±0.5 m/s² and printed with 7 significant digits (times with 8), as a data CSV. A rigid motion,
/// so the diagnostics find nothing to warn about, as on a good real record.
///
/// # Errors
/// The file's I/O errors.
pub fn write_throughput_record(path: &Path, n: usize) -> std::io::Result<()> {
    let array = gyrofree_io::builtin::array();
    let mut w = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    write!(w, "t")?;
    for c in array.columns() {
        write!(w, ",{c}")?;
    }
    writeln!(w)?;
    let mut rng = gyrofree_truth::SplitMix64::new(1);
    for k in 0..n {
        let t = k as f64 / THROUGHPUT_RATE_HZ;
        let omega = Vec3::new(
            12.0 * (3.0 * t).sin(),
            6.0 * (2.0 * t).cos(),
            25.0 * (1.3 * t).sin(),
        );
        let alpha = Vec3::new(
            36.0 * (3.0 * t).cos(),
            -12.0 * (2.0 * t).sin(),
            32.5 * (1.3 * t).cos(),
        );
        let p = hat(&alpha) + hat_squared(&omega);
        let q = Vec3::new(
            9.80665 * (0.5 * t).sin(),
            9.80665 * (0.5 * t).cos(),
            40.0 * (50.0 * t).cos(),
        );
        write!(w, "{t:.7e}")?;
        for v in array.ideal_readings(&p, &q) {
            let v = v + rng.uniform(-0.5, 0.5);
            write!(w, ",{v:.6e}")?;
        }
        writeln!(w)?;
    }
    w.flush()
}

/// The plain write of the throughput references: `bytes` to a new file at `path` in pieces of
/// 1 MB, as a buffered writer writes them.
///
/// # Errors
/// The file's I/O errors.
pub fn plain_write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = std::fs::File::create(path)?;
    for piece in bytes.chunks(1 << 20) {
        f.write_all(piece)?;
    }
    Ok(())
}
