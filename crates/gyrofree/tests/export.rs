//! Gravity at rest (`rest_gravity`, the check `field --gravity-removed` and `export` share) and
//! the motion to export (`prescribed_motion`) on records made here: noisy and biased records at
//! rest are accepted, free fall and motion in the window refused, bad records named.

use gyrofree::record::STANDARD_GRAVITY as G;
use gyrofree::so3::{Mat3, Vec3};
use gyrofree::{Error, Kinematics, MotionOptions, prescribed_motion, rest_gravity};

const ROTATIONS_ONLY: MotionOptions = MotionOptions {
    translation: false,
    fixed_axes: false,
};

/// 40 ms at 20 kHz with the specific force `f(t)` plus uniform noise of `noise` m/s² (±√3 σ),
/// the body not turning.
fn record(noise: f64, f: impl Fn(f64) -> Vec3) -> Kinematics {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut u = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 12f64.sqrt()
    };
    let t: Vec<f64> = (0..800).map(|i| i as f64 / 20_000.0).collect();
    let acc = t
        .iter()
        .map(|&t| f(t) + noise * Vec3::new(u(), u(), u()))
        .collect();
    Kinematics {
        omega: vec![Vec3::zeros(); t.len()],
        alpha: vec![Vec3::zeros(); t.len()],
        orientation: vec![[1.0, 0.0, 0.0, 0.0]; t.len()],
        acc,
        t,
        ..Kinematics::default()
    }
}

#[test]
fn noisy_and_biased_records_at_rest_give_gravity() {
    // A mouthguard's reference point: several m/s² of noise per sample.
    let k = record(3.0, |_| Vec3::new(0.0, 0.0, G));
    let g = rest_gravity(&k).unwrap();
    assert!((g - Vec3::new(0.0, 0.0, -G)).norm() < 0.5, "{g}");
    // A biased triad at rest: its own mean is gravity, whatever the bias.
    let biased = Vec3::new(0.3, -0.2, 9.5);
    let k = record(0.0, |_| biased);
    assert!((rest_gravity(&k).unwrap() + biased).norm() < 1e-12);
    // Removed: the acceleration at rest is zero, in any output frame.
    let turn = Mat3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    let m = prescribed_motion(&k, &turn, "f", &MotionOptions::default()).unwrap();
    assert!(m.acc.unwrap().iter().all(|a| a.norm() < 1e-12));
    assert!((m.gravity.unwrap() + biased).norm() < 1e-12);
}

#[test]
fn free_fall_and_motion_in_the_window_are_not_rest() {
    for (what, k) in [
        ("free fall", record(0.5, |_| Vec3::zeros())),
        (
            "biased free fall",
            record(0.5, |_| Vec3::new(0.0, 1.2, 0.3)),
        ),
        (
            "a 30 m/s² pulse at 5 ms",
            record(0.5, |t| {
                let pulse = if (0.004..0.006).contains(&t) {
                    30.0
                } else {
                    0.0
                };
                Vec3::new(pulse, 0.0, G)
            }),
        ),
        (
            "upside down and moving",
            record(0.5, |t| Vec3::new(0.0, 0.0, -G + 400.0 * t)),
        ),
    ] {
        match rest_gravity(&k) {
            Err(Error::NotAtRest { .. }) => {}
            other => panic!("{what}: {other:?}"),
        }
        assert!(prescribed_motion(&k, &Mat3::identity(), "f", &MotionOptions::default()).is_err());
        // Rotations only need no rest.
        assert!(prescribed_motion(&k, &Mat3::identity(), "f", &ROTATIONS_ONLY).is_ok());
    }
}

#[test]
fn records_that_cannot_be_exported_are_named() {
    let mut k = record(0.0, |_| Vec3::new(0.0, 0.0, G));
    k.source = Some("k.csv".into());
    let mut short = k.clone();
    short.alpha.pop();
    let e =
        prescribed_motion(&short, &Mat3::identity(), "f", &MotionOptions::default()).unwrap_err();
    assert!(
        e.to_string().contains("k.csv") && e.to_string().contains("alpha"),
        "{e}"
    );
    let mut nan = k.clone();
    nan.omega[7].y = f64::NAN;
    let e = prescribed_motion(&nan, &Mat3::identity(), "f", &ROTATIONS_ONLY).unwrap_err();
    assert!(
        matches!(e, Error::NonFinite { .. }) && e.to_string().contains("k.csv"),
        "{e}"
    );
    let empty = Kinematics::default();
    assert!(matches!(
        prescribed_motion(&empty, &Mat3::identity(), "f", &ROTATIONS_ONLY),
        Err(Error::EmptyRecord { .. })
    ));
}
