//! The measure table's cells: each measure named as a person reads it, its value shown with 4
//! significant digits and its unit (times in ms), the settings as a caption; the exact value
//! of every `metrics --json` key kept in its element's `data-value`.

use super::escape;
use gyrofree::metrics::Measures;

/// One key's element: `<span data-key=… data-value=…>shown</span>`, the exact value as
/// `metrics --json` prints it.
fn span(o: &serde_json::Map<String, serde_json::Value>, key: &str, shown: &str) -> String {
    let exact = o.get(key).map_or_else(
        || "null".to_owned(),
        |v| serde_json::to_string(v).unwrap_or_default(),
    );
    format!(
        "<span data-key=\"{}\" data-value=\"{}\">{}</span>",
        escape(key),
        escape(&exact),
        escape(shown)
    )
}

/// A time in s as ms: two decimals below 10 ms, one from there.
pub(crate) fn ms_text(t: f64) -> String {
    let v = t * 1e3;
    if v.abs() < 10.0 {
        format!("{v:.2} ms")
    } else {
        format!("{v:.1} ms")
    }
}

/// The measures for people: rows `(name, cell HTML)` — "PLA", "111.1 g at 0.75 ms" —, and the
/// settings caption's HTML; every key of `metrics --json` in one element with its exact value
/// (keys this table does not know get a row of their own, as `metrics --json` names them).
pub(crate) fn people_rows(m: &Measures) -> (Vec<(String, String)>, String) {
    let v = serde_json::to_value(m).unwrap_or_default();
    let Some(o) = v.as_object() else {
        return (Vec::new(), String::new());
    };
    let num = |k: &str| o.get(k).and_then(serde_json::Value::as_f64);
    let value = |k: &str| {
        span(
            o,
            k,
            &num(k).map_or_else(|| "–".to_owned(), |x| four_digits(x) + unit_of(k)),
        )
    };
    let time = |k: &str| span(o, k, &num(k).map_or_else(|| "–".to_owned(), ms_text));
    let text = |k: &str| {
        let shown = match o.get(k) {
            Some(serde_json::Value::String(t)) => t.replace('_', " "),
            Some(serde_json::Value::Bool(b)) => if *b { "yes" } else { "no" }.to_owned(),
            Some(serde_json::Value::Null) | None => "–".to_owned(),
            Some(other) => shown(k, other),
        };
        span(o, k, &shown)
    };
    let mut used: Vec<&str> = Vec::new();
    let mut rows = Vec::new();
    let mut row = |name: &str, keys: &[&'static str], cell: String| {
        used.extend_from_slice(keys);
        rows.push((name.to_owned(), cell));
    };
    row(
        "PLA (peak linear acceleration)",
        &["pla_g", "pla_time"],
        format!("{} at {}", value("pla_g"), time("pla_time")),
    );
    row(
        "PRV (peak rotational velocity)",
        &["prv", "prv_time"],
        format!("{} at {}", value("prv"), time("prv_time")),
    );
    row(
        "PRA (peak rotational acceleration)",
        &["pra", "pra_time"],
        format!("{} at {}", value("pra"), time("pra_time")),
    );
    for (name, k, t1, t2) in [
        ("HIC15", "hic15", "hic15_t1", "hic15_t2"),
        ("HIC36", "hic36", "hic36_t1", "hic36_t2"),
    ] {
        row(
            name,
            &[k, t1, t2],
            format!("{} ({}–{})", value(k), time(t1), time(t2)),
        );
    }
    row(
        "3 ms clip",
        &["clip3ms_g", "clip3ms_continuous_g"],
        format!(
            "{} (continuous: {})",
            value("clip3ms_g"),
            value("clip3ms_continuous_g")
        ),
    );
    let constants = o
        .get("bric_constants")
        .and_then(serde_json::Value::as_str)
        .map_or_else(String::new, |c| {
            format!(" ({} constants)", c.to_uppercase())
        });
    row(
        "BrIC",
        &["bric", "bric_constants"],
        format!("{}{}", value("bric"), {
            let shown = constants.clone();
            span(o, "bric_constants", &shown)
        }),
    );
    row("DAMAGE", &["damage"], value("damage"));
    let caption = format!(
        "Settings: PLA from the {}; α source: {}; HIC interpolated at the window's ends: {}; BrIC critical velocities {}; DAMAGE convention {}.",
        text("pla_source"),
        text("alpha_source"),
        text("hic_interpolated"),
        text("bric_critical"),
        text("damage_convention"),
    );
    used.extend([
        "pla_source",
        "alpha_source",
        "hic_interpolated",
        "bric_critical",
        "damage_convention",
    ]);
    for (k, v) in o {
        if !used.contains(&k.as_str()) {
            rows.push((k.clone(), span(o, k, &shown(k, v))));
        }
    }
    (rows, caption)
}

/// A measure's name as a person reads it, by its `metrics --json` key.
pub(crate) fn name_of(key: &str) -> &str {
    match key {
        "pla_g" => "PLA (peak linear acceleration)",
        "prv" => "PRV (peak rotational velocity)",
        "pra" => "PRA (peak rotational acceleration)",
        "hic15" => "HIC15",
        "hic36" => "HIC36",
        "bric" => "BrIC",
        "damage" => "DAMAGE",
        "clip3ms_g" => "3 ms clip",
        other => other,
    }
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

/// `x` with 3 significant digits: fixed notation from 10⁻³ to 10⁴, else scientific.
pub(crate) fn three_digits(x: f64) -> String {
    significant(x, 3)
}

/// A share `x` (0.01 = 1 %) in per cent with 3 significant digits: `0.0990 %`.
pub(crate) fn percent(x: f64) -> String {
    format!("{} %", three_digits(100.0 * x))
}

/// `x` with 4 significant digits: fixed notation from 10⁻³ to 10⁴, else scientific.
fn four_digits(x: f64) -> String {
    significant(x, 4)
}

/// `x` with `digits` significant digits: fixed notation from 10⁻³ to 10⁴, else scientific.
fn significant(x: f64, digits: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    // Rounded first, so that 9999.7 gives 1.000e4's exponent, not 9999's.
    let d = digits.max(1) - 1;
    let rounded: f64 = format!("{x:.d$e}").parse().unwrap_or(x);
    let e = rounded.abs().log10().floor() as i32;
    if (-3..4).contains(&e) {
        let decimals = (d as i32 - e).max(0) as usize;
        format!("{rounded:.decimals$}")
    } else {
        format!("{rounded:.d$e}")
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
    use super::{four_digits, ms_text, percent, shown, three_digits};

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
        assert_eq!(percent(0.000_989_906_762_775_430_3), "0.0990 %");
        assert_eq!(percent(0.1234), "12.3 %");
        assert_eq!(three_digits(0.031_415_9), "0.0314");
        assert_eq!(ms_text(0.0258), "25.8 ms");
        assert_eq!(ms_text(0.00075), "0.75 ms");
        assert_eq!(ms_text(-0.00415), "-4.15 ms");
    }
}
