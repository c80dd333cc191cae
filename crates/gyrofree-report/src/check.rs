//! The table of `gyrofree check` on the page: one row per sensor — its channels, their noise
//! levels and quantisation steps, the channels on a rail, the record's figure with it and
//! without it, the fault identified with its size ± sd — and the verdict, as `check` prints
//! them (each row's `data-sensor` the sensor's name, the figures' cells their exact values).

use super::escape;
use gyrofree::{CheckReport, three_significant as sig};

/// The check's section of the page.
pub(crate) fn check_section(r: &CheckReport) -> String {
    let mut h = String::from(
        "<h2>Check of the record</h2>\n<p class=\"meta\">As <code>gyrofree check</code> judges the readings: each channel's white noise level and quantisation step (–: none), the channels on a rail, the record's rigid-consistency figure with every sensor and with this one left out (above the threshold the readings depart from every rigid motion beyond their noise), and the fault identified.</p>\n<table><tr><th>sensor</th><th>channels</th><th>noise</th><th>step</th><th>saturated</th><th>figure with / without</th><th>fault</th></tr>\n",
    );
    for s in &r.sensors {
        let (noise, step) = (s.noise_in_words().join(", "), s.step_in_words().join(", "));
        let saturated: Vec<String> = s
            .saturated
            .iter()
            .map(|x| format!("{} ({} samples)", x.in_words(), x.samples))
            .collect();
        let (without, fault) = (s.figure_without_in_words(), s.fault_in_words());
        h.push_str(&format!(
            "<tr data-sensor=\"{}\"><td>{}</td><td>{}</td><td class=\"v\">{}</td><td class=\"v\">{}</td><td>{}</td><td class=\"v\" data-value=\"{}\">{:.2} / {}</td><td>{}</td></tr>\n",
            escape(&s.name),
            escape(&s.name),
            escape(&s.channels.join(", ")),
            escape(&noise),
            escape(&step),
            if saturated.is_empty() {
                "–".to_owned()
            } else {
                escape(&saturated.join("; "))
            },
            s.figure_without
                .map_or_else(|| "null".to_owned(), |f| f.to_string()),
            r.record.figure,
            without,
            escape(&fault)
        ));
    }
    let filter = r
        .record
        .input_filter
        .map_or_else(|| "none".to_owned(), |c| format!("CFC {}", sig(c)));
    h.push_str(&format!(
        "</table>\n<p class=\"meta\" id=\"check-verdict\" data-verdict=\"{}\" data-figure=\"{}\">Verdict: <b>{}</b> (figure {:.2}, threshold {}; input filter {}; array from the {}).</p>\n",
        r.record.verdict,
        r.record.figure,
        r.record.verdict,
        r.record.figure,
        r.record.threshold,
        filter,
        if r.record.array == "iso" {
            "ISO codes"
        } else {
            "array file"
        }
    ));
    h
}
