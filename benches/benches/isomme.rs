//! Reading an ISO-MME test of 10⁶ samples × 12 channels against reading the same values as a
//! data CSV (issue "ISO-MME": within 1.5×), and as a DTS SLICEWare CSV export (issue "Read what
//! the lab's recorder wrote": within 1.3×), all through `gyrofree_io::read_data`, in one run.

use criterion::{Criterion, criterion_group, criterion_main};
use gyrofree::Kinematics;
use gyrofree_array::ArrayGeometry;
use gyrofree_so3::Vec3;
use std::hint::black_box;

const N: usize = 1_000_000;

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    // Twelve channels of smooth signals with noise-like digits, written by gyrofree's ISO-MME
    // writer (the AV, AA, AC × X, Y, Z, R channels of a kinematics record).
    let t: Vec<f64> = (0..N).map(|i| i as f64 * 5e-5).collect();
    let v = |k: f64| -> Vec<Vec3> {
        t.iter()
            .map(|&t| {
                Vec3::new(
                    (k * t).sin() * 30.0,
                    (k * t).cos() * 7.0,
                    (2.0 * k * t).sin(),
                )
            })
            .collect()
    };
    let kin = Kinematics {
        omega: v(31.0),
        alpha: v(57.0),
        acc: v(93.0),
        orientation: vec![[1.0, 0.0, 0.0, 0.0]; N],
        t: t.clone(),
        ..Kinematics::default()
    };
    // The files as the writer makes them, every channel's unit made an acceleration (the data
    // reader reads accelerations).
    let test = dir.path().join("BENCH.mme");
    let files = gyrofree_io::isomme::output_files(
        "BENCH",
        &kin,
        &gyrofree_io::isomme::Meta::default(),
        None,
    )
    .unwrap();
    std::fs::create_dir_all(dir.path().join("Channel")).unwrap();
    for (name, text) in files {
        let text = text
            .replace(":rad/s**2\n", ":m/s**2\n")
            .replace(":rad/s\n", ":m/s**2\n");
        std::fs::write(dir.path().join(name), text).unwrap();
    }
    // The same values as a data CSV, and the two arrays naming them.
    let codes: Vec<String> = ["AV", "AA", "AC"]
        .iter()
        .flat_map(|d| ["X", "Y", "Z", "R"].map(|x| format!("11HEAD000000{d}{x}0")))
        .collect();
    let csv = dir.path().join("bench.csv");
    let mut text = Vec::with_capacity(N * 13 * 22);
    text.extend_from_slice(b"t,");
    text.extend_from_slice(codes.join(",").as_bytes());
    text.push(b'\n');
    for s in 0..N {
        let mut row = vec![t[s]];
        for series in [&kin.omega, &kin.alpha, &kin.acc] {
            let w = series[s];
            row.extend([w.x, w.y, w.z, w.norm()]);
        }
        gyrofree_io::push_row(&mut text, &row);
    }
    // The same rows behind a DTS header block (units m/s^2, the channels named by their codes).
    let dts = dir.path().join("bench-dts.csv");
    let mut head = String::from("\u{feff}Headers,,\r\n");
    let per = |v: &str| [v; 12].join(",");
    head += &format!(
        "Test ID,{}\r\nSample Rate (Hz),{}\r\n",
        per("bench"),
        per("20000")
    );
    head += &format!("ISO Channel Code,{}\r\n", codes.join(","));
    head += &format!("Engineering Unit,{}\r\n", per("m/s^2 "));
    head += &format!("Software Filter (SAE Class),{}\r\n", per("NONE"));
    head += "Data Starts Here,,\r\nTime";
    for i in 0..12 {
        head += &format!(",Chan {i}:SN{i}");
    }
    head += "\r\n";
    let body_start = text.iter().position(|&b| b == b'\n').unwrap() + 1;
    let mut dts_text = head.into_bytes();
    dts_text.extend_from_slice(&text[body_start..]);
    std::fs::write(&dts, dts_text).unwrap();
    std::fs::write(&csv, text).unwrap();
    // Four triads whose 12 columns are the 12 channels (the geometry only has to be valid).
    let sensors: Vec<String> = (0..4)
        .map(|i| {
            let p = [[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05]][i];
            format!(
                r#"{{"name":"s{i}","position":[{},{},{}],"axes":[[1,0,0],[0,1,0],[0,0,1]],"columns":["{}","{}","{}"]}}"#,
                p[0], p[1], p[2], codes[3 * i], codes[3 * i + 1], codes[3 * i + 2]
            )
        })
        .collect();
    let array: ArrayGeometry = gyrofree_io::array_from_str(
        &format!(r#"{{"sensors":[{}]}}"#, sensors.join(",")),
        std::path::Path::new("bench-array.json"),
    )
    .unwrap();
    let mut g = c.benchmark_group("read_1e6_x12");
    g.sample_size(10);
    g.bench_function("data_csv", |b| {
        b.iter(|| black_box(gyrofree_io::read_data(&csv, &array).unwrap()))
    });
    g.bench_function("dts_export", |b| {
        b.iter(|| black_box(gyrofree_io::read_data(&dts, &array).unwrap()))
    });
    g.bench_function("isomme_test", |b| {
        b.iter(|| black_box(gyrofree_io::read_data(&test, &array).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
