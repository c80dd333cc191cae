//! Unit tests of calibration.

use super::*;

/// Noise-free: positions alone wrong (no turns, unit gains): the dynamic stage lands on the
/// true shifts.
#[test]
fn positions_alone_are_recovered_exactly_from_exact_data() {
    let pos = [
        Vec3::new(0.012, 0.0, 0.0),
        Vec3::new(-0.01, 0.016, 0.002),
        Vec3::new(-0.01, -0.016, 0.002),
        Vec3::new(-0.004, 0.0, 0.022),
    ];
    let nominal = ArrayGeometry::triads("t", &pos, &[Mat3::identity(); 4], Vec3::zeros());
    let shifts = [
        Vec3::new(0.8e-3, -0.3e-3, 0.2e-3),
        Vec3::new(-0.5e-3, 0.6e-3, -0.1e-3),
        Vec3::new(0.1e-3, -0.4e-3, 0.5e-3),
        Vec3::new(-0.4e-3, 0.1e-3, -0.6e-3),
    ];
    let mut rng = gyrofree_truth::SplitMix64::new(4);
    let motion = gyrofree_truth::ClosedFormMotion::random(&mut rng, 30.0, 25.0, 20.0, false);
    let n = 5000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-4).collect();
    let g = Vec3::new(0.0, 0.0, -STANDARD_GRAVITY);
    let mut values = Vec::new();
    for &ti in &t {
        let st = motion.state(ti);
        for (c, ch) in nominal.channels.iter().enumerate() {
            values.push(
                ch.direction
                    .dot(&st.specific_force(&(ch.position + shifts[c / 3]), &g)),
            );
        }
    }
    let rec = Readings::new(t, values, 12).unwrap();
    let rest = Calibration {
        geometry: nominal.clone(),
        channels: vec![],
        sensors: (0..4)
            .map(|i| SensorCalibration {
                name: format!("s{i}"),
                rotation: [Estimate::default(); 3],
                shift: None,
            })
            .collect(),
        poses: vec![],
        rest_rms: (0.0, 0.0),
        undetermined: vec![],
    };
    let omega: Vec<Vec3> = rec.t().iter().map(|&t| motion.state(t).omega).collect();
    let cal = calibrate_positions(&rest, &[&rec], &[&omega], &DynamicOptions::default()).unwrap();
    for (s, sensor) in cal.sensors.iter().enumerate() {
        let got = sensor.shift.unwrap().map(|e| e.value);
        let err = (Vec3::from(got) - shifts[s]).norm();
        eprintln!("s{s}: {:?} error {:.2e} m", got, err);
        assert!(err < 1e-6, "s{s}: {err:e}");
    }
}
