//! The array an ISO-coded record implies (FORMATS.md "DTS SLICEWare CSV exports", last item):
//! a DTS export or an ISO-MME test whose channels form one accelerometer triad — with or without
//! three angular-rate channels — at one location needs no array file.

use crate::Error;
use gyrofree_array::ArrayGeometry;
use std::path::Path;

/// The most bytes of a DTS export read for its header block.
const HEADER_BYTES: u64 = 4 << 20;

/// One location's channels by ISO code: accelerometer and angular-rate codes per axis.
#[derive(Default)]
struct Location {
    code: String,
    ac: [Option<String>; 3],
    av: [Option<String>; 3],
}

/// The location (its first 12 characters), dimension (`AC`, `AV`) and axis (0–2) of a
/// 16-character ISO code, when it is one of a triad's.
fn parts(code: &str) -> Option<(&str, &str, usize)> {
    let code = code.trim();
    if code.len() != 16 || !code.is_ascii() {
        return None;
    }
    let axis = match code.as_bytes()[14].to_ascii_uppercase() {
        b'X' => 0,
        b'Y' => 1,
        b'Z' => 2,
        _ => return None,
    };
    let dim = &code[12..14];
    (dim.eq_ignore_ascii_case("AC") || dim.eq_ignore_ascii_case("AV")).then_some((
        &code[..12],
        dim,
        axis,
    ))
}

/// The ISO codes of a record's channels: a DTS export's `ISO Channel Code` row or an ISO-MME
/// test's `.chn` file; `None` for another input (a data CSV names its own columns).
fn codes(data: &Path) -> Result<Option<Vec<String>>, Error> {
    if crate::isomme::is_test(data) {
        let test = crate::isomme::Test::open(data)?;
        return Ok(Some(test.channels.iter().map(|c| c.code.clone()).collect()));
    }
    if crate::dts::is_dts(data) {
        use std::io::Read;
        let f = std::fs::File::open(data).map_err(|e| Error::io(data, &e))?;
        let mut bytes = Vec::new();
        f.take(HEADER_BYTES)
            .read_to_end(&mut bytes)
            .map_err(|e| Error::io(data, &e))?;
        let (header, _) = crate::dts::read_header(data, &bytes)?;
        return Ok(Some(
            header.channels.iter().map(|c| c.iso_code.clone()).collect(),
        ));
    }
    Ok(None)
}

/// The array of a record whose channels name one triad at one location by ISO code (a DTS
/// export, an ISO-MME test): one sensor at the origin with the body axes the codes name (the
/// SAE J211 frame of their location: X, Y, Z), its columns the `AC` codes, and — when the same
/// location has all three `AV` channels — a rate sensor on the same axes; the reference point
/// at the origin. Where several locations hold a triad, the one at the head (`HEAD` in the
/// code's main location) when it is the only one there.
///
/// # Errors
/// [`Error::Csv`] (line 1 of the file) when it is not such a record: a data CSV,
/// no complete triad, or triads at several locations (listed).
pub fn iso_array(data: &Path) -> Result<ArrayGeometry, Error> {
    let refuse = |why: String| Error::csv(data, 1, None, format!("--array is needed: {why}"));
    let Some(codes) = codes(data)? else {
        return Err(refuse(
            "a data CSV names its own columns (only DTS exports and ISO-MME tests name channels by ISO code, which can stand for an array file)".into(),
        ));
    };
    let mut locations: Vec<Location> = Vec::new();
    for code in &codes {
        let Some((loc, dim, axis)) = parts(code) else {
            continue;
        };
        let i = match locations
            .iter()
            .position(|l| l.code.eq_ignore_ascii_case(loc))
        {
            Some(i) => i,
            None => {
                locations.push(Location {
                    code: loc.to_owned(),
                    ..Location::default()
                });
                locations.len() - 1
            }
        };
        let slot = if dim.eq_ignore_ascii_case("AC") {
            &mut locations[i].ac[axis]
        } else {
            &mut locations[i].av[axis]
        };
        slot.get_or_insert_with(|| code.trim().to_owned());
    }
    let mut triads: Vec<&Location> = locations
        .iter()
        .filter(|l| l.ac.iter().all(Option::is_some))
        .collect();
    if triads.len() > 1 {
        let heads: Vec<&Location> = triads
            .iter()
            .copied()
            .filter(|l| {
                l.code
                    .get(2..6)
                    .is_some_and(|m| m.eq_ignore_ascii_case("HEAD"))
            })
            .collect();
        if heads.len() == 1 {
            triads = heads;
        }
    }
    let location = match triads.as_slice() {
        [one] => *one,
        [] => {
            return Err(refuse(
                "its ISO codes hold no complete accelerometer triad (…ACX…, …ACY…, …ACZ… at one location)".into(),
            ));
        }
        many => {
            let list: Vec<&str> = many.iter().map(|l| l.code.as_str()).collect();
            return Err(refuse(format!(
                "its ISO codes hold triads at {} locations ({}): say which sensors make the array",
                many.len(),
                list.join(", ")
            )));
        }
    };
    let identity = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let ac: Vec<&str> = location.ac.iter().flatten().map(String::as_str).collect();
    let mut spec = serde_json::json!({
        "name": format!("{} (from the ISO codes)", location.code),
        "acceleration_unit": "m/s^2",
        "reference_point": [0.0, 0.0, 0.0],
        "sensors": [ { "name": location.code, "position": [0.0, 0.0, 0.0],
                       "axes": identity, "columns": ac } ],
    });
    if location.av.iter().all(Option::is_some) {
        let av: Vec<&str> = location.av.iter().flatten().map(String::as_str).collect();
        spec["rate_unit"] = serde_json::json!("rad/s");
        spec["rate_sensors"] = serde_json::json!([
            { "name": format!("{} rates", location.code), "axes": identity, "columns": av }
        ]);
    }
    crate::array_from_str(&spec.to_string(), data)
}

#[cfg(test)]
mod tests {
    use super::parts;

    #[test]
    fn a_code_names_its_location_dimension_and_axis() {
        assert_eq!(parts("D0HEADCG0000ACXA"), Some(("D0HEADCG0000", "AC", 0)));
        assert_eq!(parts("11HEAD0000H3AVZD"), Some(("11HEAD0000H3", "AV", 2)));
        assert_eq!(parts("D0HEADCG0000ACRA"), None);
        assert_eq!(parts("D0HEADCG0000AAXA"), None);
        assert_eq!(parts("short"), None);
    }
}
