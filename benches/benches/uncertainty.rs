//! The cost targets of issue "Every figure with its uncertainty", each against the plain path
//! measured in the same run: `reconstruct` (read the data CSV, run the chain, write the
//! kinematics CSV) without and with `--uncertainty`, on the built-in impact (1201 samples, 12
//! channels, noisy) and on a 20 000-sample record of it; and one `batch` record (read, run,
//! the measures) without and with the measures' figures.

use criterion::{Criterion, criterion_group, criterion_main};
use gyrofree::metrics::MeasureOptions;
use gyrofree::{Options, Pipeline};
use std::hint::black_box;
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let array = gyrofree_io::builtin::array();
    let anat = array.anatomical_from_body();
    let mut short = gyrofree_io::builtin::scenario();
    let mut long = short.clone();
    long.duration = 1.0;
    short.duration = 0.06;
    let mut g = c.benchmark_group("uncertainty");
    g.sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    for (name, sc) in [("impact_1201", &short), ("record_20001", &long)] {
        let (_, rec) = gyrofree::simulate_record(sc, &array).unwrap();
        let data = dir.path().join(format!("{name}.csv"));
        gyrofree_io::write_data(
            &data,
            &array,
            &rec.readings,
            &rec.clipped,
            &rec.rate_clipped,
        )
        .unwrap();
        let out = dir.path().join(format!("{name}_kin.csv"));
        for uncertainty in [false, true] {
            let options = Options {
                uncertainty,
                skip_quality: true,
                ..Options::default()
            };
            let mut pipeline = Pipeline::new(&array, options).unwrap();
            let label = if uncertainty { "_with_uncertainty" } else { "" };
            g.bench_function(format!("reconstruct_{name}{label}"), |b| {
                b.iter(|| {
                    let readings = gyrofree_io::read_data(&data, &array).unwrap();
                    let r = pipeline.run(readings).unwrap();
                    gyrofree_io::write_kinematics(&out, &r.kinematics).unwrap();
                    black_box(r.kinematics.len())
                });
            });
        }
        // A batch record: read, run (with the quality, as batch does), the measures.
        for uncertainty in [false, true] {
            let options = Options {
                uncertainty,
                ..Options::default()
            };
            let mut pipeline = Pipeline::new(&array, options).unwrap();
            let label = if uncertainty { "_with_uncertainty" } else { "" };
            g.bench_function(format!("batch_record_{name}{label}"), |b| {
                b.iter(|| {
                    let readings = gyrofree_io::read_data(&data, &array).unwrap();
                    let r = pipeline.run(readings).unwrap();
                    let m = match &r.posterior {
                        Some(p) => {
                            gyrofree::measures_with_uncertainty(
                                &r.kinematics,
                                p,
                                &anat,
                                &MeasureOptions::default(),
                                gyrofree::DEFAULT_DRAWS,
                            )
                            .unwrap()
                            .0
                        }
                        None => gyrofree::kinematics_measures(
                            &r.kinematics,
                            &anat,
                            &MeasureOptions::default(),
                        )
                        .unwrap(),
                    };
                    black_box(m.prv)
                });
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
