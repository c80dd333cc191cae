//! Unit tests of the data reader and writer.

use super::blocks::read_data_blocks;
use super::*;
use gyrofree_so3::{Mat3, Vec3};

fn geometry() -> ArrayGeometry {
    let pos = [Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()];
    ArrayGeometry::triads("t", &pos, &[Mat3::identity(); 4], Vec3::zeros())
}

fn csv(rows: usize, crlf: bool) -> String {
    let g = geometry();
    let nl = if crlf { "\r\n" } else { "\n" };
    let mut s = format!("# a comment{nl}extra,t,{},more{nl}", g.columns().join(","));
    for i in 0..rows {
        if i % 7 == 3 {
            s.push_str(&format!("# comment in the data{nl}{nl}"));
        }
        let vals: Vec<String> = (0..12)
            .map(|k| format!("{}", i as f64 * 0.5 + k as f64))
            .collect();
        s.push_str(&format!(
            "x,{},{},not-a-number{nl}",
            i as f64 * 0.001,
            vals.join(",")
        ));
    }
    s
}

/// The one-pass row reader gives what the general path gives, value for value and error for
/// error, on rows of every form: numbers it reads and numbers it leaves to `str::parse`,
/// spaces, empty and extra fields, CR LF, a missing line end at the end.
#[test]
fn fast_rows_equal_the_general_path() {
    use rand_xoshiro::SplitMix64;
    use rand_xoshiro::rand_core::{Rng, SeedableRng};
    let header: Vec<String> = ["skip", "t", "a", "b", "c", "more"]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    let layout = DataLayout {
        path: Path::new("d.csv"),
        header: header.clone(),
        slot: vec![usize::MAX, 0, 1, 3, 2, usize::MAX],
        last_needed: 4,
        channels: 3,
        scales: vec![1.0; 3],
    };
    let forms: [&dyn Fn(f64) -> String; 12] = [
        &|x| format!("{x}"),
        &|x| format!("{x:e}"),
        &|x| format!("{x:.6e}"),
        &|x| format!("{x:.3E}"),
        &|x| format!("{x:+.4}"),
        &|x| format!(" {x:.2}"),
        &|x| format!("{x:.2} "),
        &|x| format!("{:.25}", x * 1e-9),
        &|_| "1e400".to_owned(),
        &|_| "0x1F".to_owned(),
        &|_| String::new(),
        &|x| format!("{x:.1}\t"),
    ];
    let mut rng = SplitMix64::seed_from_u64(7);
    let mut fast_taken = 0;
    for case in 0..20_000 {
        let mut fields: Vec<String> = Vec::new();
        let n_fields = 4 + (rng.next_u64() % 4) as usize; // 4..7: some rows too short
        for f in 0..n_fields {
            let x = (rng.next_u64() % 2_000_001) as f64 / 1000.0 - 1000.0;
            let form = rng.next_u64() % 40;
            let text = if f == 1 {
                format!("{}", case as f64 * 1e-3)
            } else if form < forms.len() as u64 {
                forms[form as usize](x)
            } else {
                format!("{x}")
            };
            fields.push(text);
        }
        let mut line = fields.join(",");
        let ending = ["\n", "\r\n", ""][(rng.next_u64() % 3) as usize];
        line.push_str(ending);
        let bytes = line.as_bytes();
        let mut fast_row = vec![f64::NAN; 4];
        let fast = layout.fast_row(bytes, 0, &mut fast_row);
        let mut general = vec![f64::NAN; 4];
        let body = strip_cr(bytes.strip_suffix(b"\n").unwrap_or(bytes));
        let want = layout.general_row(body, 9, &mut general);
        if let Some(next) = fast {
            fast_taken += 1;
            assert_eq!(next, bytes.len(), "{line:?}");
            assert!(want.is_ok(), "{line:?}: the general path says {want:?}");
            let bits = |r: &[f64]| r.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast_row), bits(&general), "{line:?}");
        }
        // Whole blocks: the fast and the general path together equal the general path alone.
        let mut p = Parsed::default();
        let parsed = layout
            .parse_into(bytes, 9, &mut p, f64::NEG_INFINITY)
            .map(|_| p);
        match (parsed, want) {
            (Ok(p), Ok(())) => {
                let mut got = p.t.clone();
                got.extend_from_slice(&p.values);
                let exp = general.clone();
                assert_eq!(
                    got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    exp.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    "{line:?}"
                );
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "{line:?}"),
            (a, b) => panic!("{line:?}: block {:?}, general {b:?}", a.map(|p| p.values)),
        }
    }
    assert!(fast_taken > 2_000, "fast path taken {fast_taken} times");
}

#[test]
fn every_block_size_reads_the_same() {
    let g = geometry();
    for crlf in [false, true] {
        let text = csv(200, crlf);
        let whole = read_data_blocks(
            text.as_bytes(),
            Path::new("d.csv"),
            &g,
            0,
            1 << 20,
            usize::MAX,
        )
        .unwrap();
        assert_eq!(whole.len(), 200);
        assert_eq!(whole.values()[12 * 5 + 3], 2.5 + 3.0);
        for block in [200usize, 333, 1024, 4096, 1 << 20] {
            for parallel_from in [usize::MAX, 1, 150, 700] {
                let r = read_data_blocks(
                    text.as_bytes(),
                    Path::new("d.csv"),
                    &g,
                    text.len(),
                    block,
                    parallel_from,
                )
                .unwrap();
                assert_eq!(r, whole, "block {block}, parallel from {parallel_from}");
            }
        }
    }
}

#[test]
fn errors_name_line_and_column_at_any_block_size() {
    let g = geometry();
    let base = csv(100, false);
    let lines: Vec<&str> = base.lines().collect();
    // Line numbers are 1-based; line 60 of the file is a data row.
    let target = 62;
    assert!(!lines[target - 1].starts_with('#') && !lines[target - 1].is_empty());
    let mutate = |f: &dyn Fn(&str) -> String| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| {
                if i + 1 == target {
                    f(l)
                } else {
                    (*l).to_owned()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let set = |i: usize, v: &'static str| {
        move |l: &str| {
            let mut f: Vec<&str> = l.split(',').collect();
            f[i] = v;
            f.join(",")
        }
    };
    let cases: Vec<(String, String)> = vec![
        (
            mutate(&set(2, "abc")),
            format!("line {target}, column \"s0_x\": cannot parse \"abc\""),
        ),
        (
            mutate(&set(3, "inf")),
            format!("line {target}, column \"s0_y\": value inf is not finite"),
        ),
        (
            mutate(&set(4, "NaN")),
            format!("line {target}, column \"s0_z\": value NaN is not finite"),
        ),
        (
            mutate(&|l: &str| l.split(',').take(5).collect::<Vec<_>>().join(",")),
            format!("line {target}, column \"s1_x\": row has 5 fields"),
        ),
        (
            mutate(&set(1, "0.0001")),
            format!("line {target}, column \"t\": time 0.0001 does not increase"),
        ),
    ];
    for (text, want) in cases {
        // Size unknown (a reader thread) and known (a file of one block is read whole).
        for (block, size) in [64usize, 150, 1 << 20]
            .into_iter()
            .flat_map(|b| [(b, 0), (b, text.len())])
        {
            for parallel_from in [usize::MAX, 1, 100, 2000] {
                let e = read_data_blocks(
                    text.as_bytes(),
                    Path::new("d.csv"),
                    &g,
                    size,
                    block,
                    parallel_from,
                )
                .unwrap_err()
                .to_string();
                assert!(
                    e.starts_with("d.csv: ") && e.contains(&want),
                    "block {block}, size {size}, parallel from {parallel_from}: got {e:?}, want {want:?}"
                );
            }
        }
    }
    let e = read_data_blocks("t,a\n1,2\n".as_bytes(), Path::new("d.csv"), &g, 0, 64, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1, column \"s0_x\": missing column"), "{e}");
    let e = read_data_blocks(
        "# only comments\n".as_bytes(),
        Path::new("d.csv"),
        &g,
        0,
        64,
        1,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("empty file"), "{e}");
}

#[test]
fn units_convert_once() {
    let mut spec = geometry().to_spec();
    spec.acceleration_unit = gyrofree_array::AccelerationUnit::StandardGravity;
    let g = ArrayGeometry::from_spec(&spec).unwrap();
    assert_eq!(g.acceleration_scale(), gyrofree_record::STANDARD_GRAVITY);
    let text = csv(3, false);
    let r = read_data_blocks(text.as_bytes(), Path::new("d.csv"), &g, 0, 1 << 20, 1).unwrap();
    assert_eq!(r.values()[1], 1.0 * gyrofree_record::STANDARD_GRAVITY);
}
