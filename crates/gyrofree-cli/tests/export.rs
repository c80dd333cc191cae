//! `gyrofree export` as a user calls it, on closed-form kinematics: a rotation about a fixed
//! axis n (so the body-frame ω = θ̇ n and α = θ̈ n whatever the orientation) after 20 ms at rest,
//! and a translation pulse a_s(t) in space, the specific force written as Qᵀ(a_s − g). The
//! files are read back by their fixed columns (LS-DYNA), their data lines (Abaqus) and their
//! bytes (MAT-file; scipy reads it in the Python tests) and compared with the closed form.

mod common;
use common::*;

use std::f64::consts::PI;
use std::path::Path;

const G: f64 = 9.80665;
const RATE: f64 = 10_000.0;
const REST: f64 = 0.02;
const PULSE: f64 = 0.015;

/// The closed-form motion at `t`: (ω, α, q = [w, x, y, z], a_s in space).
fn motion(t: f64, start: f64) -> ([f64; 3], [f64; 3], [f64; 4], [f64; 3]) {
    let n = [1.0 / 3.0, 2.0 / 3.0, -2.0 / 3.0];
    let amp = 1.2; // rad turned
    let b = [300.0, -150.0, 200.0]; // m/s² peak of the space acceleration
    let tau = ((t - start) / PULSE).clamp(0.0, 1.0);
    let on = t >= start && t <= start + PULSE;
    let theta = amp * (1.0 - (PI * tau).cos()) / 2.0;
    let (rate, acc) = if on {
        (
            amp * PI / (2.0 * PULSE) * (PI * tau).sin(),
            amp * PI * PI / (2.0 * PULSE * PULSE) * (PI * tau).cos(),
        )
    } else {
        (0.0, 0.0)
    };
    let s = if on { (PI * tau).sin().powi(2) } else { 0.0 };
    let (c, sn) = ((theta / 2.0).cos(), (theta / 2.0).sin());
    (
        n.map(|x| x * rate),
        n.map(|x| x * acc),
        [c, sn * n[0], sn * n[1], sn * n[2]],
        b.map(|x| x * s),
    )
}

/// Rᵀ v for the rotation of unit quaternion q (body → space): space to body.
fn to_body(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let r = [
        [
            w * w + x * x - y * y - z * z,
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            w * w - x * x + y * y - z * z,
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            w * w - x * x - y * y + z * z,
        ],
    ];
    std::array::from_fn(|j| (0..3).map(|i| r[i][j] * v[i]).sum())
}

struct Truth {
    t: Vec<f64>,
    omega: Vec<[f64; 3]>,
    alpha: Vec<[f64; 3]>,
    /// Acceleration without gravity, body frame.
    acc: Vec<[f64; 3]>,
    /// The same in space (the axes of the first sample).
    acc_space: Vec<[f64; 3]>,
}

/// Writes the kinematics file of the closed-form motion (impact at `start`) and returns it.
fn write_kinematics(path: &Path, start: f64) -> Truth {
    let n = (0.08 * RATE) as usize + 1;
    let mut text = String::from(
        "t,omega_x,omega_y,omega_z,alpha_x,alpha_y,alpha_z,q_w,q_x,q_y,q_z,acc_x,acc_y,acc_z,acc_mag\n",
    );
    let mut truth = Truth {
        t: vec![],
        omega: vec![],
        alpha: vec![],
        acc: vec![],
        acc_space: vec![],
    };
    for k in 0..n {
        let t = k as f64 / RATE;
        let (w, a, q, a_s) = motion(t, start);
        let f = to_body(q, [a_s[0], a_s[1], a_s[2] + G]);
        let mag = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        let row: Vec<String> = [t]
            .iter()
            .chain(&w)
            .chain(&a)
            .chain(&q)
            .chain(&f)
            .chain(&[mag])
            .map(|x| format!("{x:?}"))
            .collect();
        text.push_str(&row.join(","));
        text.push('\n');
        truth.t.push(t);
        truth.omega.push(w);
        truth.alpha.push(a);
        truth.acc.push(to_body(q, a_s));
        truth.acc_space.push(a_s);
    }
    std::fs::write(path, text).unwrap();
    truth
}

/// The curves of an LS-DYNA deck by their fixed columns: LCID → (abscissae, ordinates); and the
/// `*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL` cards as (pid, dof, vad, lcid).
type Curves = std::collections::BTreeMap<u64, (Vec<f64>, Vec<f64>)>;
fn read_deck(text: &str) -> (Curves, Vec<[u64; 4]>) {
    let mut curves = Curves::new();
    let mut cards = Vec::new();
    let mut keyword = "";
    let mut first_card = false;
    let mut lcid = 0;
    let field =
        |l: &str, a: usize, b: usize| l.get(a..b.min(l.len())).unwrap_or("").trim().to_owned();
    for line in text.lines() {
        assert!(
            line.len() <= 80 || line.starts_with('$'),
            "a card over 80 columns: {line}"
        );
        if line.starts_with('$') {
            continue;
        }
        if line.starts_with('*') {
            keyword = if line.starts_with("*DEFINE_CURVE") {
                "curve"
            } else if line.starts_with("*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL") {
                "boundary"
            } else {
                ""
            };
            first_card = true;
            continue;
        }
        match keyword {
            "curve" if first_card => {
                lcid = field(line, 0, 10).parse().unwrap();
                curves.insert(lcid, (vec![], vec![]));
                first_card = false;
            }
            "curve" => {
                let c = curves.get_mut(&lcid).unwrap();
                c.0.push(field(line, 0, 20).parse().unwrap());
                c.1.push(field(line, 20, 40).parse().unwrap());
            }
            "boundary" => {
                cards.push(std::array::from_fn(|i| {
                    field(line, 10 * i, 10 * i + 10).parse().unwrap()
                }));
            }
            _ => {}
        }
    }
    (curves, cards)
}

/// The largest difference between `got` and `want` over the peak of `want`.
fn relative(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let peak = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max)
        / peak
}

fn export(args: &[&str]) -> std::process::Output {
    let mut full = vec!["export"];
    full.extend(args);
    run(&full)
}

/// LS-DYNA in mm-ms-kg with `--axes=-y,x,z`, `--part` and `--first-curve`: DOF 5, 6, 7 velocity
/// curves equal ω in rad/ms at t in ms and DOF 1, 2, 3 acceleration curves the gravity-free
/// acceleration in mm/ms², each to 1e-9 of its peak, in the output frame.
#[test]
fn lsdyna_curves_are_the_closed_form_motion() {
    let d = tmp("lsdyna");
    let kin = d.join("k.csv");
    let truth = write_kinematics(&kin, REST);
    let out = d.join("head.k");
    let o = export(&[
        s(&kin),
        "--to",
        "lsdyna",
        "--out",
        s(&out),
        "--units",
        "mm-ms-kg",
        "--axes=-y,x,z",
        "--part",
        "7",
        "--first-curve",
        "2001",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("*KEYWORD\n") && text.ends_with("*END\n"));
    for w in ["frame:", "mm-ms-kg", "source:", "k.csv", "gravity: removed"] {
        assert!(text.contains(w), "the header lacks {w:?}");
    }
    let (curves, cards) = read_deck(&text);
    assert_eq!(
        cards,
        vec![
            [7, 5, 0, 2001],
            [7, 6, 0, 2002],
            [7, 7, 0, 2003],
            [7, 1, 1, 2004],
            [7, 2, 1, 2005],
            [7, 3, 1, 2006]
        ]
    );
    // Output x = −input y, y = input x, z = input z.
    let map = |v: [f64; 3]| [-v[1], v[0], v[2]];
    let t_ms: Vec<f64> = truth.t.iter().map(|t| t * 1e3).collect();
    for axis in 0..3 {
        let (a, o) = &curves[&(2001 + axis as u64)];
        assert!(relative(a, &t_ms) < 1e-12);
        let w: Vec<f64> = truth.omega.iter().map(|w| map(*w)[axis] / 1e3).collect();
        assert!(relative(o, &w) < 1e-9, "ω axis {axis}: {}", relative(o, &w));
        let (_, o) = &curves[&(2004 + axis as u64)];
        let acc: Vec<f64> = truth.acc.iter().map(|a| map(*a)[axis] * 1e-3).collect();
        assert!(
            relative(o, &acc) < 1e-9,
            "acceleration axis {axis}: {}",
            relative(o, &acc)
        );
    }
    // Rotations as acceleration: VAD 1, α in rad/ms²; m-s-kg: SI.
    let o = export(&[
        s(&kin),
        "--to",
        "lsdyna",
        "--out",
        s(&out),
        "--rotation",
        "acceleration",
        "--no-translation",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (curves, cards) = read_deck(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(
        cards,
        vec![[1, 5, 1, 1001], [1, 6, 1, 1002], [1, 7, 1, 1003]]
    );
    for axis in 0..3 {
        let al: Vec<f64> = truth.alpha.iter().map(|a| a[axis]).collect();
        assert!(relative(&curves[&(1001 + axis as u64)].1, &al) < 1e-9);
    }
}

/// The Abaqus input: one amplitude per DOF equal to ω (rad/s) and the acceleration (m/s²), and
/// `*BOUNDARY` lines on `--node`; with `--units mm-s-t` the translations in mm/s².
#[test]
fn abaqus_amplitudes_are_the_closed_form_motion() {
    let d = tmp("abaqus");
    let kin = d.join("k.csv");
    let truth = write_kinematics(&kin, REST);
    let out = d.join("head.inp");
    let o = export(&[
        s(&kin),
        "--to",
        "abaqus",
        "--out",
        s(&out),
        "--units",
        "mm-s-t",
        "--node",
        "SKULL_REF",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut amps: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
    let mut current = None;
    let mut boundaries = Vec::new();
    let mut last_boundary = String::new();
    for line in text.lines() {
        assert!(
            line.len() <= 256 || line.starts_with("**"),
            "line over 256 characters"
        );
        if line.starts_with("**") {
            continue;
        }
        if let Some(rest) = line.strip_prefix("*AMPLITUDE, NAME=") {
            let name = rest.split(',').next().unwrap().to_owned();
            amps.insert(name.clone(), vec![]);
            current = Some(name);
        } else if line.starts_with("*BOUNDARY") {
            current = None;
            last_boundary = line.to_owned();
        } else if let Some(name) = &current {
            amps.get_mut(name)
                .unwrap()
                .extend(line.split(',').map(|x| x.trim().parse::<f64>().unwrap()));
        } else {
            boundaries.push(format!("{last_boundary} | {line}"));
        }
    }
    assert_eq!(amps.len(), 6);
    for (axis, name) in ["X", "Y", "Z"].iter().enumerate() {
        let pairs = &amps[&format!("GYROFREE_OMEGA_{name}")];
        let t: Vec<f64> = pairs.iter().step_by(2).copied().collect();
        let v: Vec<f64> = pairs.iter().skip(1).step_by(2).copied().collect();
        assert_eq!(t, truth.t);
        let w: Vec<f64> = truth.omega.iter().map(|w| w[axis]).collect();
        assert!(relative(&v, &w) < 1e-12);
        let pairs = &amps[&format!("GYROFREE_ACC_{name}")];
        let v: Vec<f64> = pairs.iter().skip(1).step_by(2).copied().collect();
        let a: Vec<f64> = truth.acc.iter().map(|a| a[axis] * 1e3).collect();
        assert!(relative(&v, &a) < 1e-9, "{}", relative(&v, &a));
    }
    assert!(
        boundaries.contains(
            &"*BOUNDARY, TYPE=VELOCITY, AMPLITUDE=GYROFREE_OMEGA_X | SKULL_REF, 4, 4, 1.0"
                .to_owned()
        ),
        "{boundaries:?}"
    );
    assert!(
        boundaries.contains(
            &"*BOUNDARY, TYPE=ACCELERATION, AMPLITUDE=GYROFREE_ACC_Z | SKULL_REF, 3, 3, 1.0"
                .to_owned()
        ),
        "{boundaries:?}"
    );
    // The head turns far here: the fixed axes of Abaqus's boundary conditions are said, with
    // the largest turn of the closed form (2 acos |q_w| over the record; 68.8 deg).
    let turn = truth
        .t
        .iter()
        .map(|&t| {
            let q = motion(t, REST).2;
            2.0 * q[0].abs().min(1.0).acos().to_degrees()
        })
        .fold(0.0, f64::max);
    assert!(turn > 30.0, "{turn}");
    assert!(
        stderr(&o).contains(&format!("turns up to {turn:.1} deg")),
        "{turn:.2}: {}",
        stderr(&o)
    );
}

/// Little-endian u32 at `at`.
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// The MAT-file of two records, walked by its level-5 layout: the header, the struct `impact`
/// 1 × 2 with its four field names, each element's fields of T × 1 and T × 3 doubles equal to the
/// input (lin_acc_CG in g), then `gyrofree_info`; every element's size matches its bytes.
#[test]
fn mat_file_holds_both_records_in_order() {
    let d = tmp("mat");
    let (k1, k2) = (d.join("a.csv"), d.join("b.csv"));
    let t1 = write_kinematics(&k1, REST);
    let t2 = write_kinematics(&k2, 0.03);
    let out = d.join("impacts.mat");
    let o = export(&[s(&k1), s(&k2), "--to", "mat", "--out", s(&out)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let b = std::fs::read(&out).unwrap();
    assert!(b.starts_with(b"MATLAB 5.0 MAT-file"));
    assert_eq!(&b[124..128], &[0, 1, b'I', b'M']);
    // The struct: miMATRIX, flags class 2, dims 1 × 2, name "impact".
    assert_eq!(u32_at(&b, 128), 14);
    let size = u32_at(&b, 132) as usize;
    assert_eq!(u32_at(&b, 136 + 8) & 0xff, 2);
    assert_eq!((u32_at(&b, 136 + 24), u32_at(&b, 136 + 28)), (1, 2));
    assert_eq!(&b[136 + 40..136 + 46], b"impact");
    let mut at = 136 + 48;
    assert_eq!(u32_at(&b, at), (4 << 16) | 5);
    assert_eq!(u32_at(&b, at + 4), 32);
    at += 8;
    let names_len = u32_at(&b, at + 4) as usize;
    let names: Vec<String> = b[at + 8..at + 8 + names_len]
        .chunks(32)
        .map(|c| String::from_utf8_lossy(c).trim_end_matches('\0').to_owned())
        .collect();
    assert_eq!(names, ["t", "ang_vel", "ang_acc", "lin_acc_CG"]);
    at += 8 + names_len;
    for truth in [&t1, &t2] {
        let n = truth.t.len();
        let columns: [Vec<Vec<f64>>; 4] = [
            vec![truth.t.clone()],
            (0..3)
                .map(|i| truth.omega.iter().map(|w| w[i]).collect())
                .collect(),
            (0..3)
                .map(|i| truth.alpha.iter().map(|w| w[i]).collect())
                .collect(),
            (0..3)
                .map(|i| truth.acc.iter().map(|w| w[i] / G).collect())
                .collect(),
        ];
        for cols in &columns {
            assert_eq!(u32_at(&b, at), 14);
            let el = u32_at(&b, at + 4) as usize;
            assert_eq!(u32_at(&b, at + 8 + 8) & 0xff, 6, "a double matrix");
            assert_eq!(
                (
                    u32_at(&b, at + 8 + 24) as usize,
                    u32_at(&b, at + 8 + 28) as usize
                ),
                (n, cols.len())
            );
            let data = at + 8 + 40 + 8;
            assert_eq!(u32_at(&b, data - 8), 9);
            assert_eq!(u32_at(&b, data - 4) as usize, 8 * n * cols.len());
            let got: Vec<f64> = b[data..data + 8 * n * cols.len()]
                .chunks(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect();
            let want: Vec<f64> = cols.concat();
            assert!(relative(&got, &want) < 1e-12);
            at += 8 + el;
        }
    }
    assert_eq!(at, 136 + size, "the struct's size is its bytes");
    assert_eq!(&b[at + 8 + 40..at + 8 + 53], b"gyrofree_info");
    assert_eq!(at + 8 + u32_at(&b, at + 4) as usize, b.len());
}

/// The SAE J211 head frame from `--array`'s `anatomical_from_body`, then `--axes`.
#[test]
fn the_array_frame_and_the_axis_map_compose() {
    let d = tmp("frame");
    let kin = d.join("k.csv");
    let truth = write_kinematics(&kin, REST);
    let mut spec: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("arrays/mouthguard-tetra.json")).unwrap(),
    )
    .unwrap();
    // 90° about z: anatomical x = body y, y = −body x.
    spec["anatomical_from_body"] = serde_json::json!([[0, 1, 0], [-1, 0, 0], [0, 0, 1]]);
    let array = d.join("a.json");
    std::fs::write(&array, spec.to_string()).unwrap();
    let out = d.join("h.k");
    let o = export(&[
        s(&kin),
        "--to",
        "lsdyna",
        "--out",
        s(&out),
        "--array",
        s(&array),
        "--axes=z,x,y",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("SAE J211 head frame"));
    let (curves, _) = read_deck(&text);
    // anatomical = (y, −x, z); mapped: output x = anat z, y = anat x, z = anat y.
    let frame = |v: [f64; 3]| [v[2], v[1], -v[0]];
    for axis in 0..3 {
        let w: Vec<f64> = truth.omega.iter().map(|w| frame(*w)[axis]).collect();
        assert!(relative(&curves[&(1001 + axis as u64)].1, &w) < 1e-9);
        let a: Vec<f64> = truth.acc.iter().map(|a| frame(*a)[axis]).collect();
        assert!(relative(&curves[&(1004 + axis as u64)].1, &a) < 1e-9);
    }
}

/// Bad input: exit 2, one line naming what is wrong, nothing written.
#[test]
fn bad_exports_write_nothing() {
    let d = tmp("bad");
    let kin = d.join("k.csv");
    write_kinematics(&kin, REST);
    let moving = d.join("m.csv");
    write_kinematics(&moving, 0.0);
    let out = d.join("o.k");
    for (args, want) in [
        (
            vec![s(&kin), "--to", "nastran", "--out", s(&out)],
            "nastran",
        ),
        (
            vec![
                s(&kin),
                "--to",
                "lsdyna",
                "--units",
                "in-s-lbf",
                "--out",
                s(&out),
            ],
            "in-s-lbf",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--axes=x,x,z", "--out", s(&out)],
            "not a signed permutation",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--axes=x,y", "--out", s(&out)],
            "three signed axes",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--axes=x,y,w", "--out", s(&out)],
            "one of x, y, z",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--axes=-x,y,z", "--out", s(&out)],
            "mirror",
        ),
        (
            vec![
                s(&kin),
                "--to",
                "lsdyna",
                "--rotation",
                "displacement",
                "--out",
                s(&out),
            ],
            "displacement",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--part", "0", "--out", s(&out)],
            "--part",
        ),
        (
            vec![s(&kin), "--to", "abaqus", "--node", "A B", "--out", s(&out)],
            "--node",
        ),
        (
            vec![s(&kin), "--to", "lsdyna", "--out", s(&kin)],
            "refusing to overwrite",
        ),
        (
            vec![s(&kin), s(&moving), "--to", "lsdyna", "--out", s(&out)],
            "one record",
        ),
        (
            vec![s(&moving), "--to", "lsdyna", "--out", s(&out)],
            "--no-translation",
        ),
        (vec![s(&moving), "--to", "mat", "--out", s(&out)], "at rest"),
    ] {
        let o = export(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err:?} lacks {want:?}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let kept = std::fs::read_to_string(&kin).unwrap();
    assert!(kept.starts_with("t,omega_x"), "the input was touched");
    // The moving record exports its rotations with --no-translation.
    let o = export(&[
        s(&moving),
        "--to",
        "lsdyna",
        "--no-translation",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (curves, cards) = read_deck(&std::fs::read_to_string(&out).unwrap());
    assert_eq!((curves.len(), cards.len()), (3, 3));
}

/// `--fixed-axes`: components along the axes of the first sample. About a fixed axis n the
/// turning and fixed components of ω and α agree (Q n = n), while the acceleration becomes the
/// closed form's space acceleration; LS-DYNA gets `*BOUNDARY_PRESCRIBED_MOTION_RIGID`, and Abaqus
/// no warning about its fixed axes.
#[test]
fn fixed_axes_give_the_space_components() {
    let d = tmp("fixed");
    let kin = d.join("k.csv");
    let truth = write_kinematics(&kin, REST);
    let out = d.join("h.k");
    let o = export(&[s(&kin), "--to", "lsdyna", "--out", s(&out), "--fixed-axes"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        text.matches("\n*BOUNDARY_PRESCRIBED_MOTION_RIGID\n")
            .count(),
        6
    );
    assert!(!text.contains("\n*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL\n"));
    assert!(text.contains("fixed in space"));
    // The reader follows either keyword.
    let (curves, _) = read_deck(&text.replace(
        "\n*BOUNDARY_PRESCRIBED_MOTION_RIGID\n",
        "\n*BOUNDARY_PRESCRIBED_MOTION_RIGID_LOCAL\n",
    ));
    for axis in 0..3 {
        let w: Vec<f64> = truth.omega.iter().map(|w| w[axis]).collect();
        assert!(relative(&curves[&(1001 + axis as u64)].1, &w) < 1e-9);
        let a: Vec<f64> = truth.acc_space.iter().map(|a| a[axis]).collect();
        let got = &curves[&(1004 + axis as u64)].1;
        assert!(
            relative(got, &a) < 1e-9,
            "axis {axis}: {}",
            relative(got, &a)
        );
        // Not the turning components: the head turns 69 degrees.
        let body: Vec<f64> = truth.acc.iter().map(|a| a[axis]).collect();
        assert!(relative(got, &body) > 0.05);
    }
    let o = export(&[s(&kin), "--to", "abaqus", "--out", s(&out), "--fixed-axes"]);
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
}
