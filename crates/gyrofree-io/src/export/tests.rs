//! The export writers' pieces: the fixed-column numbers, the axis maps, the options.

use super::lsdyna::push_point;
use super::*;

/// Every number of a curve fits its 20 columns and reads back within 5e-13 relative (5e-12
/// with a three-digit exponent), across
/// magnitudes, signs and the edges of the fast path (1e±99, 9.9999…, zero, subnormals).
#[test]
fn curve_points_fit_their_columns_and_read_back() {
    let mut values = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        9.999_999_999_999_5,
        9.999_999_999_999_4,
        0.999_999_999_999_95,
        1e-99,
        9.99e-100,
        1e99,
        1.5e99,
        -1.234_567_890_123_456_7e-300,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        123_456_789.012_345_67,
        -0.000_123_456_789_012_345,
    ];
    let mut s = 0x9e37_79b9_7f4a_7c15u64;
    for _ in 0..200_000 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        let mantissa = (s >> 11) as f64 / (1u64 << 53) as f64 * 10.0;
        let exponent = ((s >> 3) % 240) as i32 - 120;
        let sign = if s & 1 == 0 { 1.0 } else { -1.0 };
        values.push(sign * mantissa * 10f64.powi(exponent));
    }
    let mut scratch = String::new();
    for x in values {
        let mut out = String::new();
        push_point(&mut out, x, &mut scratch);
        assert_eq!(out.len(), 20, "{x:e} as {out:?}");
        assert!(out.starts_with(' ') || x < 0.0, "{out:?}");
        let back: f64 = out.trim().parse().unwrap();
        // 13 significant digits, 12 where the exponent takes three.
        let tolerance = if x.abs() < f64::MIN_POSITIVE {
            1e-320
        } else if (9.999_999_999_999_5e-100..9.999_999_999_999_5e99).contains(&x.abs()) {
            5.01e-13 * x.abs()
        } else {
            5.01e-12 * x.abs()
        };
        assert!((back - x).abs() <= tolerance, "{x:e} as {out:?}");
        assert!(back.is_sign_negative() == x.is_sign_negative() || x == 0.0);
    }
}

#[test]
fn axis_maps_are_signed_permutations_without_mirrors() {
    let m: AxisMap = "-y,x,z".parse().unwrap();
    let v = m.matrix() * gyrofree_so3::Vec3::new(1.0, 2.0, 3.0);
    assert_eq!(v, gyrofree_so3::Vec3::new(-2.0, 1.0, 3.0));
    assert_eq!(m.text(), "-y,x,z");
    assert!(" +X , Y ,z".parse::<AxisMap>().unwrap().is_identity());
    for (bad, want) in [
        ("x,y", "three signed axes"),
        ("x,y,z,x", "three signed axes"),
        ("x,x,z", "twice"),
        ("x,y,q", "one of x, y, z"),
        ("--x,y,z", "one of x, y, z"),
        ("", "three signed axes"),
        ("-x,y,z", "mirror"),
        ("y,x,z", "mirror"),
    ] {
        let e = bad.parse::<AxisMap>().unwrap_err();
        assert_eq!(e.option, "axes");
        assert!(e.message.contains(want), "{bad:?}: {}", e.message);
    }
}

#[test]
fn options_name_what_is_wrong() {
    assert_eq!("mm-ms-kg".parse::<Units>().unwrap(), Units::MmMsKg);
    assert_eq!("mat".parse::<ExportTarget>().unwrap(), ExportTarget::Mat);
    assert_eq!(
        "acceleration".parse::<RotationAs>().unwrap(),
        RotationAs::Acceleration
    );
    assert_eq!("MM-MS-KG".parse::<Units>().unwrap_err().option, "units");
    assert_eq!("LS-DYNA".parse::<ExportTarget>().unwrap_err().option, "to");
    let ok = ExportOptions::default();
    assert!(ok.validate().is_ok());
    for (o, option) in [
        (
            ExportOptions {
                part: 0,
                ..ok.clone()
            },
            "part",
        ),
        (
            ExportOptions {
                part: 1 << 40,
                ..ok.clone()
            },
            "part",
        ),
        (
            ExportOptions {
                first_curve: i32::MAX as u64 - 2,
                ..ok.clone()
            },
            "first_curve",
        ),
        (
            ExportOptions {
                node: String::new(),
                ..ok.clone()
            },
            "node",
        ),
        (
            ExportOptions {
                node: "A,B".into(),
                ..ok.clone()
            },
            "node",
        ),
        (
            ExportOptions {
                node: "_X".into(),
                ..ok.clone()
            },
            "node",
        ),
    ] {
        assert_eq!(o.validate().unwrap_err().option, option);
    }
    // Units: mm-ms-kg scales ω by 1e-3, α by 1e-6, acceleration by 1e-3.
    let s = Units::MmMsKg.scales();
    assert_eq!((s.t, s.omega, s.alpha, s.acc), (1e3, 1e-3, 1e-6, 1e-3));
    let s = Units::MmST.scales();
    assert_eq!((s.t, s.omega, s.alpha, s.acc), (1.0, 1.0, 1.0, 1e3));
}

/// What no model can take is refused before anything is written: no record, a non-finite value,
/// times not increasing, two records for LS-DYNA, a value that overflows once scaled.
#[test]
fn bad_motions_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o.k");
    let v = gyrofree_so3::Vec3::new(1.0, 2.0, 3.0);
    let good = PrescribedMotion {
        t: vec![0.0, 0.001],
        omega: vec![v, v],
        alpha: vec![v, v],
        acc: Some(vec![v, v]),
        gravity: Some(v),
        frame: "f".into(),
        max_turn: 0.0,
        source: None,
        fixed_axes: false,
    };
    let options = ExportOptions::default();
    assert!(write_export(&out, std::slice::from_ref(&good), &options).is_ok());
    std::fs::remove_file(&out).unwrap();
    let mut nan = good.clone();
    nan.alpha[1].y = f64::NAN;
    let mut back = good.clone();
    back.t[1] = 0.0;
    let mut huge = good.clone();
    huge.acc.as_mut().unwrap()[0].x = 1e308;
    let mm = ExportOptions {
        units: Units::MmST,
        ..options.clone()
    };
    for (motions, o, want) in [
        (vec![], &options, "no record"),
        (vec![nan], &options, "not finite"),
        (vec![back], &options, "does not follow"),
        (vec![good.clone(), good.clone()], &options, "one record"),
        (vec![huge], &mm, "overflows"),
    ] {
        let e = write_export(&out, &motions, o).unwrap_err().to_string();
        assert!(e.contains(want) && e.contains("nothing was written"), "{e}");
        assert!(!out.exists());
    }
}
