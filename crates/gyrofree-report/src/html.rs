//! The report page: the title block, the measures for people, their uncertainty, the
//! comparison and the plots, as one self-contained HTML file.

use super::table::{name_of, people_rows, percent, shown_with_sd, three_digits, uncertainty_rows};
use super::{ReportError, ReportInput, comparisons, escape, plots, svg};

/// The report as one HTML page.
///
/// # Errors
/// [`ReportError::Record`] for a record of fewer than 2 samples or records whose times differ.
pub fn render_html(input: &ReportInput<'_>) -> Result<String, ReportError> {
    let plots = plots(input)?;
    let k = input.primary.kin;
    let (t0, t1) = (k.t[0], k.t[k.len() - 1]);
    let rate = (k.len() - 1) as f64 / (t1 - t0);
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{}</title>\n", escape(&input.title)));
    h.push_str(
        "<style>\nbody{font-family:'DejaVu Sans',Verdana,sans-serif;margin:24px auto;max-width:1140px;color:#222}\n\
         h1{font-size:24px;margin:0 0 6px}h2{font-size:18px;margin:28px 0 8px;border-bottom:1px solid #ccc}\n\
         table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ddd;padding:3px 8px;text-align:left}\n\
         th{background:#f4f4f4}td.v{font-family:'DejaVu Sans Mono',monospace;text-align:right}\n\
         .meta{color:#555;font-size:14px}.plot{margin:10px 0;page-break-inside:avoid}svg{max-width:100%;height:auto}\n\
         .grid{display:grid;grid-template-columns:repeat(3,auto);gap:0 24px;justify-content:start}\n\
         @media print{body{margin:0}h2{page-break-after:avoid}}\n</style></head><body>\n",
    );
    h.push_str(&format!("<h1>{}</h1>\n", escape(&input.title)));
    h.push_str(&format!(
        "<p class=\"meta\">Input: <b>{}</b> · {} samples · {:.0} Hz · {:.2} ms{}{}{}</p>\n",
        escape(input.primary.label),
        k.len(),
        rate,
        (t1 - t0) * 1e3,
        input
            .method
            .as_ref()
            .map(|m| format!(" · method: {}", escape(m)))
            .unwrap_or_default(),
        input
            .array
            .as_ref()
            .map(|a| format!(" · array: {}", escape(a)))
            .unwrap_or_default(),
        input
            .truth
            .map(|t| format!(" · truth: {}", escape(t.label)))
            .unwrap_or_default(),
    ));
    let (rows, caption) = people_rows(input.measures);
    h.push_str(&format!(
        "<h2>Measures</h2>\n<p class=\"meta\">As <code>gyrofree metrics</code> computes them, values with 4 significant digits, times in ms from the record's start of time (each element's <code>data-value</code> holds the exact number of <code>metrics --json</code>, its <code>data-key</code> the key; –: no input for it). {caption}</p>\n<div class=\"grid\">\n"
    ));
    let per = rows.len().div_ceil(3);
    for chunk in rows.chunks(per.max(1)) {
        h.push_str("<table><tr><th>measure</th><th>value</th></tr>\n");
        for (name, cell) in chunk {
            h.push_str(&format!(
                "<tr><td>{}</td><td class=\"v\">{cell}</td></tr>\n",
                escape(name)
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("</div>\n");
    if let Some((m, sd)) = input.measure_sd {
        h.push_str("<h2>Measures with their uncertainty</h2>\n<p class=\"meta\">Each measure ± one standard deviation from draws of the whole trajectory, bias-corrected (a peak of a noisy estimate is biased upward) as <code>gyrofree batch --uncertainty</code> reports them (each cell's <code>data-value</code> holds the exact value, <code>data-sd</code> its sd).</p>\n<table><tr><th>measure</th><th>value ± sd</th></tr>\n");
        for (key, value, s) in uncertainty_rows(m, sd) {
            h.push_str(&format!(
                "<tr><td>{}</td><td class=\"v\" data-key=\"{}_sd\" data-value=\"{}\" data-sd=\"{}\">{}</td></tr>\n",
                escape(name_of(&key)),
                escape(&key),
                value.map_or_else(|| "null".into(), |x| x.to_string()),
                s.map_or_else(|| "null".into(), |x| x.to_string()),
                escape(&shown_with_sd(&key, value, s))
            ));
        }
        h.push_str("</table>\n");
    }
    if let Some(c) = input.check {
        h.push_str(&super::check::check_section(c));
    }
    let cmp = comparisons(input);
    if !cmp.is_empty() {
        h.push_str("<h2>Comparison</h2>\n<p class=\"meta\">As <code>gyrofree compare</code>: peak error norm over the reference's peak norm (ω, α, specific force), in per cent with 3 significant digits; peak orientation angle (each cell's <code>data-value</code> holds the exact number).</p>\n<table><tr><th>record</th><th>against</th><th>ω</th><th>α</th><th>acc</th><th>orientation</th><th>samples</th></tr>\n");
        for (label, reference, c) in &cmp {
            let cell = |x: f64, shown: String| {
                format!("<td class=\"v\" data-value=\"{x}\">{}</td>", escape(&shown))
            };
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td>{}{}{}{}<td class=\"v\">{}</td></tr>\n",
                escape(label),
                escape(reference),
                cell(c.omega, percent(c.omega)),
                cell(c.alpha, percent(c.alpha)),
                cell(c.acc, percent(c.acc)),
                cell(
                    c.orientation_rad,
                    format!("{} rad", three_digits(c.orientation_rad))
                ),
                c.samples
            ));
        }
        h.push_str("</table>\n");
    }
    h.push_str("<h2>Plots</h2>\n");
    for p in &plots {
        h.push_str(&format!("<div class=\"plot\" id=\"plot-{}\">\n", p.id));
        h.push_str(&svg(p)?);
        h.push_str("\n</div>\n");
    }
    h.push_str("</body></html>\n");
    Ok(h)
}
