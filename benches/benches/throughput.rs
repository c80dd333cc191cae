//! The single-file target of issue "Many records at once": `reconstruct` of the 10⁶-sample,
//! 12-channel, 7-digit CSV ([`gyrofree_benches::write_throughput_record`]), stage by stage, each
//! against the plain I/O of the same bytes measured in the same run: reading the data file
//! (`read_data` against `std::fs::read`), writing the kinematics (`write_kinematics` against a
//! plain write of as many bytes, in 1 MB pieces, both to a new file), the chain between them,
//! and the binary end to end when `target/release/gyrofree` is built.

use criterion::{BatchSize, Criterion, SamplingMode, criterion_group, criterion_main};
use gyrofree::{Options, Pipeline};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Duration;

const N: usize = 1_000_000;

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data.csv");
    gyrofree_benches::write_throughput_record(&data, N).unwrap();
    let array_path = dir.path().join("array.json");
    std::fs::write(&array_path, gyrofree_io::builtin::ARRAY_JSON).unwrap();
    let array = gyrofree_io::builtin::array();
    let readings = gyrofree_io::read_data(&data, &array).unwrap();
    let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
    let kin = pipeline.run(readings.clone()).unwrap();
    let out = dir.path().join("kin.csv");
    gyrofree_io::write_kinematics(&out, &kin.kinematics).unwrap();
    let out_len = std::fs::metadata(&out).unwrap().len() as usize;
    let filler = vec![b'7'; out_len];
    let fresh = |p: &PathBuf| {
        let _ = std::fs::remove_file(p);
    };

    let mut g = c.benchmark_group("reconstruct_1e6_x12");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    g.bench_function("plain_read", |b| {
        b.iter(|| black_box(std::fs::read(&data).unwrap()))
    });
    g.bench_function("read_data", |b| {
        b.iter(|| black_box(gyrofree_io::read_data(&data, &array).unwrap()))
    });
    g.bench_function("pipeline_run", |b| {
        b.iter_batched(
            || readings.clone(),
            |r| black_box(pipeline.run(r).unwrap()),
            BatchSize::PerIteration,
        )
    });
    let plain = dir.path().join("plain.bin");
    g.bench_function("plain_write", |b| {
        b.iter_batched(
            || fresh(&plain),
            |()| gyrofree_benches::plain_write(&plain, &filler).unwrap(),
            BatchSize::PerIteration,
        )
    });
    g.bench_function("write_kinematics", |b| {
        b.iter_batched(
            || fresh(&out),
            |()| gyrofree_io::write_kinematics(&out, &kin.kinematics).unwrap(),
            BatchSize::PerIteration,
        )
    });
    let bin = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/release/gyrofree");
    if bin.exists() {
        let cli_out = dir.path().join("kin_cli.csv");
        g.bench_function("binary", |b| {
            b.iter_batched(
                || fresh(&cli_out),
                |()| {
                    let status = std::process::Command::new(&bin)
                        .args(["reconstruct", "--array"])
                        .arg(&array_path)
                        .arg("--data")
                        .arg(&data)
                        .arg("--out")
                        .arg(&cli_out)
                        .status()
                        .unwrap();
                    assert!(status.success());
                },
                BatchSize::PerIteration,
            )
        });
    } else {
        eprintln!("target/release/gyrofree not built: the binary is not timed");
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
