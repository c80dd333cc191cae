//! The measure table's cells: each value shown with 4 significant digits and its unit, the
//! exact value of `metrics --json` kept beside it.

use gyrofree::metrics::Measures;

/// The measures as rows `key, exact value, shown value`: the exact value as `metrics --json`
/// prints it (kept in the cell's `data-value`), the shown one with 4 significant digits and
/// its unit.
pub(crate) fn measure_rows(m: &Measures) -> Vec<(String, String, String)> {
    let v = serde_json::to_value(m).unwrap_or_default();
    v.as_object()
        .map(|o| {
            o.iter()
                .map(|(k, v)| {
                    (
                        k.clone(),
                        serde_json::to_string(v).unwrap_or_default(),
                        shown(k, v),
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The measures that carry a standard deviation, as `key, value, sd`.
pub(crate) fn uncertainty_rows(
    m: &Measures,
    sd: &gyrofree::MeasureUncertainty,
) -> Vec<(String, Option<f64>, Option<f64>)> {
    [
        ("pla_g", m.pla_g, sd.pla_g),
        ("prv", m.prv, sd.prv),
        ("pra", m.pra, sd.pra),
        ("hic15", m.hic15, sd.hic15),
        ("hic36", m.hic36, sd.hic36),
        ("bric", m.bric, sd.bric),
        ("damage", m.damage, sd.damage),
    ]
    .into_iter()
    .map(|(k, v, s)| (k.to_owned(), v, s))
    .collect()
}

/// `value ± sd` with 4 significant digits each and the unit; the value alone without an sd;
/// `–` without a value.
pub(crate) fn shown_with_sd(key: &str, value: Option<f64>, sd: Option<f64>) -> String {
    match (value, sd) {
        (Some(x), Some(s)) => format!("{} ± {}{}", four_digits(x), four_digits(s), unit_of(key)),
        (Some(x), None) => four_digits(x) + unit_of(key),
        _ => "–".to_owned(),
    }
}

/// The unit of a measure by its key (`metrics --json` keys: `_g` in g, times in s, PRV and
/// BrIC's critical velocities in rad/s, PRA in rad/s²; HIC, BrIC and DAMAGE have none).
fn unit_of(key: &str) -> &'static str {
    if key.ends_with("_g") {
        " g"
    } else if key.ends_with("_time") || key.ends_with("_t1") || key.ends_with("_t2") {
        " s"
    } else if key == "prv" || key == "bric_critical" {
        " rad/s"
    } else if key == "pra" {
        " rad/s²"
    } else {
        ""
    }
}

/// `x` with 4 significant digits: fixed notation from 10⁻³ to 10⁴, else scientific.
fn four_digits(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    // Rounded first, so that 9999.7 gives 1.000e4's exponent, not 9999's.
    let rounded: f64 = format!("{x:.3e}").parse().unwrap_or(x);
    let e = rounded.abs().log10().floor() as i32;
    if (-3..4).contains(&e) {
        let decimals = (3 - e).max(0) as usize;
        format!("{rounded:.decimals$}")
    } else {
        format!("{rounded:.3e}")
    }
}

/// A measure as the table shows it: numbers with 4 significant digits and the unit, `–` for
/// null, text as it is.
fn shown(key: &str, v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Number(n) => n
            .as_f64()
            .map_or_else(|| n.to_string(), |x| four_digits(x) + unit_of(key)),
        serde_json::Value::Array(items) => {
            let parts: Vec<String> = items
                .iter()
                .map(|i| i.as_f64().map_or_else(|| i.to_string(), four_digits))
                .collect();
            parts.join(", ") + unit_of(key)
        }
        serde_json::Value::Null => "–".to_owned(),
        serde_json::Value::String(t) => t.clone(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::{four_digits, shown};

    #[test]
    fn measures_are_shown_with_four_significant_digits_and_their_unit() {
        assert_eq!(four_digits(82.89391643992768), "82.89");
        assert_eq!(four_digits(5303.0674010003395), "5303");
        assert_eq!(four_digits(0.01495), "0.01495");
        assert_eq!(four_digits(256.01059499921985), "256.0");
        assert_eq!(four_digits(9999.7), "1.000e4");
        assert_eq!(four_digits(-0.000123456), "-1.235e-4");
        let v = |x: f64| serde_json::json!(x);
        assert_eq!(shown("pla_g", &v(82.89391643992768)), "82.89 g");
        assert_eq!(shown("pla_time", &v(0.01495)), "0.01495 s");
        assert_eq!(shown("prv", &v(31.65645863722707)), "31.66 rad/s");
        assert_eq!(shown("pra", &v(5303.0674)), "5303 rad/s²");
        assert_eq!(shown("hic15", &v(256.01)), "256.0");
        assert_eq!(
            shown("bric_critical", &serde_json::json!([66.3, 53.8, 41.5])),
            "66.30, 53.80, 41.50 rad/s"
        );
        assert_eq!(shown("damage", &serde_json::Value::Null), "–");
        assert_eq!(shown("bric_constants", &serde_json::json!("mps")), "mps");
    }
}
