//! Number parsing and printing for the CSV formats.
//!
//! The parser has an exact fast path (Clinger's: up to 19 significant digits and a power of ten
//! that is exact in `f64`, so one multiplication or division rounds correctly) and falls back to
//! `str::parse` otherwise. It is kept, rather than `str::parse` alone, because the data reader's
//! measured throughput depends on it (PERFORMANCE.md, CLI section); it is tested bit for bit
//! against `str::parse`.

use crate::Error;
use std::path::Path;

/// Powers of ten exactly representable as `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path: a decimal `[+-]digits[.digits][(e|E)[+-]digits]` whose significand fits
/// in 2⁵³ and whose power of ten is at most 22 in magnitude is `m · 10ᵉ` or `m / 10⁻ᵉ` with both
/// operands exact, so one IEEE operation rounds it correctly — the same `f64` as `str::parse`.
/// Anything else returns `None` (and goes to `str::parse`).
pub(crate) fn parse_fast(s: &[u8]) -> Option<f64> {
    match scan_decimal(s) {
        Some((v, used)) if used == s.len() => Some(v),
        _ => None,
    }
}

/// The run of ASCII digits of `s` from `i` accumulated into `m` (`m · 10ᵏ + digits`, wrapping:
/// the caller refuses more than 19 digits); returns where the run ends. Byte by byte: for the
/// integer part, mostly a digit or two.
#[inline]
fn digit_run(s: &[u8], mut i: usize, m: &mut u64) -> usize {
    while let Some(d) = s.get(i).map(|c| c.wrapping_sub(b'0')) {
        if d >= 10 {
            break;
        }
        *m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// [`digit_run`] eight bytes at a time while eight remain ([`eight_digits`]), then byte by byte:
/// for the fraction, six to sixteen digits in the files this reads most.
#[inline]
fn long_digit_run(s: &[u8], mut i: usize, m: &mut u64) -> usize {
    while let Some(chunk) = s.get(i..i + 8).and_then(|c| <[u8; 8]>::try_from(c).ok()) {
        let (k, value) = eight_digits(u64::from_le_bytes(chunk));
        *m = m.wrapping_mul(POW10_U64[k]).wrapping_add(value);
        i += k;
        if k < 8 {
            return i;
        }
    }
    digit_run(s, i, m)
}

/// `10ᵏ` for k ≤ 8.
const POW10_U64: [u64; 9] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
];

/// Eight bytes read little-endian (the first byte lowest): how many of them, from the first, are
/// ASCII digits (k ≤ 8), and the number those k digits write. Per byte, a digit has high nibble
/// 3 and a low nibble that stays below 16 when 6 is added (no carry leaves a byte: a nibble plus
/// 6 is at most 21). The k digits are shifted to the top so that zeros lead, then combined in
/// pairs, fours and eights by three multiplications.
#[inline]
fn eight_digits(v: u64) -> (usize, u64) {
    const LOW: u64 = 0x0F0F_0F0F_0F0F_0F0F;
    const HIGH: u64 = 0xF0F0_F0F0_F0F0_F0F0;
    let not_digit =
        ((v & HIGH) ^ 0x3030_3030_3030_3030) | (((v & LOW) + 0x0606_0606_0606_0606) & HIGH);
    let k = (not_digit.trailing_zeros() / 8) as usize;
    if k == 0 {
        return (0, 0);
    }
    // Digit values 0…9 per byte (only the first k bytes are digits; the others are shifted out).
    let d = (v & LOW) << (8 * (8 - k));
    // Adjacent bytes to two-digit values (in every second byte), then to four and eight digits.
    let d = d.wrapping_mul(10).wrapping_add(d >> 8);
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let d =
        ((d & MASK).wrapping_mul(MUL1)).wrapping_add(((d >> 16) & MASK).wrapping_mul(MUL2)) >> 32;
    (k, d)
}

/// The decimal at the start of `s` by the fast path of [`parse_fast`]: its value and the bytes it
/// spans (the caller checks what follows), or `None` when the text there is not such a decimal
/// (more than 19 digits, a power of ten past 10²², no digits). One pass over the bytes, no
/// overflow checks in the digit loops: at most 19 digits are accepted, which fit in a `u64`.
#[inline]
pub(crate) fn scan_decimal(s: &[u8]) -> Option<(f64, usize)> {
    let n = s.len();
    let (neg, mut i) = match s.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let mut m: u64 = 0;
    let int_start = i;
    i = digit_run(s, i, &mut m);
    let mut digits = i - int_start;
    let mut exp: i32 = 0;
    if i < n && s[i] == b'.' {
        i += 1;
        let frac_start = i;
        i = long_digit_run(s, i, &mut m);
        let f = i - frac_start;
        digits += f;
        exp = -(f.min(1 << 20) as i32);
    }
    if digits == 0 {
        return None;
    }
    if i < n && (s[i] | 0x20) == b'e' {
        i += 1;
        let (eneg, j) = match s.get(i) {
            Some(b'-') => (true, i + 1),
            Some(b'+') => (false, i + 1),
            _ => (false, i),
        };
        i = j;
        let es = i;
        let mut e: i32 = 0;
        while i < n {
            let d = s[i].wrapping_sub(b'0');
            if d >= 10 {
                break;
            }
            // Saturates far beyond any exponent the fast path accepts.
            e = (e * 10 + i32::from(d)).min(1 << 20);
            i += 1;
        }
        if i == es {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    if digits > 19 || m >= 1 << 53 {
        return None;
    }
    let v = m as f64;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&exp) {
        v * POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        v / POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some((if neg { -v } else { v }, i))
}

/// The number in a CSV field (trimmed): the fast path where it applies, else `str::parse`; an
/// error naming the file, line and column for text that is not a finite number.
pub(crate) fn parse_value(
    path: &Path,
    line: usize,
    column: &str,
    field: &str,
) -> Result<f64, Error> {
    let field = field.trim();
    // A field of 20 characters or more is almost always a shortest round-trip print of 17
    // digits, which the fast path scans only to give up: straight to `str::parse` (the same
    // value either way).
    if field.len() < 20
        && let Some(v) = parse_fast(field.as_bytes())
    {
        return Ok(v);
    }
    parse_value_std(path, line, column, field)
}

/// [`parse_value`] by `str::parse` alone, for a field the fast path already gave up on (the same
/// value and the same errors).
pub(crate) fn parse_value_std(
    path: &Path,
    line: usize,
    column: &str,
    field: &str,
) -> Result<f64, Error> {
    let field = field.trim();
    let v: f64 = field.parse().map_err(|_| {
        Error::csv(
            path,
            line,
            Some(column),
            format!("cannot parse {} as a number", quote(field.trim())),
        )
    })?;
    if !v.is_finite() {
        return Err(Error::csv(
            path,
            line,
            Some(column),
            format!("value {v} is not finite"),
        ));
    }
    Ok(v)
}

/// Longest field quoted whole in a message, characters.
const QUOTE_CHARS: usize = 60;

/// `s` quoted for a message: whole up to 60 characters, else its first 57 and its length (a
/// 50 MB field is not echoed).
pub fn quote(s: &str) -> String {
    if s.chars().count() <= QUOTE_CHARS {
        format!("{s:?}")
    } else {
        let head: String = s.chars().take(QUOTE_CHARS - 3).collect();
        format!("{head:?}… ({} bytes)", s.len())
    }
}

/// `text` with every run of more than 60 non-blank characters shortened to its first 57 and its
/// length (for messages that quote input, such as serde's).
pub(crate) fn shorten_tokens(text: &str) -> String {
    let mut out = String::with_capacity(text.len().min(512));
    for (i, token) in text.split(' ').enumerate() {
        if i > 0 {
            out.push(' ');
        }
        if token.chars().count() > QUOTE_CHARS {
            let head: String = token.chars().take(QUOTE_CHARS - 3).collect();
            out.push_str(&format!("{head}… ({} bytes)", token.len()));
        } else {
            out.push_str(token);
        }
    }
    out
}

/// Appends the shortest decimal representation of `x` that reads back to the same `f64` (zmij:
/// positional for moderate magnitudes, exponent form otherwise, so no value prints hundreds of
/// digits). Non-finite values are written as `NaN`/`inf` by the caller's choice only: the writers
/// of this module refuse them before writing.
pub fn push_f64(out: &mut String, x: f64) {
    let mut b = zmij::Buffer::new();
    out.push_str(b.format(x));
}

/// Appends `values` as one CSV row (comma separated, shortest round-trip digits, newline).
pub fn push_row(out: &mut Vec<u8>, values: &[f64]) {
    // Up to 16 values are printed into 16 buffers first and copied into a stack row afterwards,
    // with fixed-size copies: a copy right after the printing would wait for the printer's
    // stores (a failed store-to-load forwarding, ~40 % of the time of a row), and a libc call
    // per value costs more than the copy. The row is appended in one piece.
    const MAX: usize = 25; // a value's digits (≤ 24) and its separator
    const GROUP: usize = 16;
    let mut row = [0u8; GROUP * MAX + 1]; // and the newline
    for (g, group) in values.chunks(GROUP).enumerate() {
        let mut bufs: [zmij::Buffer; GROUP] = std::array::from_fn(|_| zmij::Buffer::new());
        let mut printed: [&str; GROUP] = [""; GROUP];
        for (p, (b, v)) in printed.iter_mut().zip(bufs.iter_mut().zip(group)) {
            *p = b.format(*v);
        }
        let mut pos = 0;
        for (j, p) in printed[..group.len()].iter().enumerate() {
            if j > 0 || g > 0 {
                row[pos] = b',';
                pos += 1;
            }
            copy_short(&mut row[pos..pos + MAX - 1], p.as_bytes());
            pos += p.len();
        }
        out.extend_from_slice(&row[..pos]);
    }
    out.push(b'\n');
}

/// Copies `s` (at most 24 bytes) to the start of `dst` (at least 24 bytes) with two overlapping
/// copies of a fixed size.
#[inline]
fn copy_short(dst: &mut [u8], s: &[u8]) {
    let n = s.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&s[..16]);
        dst[n - 16..n].copy_from_slice(&s[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&s[..8]);
        dst[n - 8..n].copy_from_slice(&s[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&s[..4]);
        dst[n - 4..n].copy_from_slice(&s[n - 4..]);
    } else {
        for (d, c) in dst.iter_mut().zip(s) {
            *d = *c;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::SplitMix64;
    use rand_xoshiro::rand_core::{Rng, SeedableRng};

    #[test]
    fn fast_path_equals_std_parse() {
        let mut rng = SplitMix64::seed_from_u64(12345);
        let mut next = || rng.next_u64();
        let mut checked = 0;
        for _ in 0..200_000 {
            let bits = next();
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            let scaled = (next() % 1000) as f64 / 7.0 - 70.0;
            for text in [
                format!("{x}"),
                format!("{x:e}"),
                format!("{scaled:.7}"),
                format!("{scaled:.6e}"),
                format!("{:.3E}", scaled * 1e5),
                format!("{}", (next() % 100_000) as f64 * 1e-4),
            ] {
                let want: f64 = text.parse().unwrap();
                if let Some(got) = parse_fast(text.as_bytes()) {
                    assert_eq!(got.to_bits(), want.to_bits(), "{text}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 500_000, "fast path taken only {checked} times");
        for bad in [
            "", "-", ".", "e5", "1e", "1.2.3", "0x10", "1e+", "--1", "1,0", " 1",
        ] {
            assert!(parse_fast(bad.as_bytes()).is_none(), "{bad:?}");
        }
        for (text, want) in [
            ("-0.0", -0.0f64),
            ("+1.5", 1.5),
            ("007", 7.0),
            ("1.e2", 100.0),
            (".5", 0.5),
            ("1E-22", 1e-22),
        ] {
            assert_eq!(
                parse_fast(text.as_bytes()).map(f64::to_bits),
                Some(want.to_bits()),
                "{text}"
            );
        }
    }

    /// The digit runs eight bytes at a time equal the byte-by-byte ones, on runs of every length
    /// at every offset, followed by any byte (digits' neighbours ':' and '/', non-ASCII bytes),
    /// and numbers inside rows scan as they do alone.
    #[test]
    fn digit_runs_by_eight_bytes_equal_byte_by_byte() {
        // The byte loop, `digit_run`, is the reference.
        let bytewise = |s: &[u8], i: usize| {
            let mut m = 0u64;
            (digit_run(s, i, &mut m), m)
        };
        let mut rng = SplitMix64::seed_from_u64(77);
        let mut next = || rng.next_u64();
        let stops = [b'.', b'e', b',', b':', b'/', 0x00, 0x80, 0xFF, b' ', b'\n'];
        for _ in 0..100_000 {
            let len = (next() % 40) as usize;
            let mut s: Vec<u8> = (0..len).map(|_| b'0' + (next() % 10) as u8).collect();
            if next() % 4 != 0 {
                s.push(stops[(next() % stops.len() as u64) as usize]);
            }
            s.extend((0..next() % 12).map(|_| (next() % 256) as u8));
            let start = (next() % (s.len() as u64 + 1)) as usize;
            let mut m = 0u64;
            let end = long_digit_run(&s, start, &mut m);
            assert_eq!((end, m), bytewise(&s, start), "{s:?} from {start}");
        }
        let mut rng = SplitMix64::seed_from_u64(78);
        for _ in 0..20_000 {
            let x = (rng.next_u64() % 2_000_000) as f64 / 997.0 - 1000.0;
            for text in [
                format!("{x:.6e}"),
                format!("{x}"),
                format!("{:.12}", x * 1e-3),
            ] {
                let alone = scan_decimal(text.as_bytes());
                let row = format!("{text},1.25e-3,42\n");
                assert_eq!(scan_decimal(row.as_bytes()), alone, "{row}");
            }
        }
    }

    /// Rows of any length and values of every printed length (1 to 24 bytes) equal the values
    /// printed one by one and joined.
    #[test]
    fn rows_equal_the_values_joined() {
        let mut rng = SplitMix64::seed_from_u64(5);
        let mut lengths = [false; 25];
        for case in 0..20_000 {
            let len = case % 41;
            let values: Vec<f64> = (0..len)
                .map(|_| {
                    let r = rng.next_u64();
                    let digits = 10f64.powi(((r >> 8) % 9) as i32);
                    match r % 6 {
                        0 => f64::from_bits(r >> 2),
                        1 => (r % 1000) as f64,
                        2 => -((r >> 20) as f64) * 1e-9,
                        3 => ((r >> 12) % 100_000_000) as f64 / digits,
                        4 => -(((r >> 12) % 1000) as f64) / digits,
                        _ => f64::from_bits(r ^ (1 << 62)),
                    }
                })
                .filter(|v| v.is_finite())
                .collect();
            let mut want = String::new();
            for (j, v) in values.iter().enumerate() {
                if j > 0 {
                    want.push(',');
                }
                let before = want.len();
                push_f64(&mut want, *v);
                lengths[want.len() - before] = true;
            }
            want.push('\n');
            let mut got = b"prefix".to_vec();
            push_row(&mut got, &values);
            assert_eq!(&got[..6], b"prefix");
            assert_eq!(std::str::from_utf8(&got[6..]).unwrap(), want);
        }
        // Every length a shortest representation has ("0.0" is the shortest).
        assert!(lengths[3..=24].iter().all(|&l| l), "{lengths:?}");
    }

    #[test]
    fn shortest_representation_round_trips() {
        let mut rng = SplitMix64::seed_from_u64(99);
        let mut s = String::new();
        for k in 0..300_000 {
            let state = rng.next_u64();
            let x = if k % 2 == 0 {
                f64::from_bits(state)
            } else {
                (state >> 11) as f64 / (1u64 << 40) as f64 - 1000.0
            };
            if !x.is_finite() {
                continue;
            }
            s.clear();
            push_f64(&mut s, x);
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), x.to_bits(), "{x:e} printed as {s}");
            assert!(s.len() <= 24, "{s}");
        }
        for (x, want) in [
            (0.0, "0.0"),
            (0.1, "0.1"),
            (1.0, "1.0"),
            (-2.5e-7, "-2.5e-7"),
        ] {
            s.clear();
            push_f64(&mut s, x);
            assert_eq!(s, want);
        }
    }
}
