//! Unit tests of the ISO-MME reader and writer.

use super::read::{si_values, times};
use super::*;

#[test]
fn units_as_tools_write_them() {
    for u in [
        "m/s**2", "m/s^2", "m/s2", "m / s2", "M/S**2", "m/sec^2", "m/s²",
    ] {
        assert_eq!(unit(u), Some((Dimension::Acceleration, 1.0)), "{u}");
    }
    for u in ["g", "g0", "gn", "G"] {
        assert_eq!(unit(u), Some((Dimension::Acceleration, 9.80665)), "{u}");
    }
    assert_eq!(unit("rad/s"), Some((Dimension::AngularVelocity, 1.0)));
    let deg = std::f64::consts::PI / 180.0;
    assert_eq!(unit("deg/s"), Some((Dimension::AngularVelocity, deg)));
    assert_eq!(unit("°/s"), Some((Dimension::AngularVelocity, deg)));
    for u in ["rad/s**2", "rad/s^2", "rad / s2"] {
        assert_eq!(unit(u), Some((Dimension::AngularAcceleration, 1.0)), "{u}");
    }
    assert_eq!(
        unit("deg/s**2"),
        Some((Dimension::AngularAcceleration, deg))
    );
    assert_eq!(unit("N"), None);
    assert_eq!(unit(""), None);
}

#[test]
fn keys_and_data_lines() {
    let text = "Channel code   :11HEAD0000H3ACXA\r\nUnit :m/s**2\r\n\r\nComment : a : b\r\n0.5\r\nNOVALUE\r\n";
    let (keys, data) = parse_keys(text, true);
    assert_eq!(keys.len(), 3);
    assert_eq!(keys[0].value, "11HEAD0000H3ACXA");
    assert_eq!(keys[2].key, "Comment");
    assert_eq!(keys[2].value, "a : b");
    assert_eq!(keys[2].line, 4);
    assert_eq!(data, Some(5));
    assert_eq!(find(&keys, "channel   CODE").unwrap().line, 1);
}

#[test]
fn windows_1252_and_bom() {
    assert_eq!(decode(b"Lab :Pr\xfcfstand"), "Lab :Prüfstand");
    assert_eq!(decode(b"\xEF\xBB\xBFLab :x"), "Lab :x");
    assert_eq!(decode("Lab :Süd".as_bytes()), "Lab :Süd");
    // 0x80 is the euro sign in Windows-1252 (undefined in ISO-8859-1).
    assert_eq!(decode(b"Cost :\x80"), "Cost :€");
}

#[test]
fn wildcards_match_one_code() {
    assert!(code_matches("??HEAD0000??AVX?", "11HEAD0000H3AVXA"));
    assert!(code_matches("11head0000h3avxa", "11HEAD0000H3AVXA"));
    assert!(!code_matches("??HEAD0000??AVX", "11HEAD0000H3AVXA"));
    assert!(!code_matches("??HEAD0000??AVY?", "11HEAD0000H3AVXA"));
    assert_eq!(class_letter(Some(180)), 'C');
    assert_eq!(class_letter(None), '0');
}

#[test]
fn explicit_times_from_the_reference_channel() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir_all(d.join("channel")).unwrap();
    std::fs::write(d.join("T.mme"), "Test number :T\n").unwrap();
    std::fs::write(
        d.join("channel/T.chn"),
        "Number of channels :2\nName of channel 001 :11HEAD0000H3ACXA / x\nName of channel 002 :11TIME0000000000 / time\n",
    )
    .unwrap();
    std::fs::write(
        d.join("channel/t.001"),
        "Channel code :11HEAD0000H3ACXA\r\nUnit :g\r\nReference channel :11TIME0000000000\r\nNumber of samples :3\r\n1\r\n2\r\n-3.5\r\n",
    )
    .unwrap();
    std::fs::write(
        d.join("channel/T.002"),
        "Channel code :11TIME0000000000\nUnit :ms\nTime of first sample :0\nSampling interval :1\n0\n0.5\n2\n",
    )
    .unwrap();
    let mut test = Test::open(d).unwrap();
    assert_eq!(test.channels.len(), 2);
    let mut ch = test.read_channel(0).unwrap();
    assert_eq!(ch.reference.as_deref(), Some("11TIME0000000000"));
    let t = times(&mut test, &ch, 3).unwrap();
    assert_eq!(t, vec![0.0, 0.5e-3, 2e-3]);
    assert_eq!(
        si_values(&mut ch, Dimension::Acceleration).unwrap()[2],
        -3.5 * 9.80665
    );
}

/// A zip entry of short lines that expands past the sample cap is refused naming the cap and the
/// line of the first value past it (a zip bomb never costs more than the cap's values).
#[test]
fn a_zip_entry_past_the_sample_cap_is_refused_naming_it() {
    use std::io::Write as _;
    let dir = tempfile::tempdir().unwrap();
    let zip_path = dir.path().join("bomb.zip");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&zip_path).unwrap());
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    z.start_file("T.mme", opts).unwrap();
    z.write_all(b"Data format edition number  :1.6\r\n")
        .unwrap();
    z.start_file("Channel/T.chn", opts).unwrap();
    z.write_all(
        b"Number of channels          :1\r\nName of channel 001         :11HEAD0000H3ACXA / x\r\n",
    )
    .unwrap();
    z.start_file("Channel/T.001", opts).unwrap();
    z.write_all(b"Channel code                :11HEAD0000H3ACXA\r\nUnit                        :g\r\nTime of first sample        :0\r\nSampling interval           :0.0001\r\n")
        .unwrap();
    let block = b"0\r\n".repeat(1 << 20);
    for _ in 0..=MAX_CHANNEL_SAMPLES >> 20 {
        z.write_all(&block).unwrap();
    }
    z.finish().unwrap();
    assert!(std::fs::metadata(&zip_path).unwrap().len() < 8 << 20);
    let mut test = Test::open(&zip_path).unwrap();
    let e = test.read_channel(0).unwrap_err().to_string();
    // Four header lines, so value number 2²⁴ + 1 stands on line 2²⁴ + 5.
    let line = format!("line {}", MAX_CHANNEL_SAMPLES + 5);
    assert!(
        e.contains("more than 16777216 samples") && e.contains("T.001") && e.contains(&line),
        "{e}"
    );
}

/// The writer's file names are the guard's: `NAME.mme`, then `channel_file_names`.
#[test]
fn the_writer_names_the_files_the_guard_checks() {
    let n = 3;
    let kin = Kinematics {
        t: (0..n).map(|i| i as f64 * 1e-3).collect(),
        omega: vec![Vec3::x(); n],
        alpha: vec![Vec3::y(); n],
        orientation: vec![[1.0, 0.0, 0.0, 0.0]; n],
        acc: vec![Vec3::z(); n],
        ..Kinematics::default()
    };
    let files = output_files("H", &kin, &Meta::default(), None).unwrap();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names[0], "H.mme");
    assert_eq!(
        names[1..],
        channel_file_names("H")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()[..]
    );
    assert_eq!(names.len(), 2 + OUTPUT_CHANNELS);
}

/// The accelerometer channels' `Channel frequency class` reaches the readings: one class for all
/// is the record's filter (a number or the ISO/TS 13499 letter); channels that differ, or a class
/// that is not J211's, draw a note naming the channels (the lowest class models them all).
#[test]
fn channel_frequency_classes_declare_the_filter() {
    let fixtures = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/isomme");
    let spec: gyrofree_array::ArraySpec = serde_json::from_str(
        &std::fs::read_to_string(fixtures.join("dummy-head-array.json")).unwrap(),
    )
    .unwrap();
    let geometry = ArrayGeometry::from_spec(&spec).unwrap();
    let read_with = |class: &dyn Fn(usize) -> &'static str| {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().join("dummy-head");
        std::fs::create_dir_all(d.join("Channel")).unwrap();
        std::fs::copy(fixtures.join("dummy-head/DUMMY.mme"), d.join("DUMMY.mme")).unwrap();
        for entry in std::fs::read_dir(fixtures.join("dummy-head/Channel")).unwrap() {
            let p = entry.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let bytes = std::fs::read(&p).unwrap();
            let number = name
                .rsplit('.')
                .next()
                .and_then(|e| e.parse::<usize>().ok());
            let out = match number {
                Some(i) => {
                    let text = String::from_utf8_lossy(&bytes).replace(
                        "Channel frequency class     :NOVALUE",
                        &format!("Channel frequency class     :{}", class(i)),
                    );
                    text.into_bytes()
                }
                None => bytes,
            };
            std::fs::write(d.join("Channel").join(&name), out).unwrap();
        }
        read_data(&d.join("DUMMY.mme"), &geometry).unwrap()
    };
    let plain = read_with(&|_| "NOVALUE");
    assert!(plain.filters().is_empty() && plain.notes().is_empty());
    let c180 = read_with(&|_| "180");
    assert_eq!(c180.filters(), &[180.0]);
    assert!(c180.notes().is_empty(), "{:?}", c180.notes());
    let letters = read_with(&|_| "B");
    assert_eq!(letters.filters(), &[600.0]);
    let mixed = read_with(&|i| if i == 2 { "1000" } else { "C" });
    assert_eq!(mixed.filters(), &[180.0]);
    assert_eq!(mixed.notes().len(), 1, "{:?}", mixed.notes());
    assert!(
        mixed.notes()[0].contains("differ in channel frequency class")
            && mixed.notes()[0].contains("1000"),
        "{}",
        mixed.notes()[0]
    );
    let odd = read_with(&|_| "X");
    assert!(odd.filters().is_empty());
    assert!(
        odd.notes()
            .iter()
            .all(|n| n.contains("not an SAE J211 class"))
    );
    assert!(!odd.notes().is_empty());
}
