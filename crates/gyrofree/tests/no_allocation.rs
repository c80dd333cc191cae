//! A `Pipeline` reused on records of the same or a shorter length allocates nothing: the factored
//! array, the estimators' buffers and the output's vectors are all reused (README's claim). The
//! allocations are counted by a counting global allocator (allocation-counter), so the test fails
//! on the first allocation any method makes.

use gyrofree::{Method, Options, Pipeline, Reconstruction, simulate_readings};
use gyrofree_io::builtin;

#[test]
fn repeated_records_allocate_nothing() {
    let array = builtin::array();
    let mut scenario = builtin::scenario();
    // No channel bias: integrating α from ω(0) = 0 is then right, and no method's record draws
    // a warning (whose text is allocated).
    scenario.sensor_errors.bias = 0.0;
    let (_, long) = simulate_readings(&scenario, &array).unwrap();
    scenario.duration = 0.03;
    let (_, short) = simulate_readings(&scenario, &array).unwrap();
    // The counter sees allocations: a fresh output has to be allocated.
    let mut pipeline = Pipeline::new(&array, Options::default()).unwrap();
    let fresh = allocation_counter::measure(|| {
        let mut out = Reconstruction::default();
        pipeline.run_into(&short, &mut out).unwrap();
    });
    assert!(fresh.count_total >= 4, "{fresh:?}");
    for method in Method::ALL {
        for skip_quality in [true, false] {
            let options = Options {
                method,
                skip_quality,
                ..Options::default()
            };
            let mut pipeline = Pipeline::new(&array, options).unwrap();
            let mut out = Reconstruction::default();
            // The first record sizes every buffer.
            pipeline.run_into(&long, &mut out).unwrap();
            for record in [&long, &short, &long] {
                let info = allocation_counter::measure(|| {
                    pipeline.run_into(record, &mut out).unwrap();
                });
                assert_eq!(
                    info.count_total,
                    0,
                    "{method} (quality skipped: {skip_quality}), {} samples: {info:?}",
                    record.len()
                );
            }
        }
    }
}
