//! A report a person can look at: one self-contained HTML page (inline SVG and CSS, no scripts,
//! no fonts or anything else from the network; it opens from disk and prints to PDF) with the
//! record's header, its measures exactly as `gyrofree metrics --json` gives them, and plots
//! against time in ms — the resultant specific force with the HIC15 window shaded, ω and α per
//! axis and resultant, the orientation angle from the first sample, the quality when present —
//! and, with a truth or other records, their overlays, the error traces and the `compare`
//! figures. Where the primary record has standard deviations (the `_sd` columns of
//! `reconstruct --uncertainty`), its specific force, ω and α are shaded ±2 sd; where the
//! measures' figures are given ([`ReportInput::measure_sd`]), each measure is shown as value ± sd.
//! Every plot can also be written as PNG (for slides).
//!
//! Text is laid out with the DejaVu Sans font compiled in (`fonts/`), so no system font is
//! needed.

use gyrofree::so3::{UnitQuaternion, Vec3};
use gyrofree::{Comparison, Kinematics};
use plotters::coord::Shift;
use plotters::prelude::*;

mod bands;
mod check;
mod html;
mod input;
mod table;

pub use html::render_html;
pub use input::{ReportError, ReportInput, Trace};

use bands::{Band, acc_band, vector_bands};

const G: f64 = gyrofree::record::STANDARD_GRAVITY;
const WIDTH: u32 = 1100;
const HEIGHT: u32 = 360;
const FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font compiled in; registering it cannot fail for these bytes.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A line of a plot.
struct Line {
    /// Its legend entry (`None`: not in the legend).
    label: Option<String>,
    color: RGBColor,
    width: u32,
    /// Drawn dashed (the truth, on top of the estimate, so that a reader sees where they part).
    dashed: bool,
    points: Vec<(f64, f64)>,
}

/// The order the traces are drawn in: the others from the last, then the primary, then the
/// truth (`truth`: its index) on top of all.
fn drawing_order(n: usize, truth: Option<usize>) -> Vec<usize> {
    (0..n)
        .rev()
        .filter(|&k| Some(k) != truth)
        .chain(truth)
        .collect()
}

/// A colour darkened towards black by `f` (0: unchanged).
fn darker(c: RGBColor, f: f64) -> RGBColor {
    let mix = |x: u8| (f64::from(x) * (1.0 - f)).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

/// One plot: title, axis label, lines, an optional shaded time window (ms).
struct Plot {
    id: String,
    title: String,
    y_label: String,
    lines: Vec<Line>,
    shade: Option<(f64, f64, String)>,
    /// ±2 sd bands drawn under the lines: colour, upper and lower edges.
    bands: Vec<Band>,
}

const AXES: [RGBColor; 4] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(20, 20, 20),
];

fn lighter(c: RGBColor, k: usize) -> RGBColor {
    // Each further record a shade lighter (towards white), so the primary stays on top.
    let f = 0.55f64.powi(k as i32);
    let mix = |x: u8| (255.0 - (255.0 - f64::from(x)) * f).round() as u8;
    RGBColor(mix(c.0), mix(c.1), mix(c.2))
}

fn ms(t: &[f64], t0: f64) -> Vec<f64> {
    t.iter().map(|x| (x - t0) * 1e3).collect()
}

/// Most points drawn per line: longer records are decimated keeping each bucket's minimum and
/// maximum (in time order), so peaks stay on the plot and a 10⁶-sample record does not make a
/// page of hundreds of megabytes.
const MAX_POINTS: usize = 4000;

fn series(x: &[f64], y: impl Iterator<Item = f64>) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = x.iter().copied().zip(y).collect();
    decimate(all, MAX_POINTS)
}

/// At most about `max` points: per bucket of consecutive points, its lowest and highest.
fn decimate(points: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max {
        return points;
    }
    let bucket = points.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max + 2);
    for chunk in points.chunks(bucket) {
        let lo = chunk
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map_or(0, |(i, _)| i);
        let hi = chunk
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.1.total_cmp(&b.1.1))
            .map_or(0, |(i, _)| i);
        let (first, second) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push(chunk[first]);
        if second != first {
            out.push(chunk[second]);
        }
    }
    out
}

fn angle_from_first(k: &Kinematics) -> Vec<f64> {
    let q0 = k
        .orientation
        .first()
        .map_or(UnitQuaternion::IDENTITY, |q| UnitQuaternion::from_wxyz(*q));
    k.orientation
        .iter()
        .map(|q| q0.angle_to(&UnitQuaternion::from_wxyz(*q)).to_degrees())
        .collect()
}

fn vector_plot(
    id: &str,
    title: &str,
    y_label: &str,
    (traces, truth): (&[Trace<'_>], Option<usize>),
    t0: f64,
    get: impl Fn(&Kinematics) -> &[Vec3],
    get_sd: impl Fn(&Kinematics) -> Option<&[Vec3]>,
) -> Plot {
    let mut lines = Vec::new();
    let bands = traces
        .first()
        .map(|p| vector_bands(p.kin, t0, &get, &get_sd))
        .unwrap_or_default();
    for k in drawing_order(traces.len(), truth) {
        let tr = &traces[k];
        let is_truth = Some(k) == truth;
        let x = ms(&tr.kin.t, t0);
        let v = get(tr.kin);
        for (i, name) in ["x", "y", "z", "|·|"].iter().enumerate() {
            let y: Vec<f64> = v
                .iter()
                .map(|w| if i < 3 { w[i] } else { w.norm() })
                .collect();
            // The legend names the primary's axes, and each other record once (its resultant).
            let label = if k == 0 {
                Some(format!("{} {name}", tr.label))
            } else if i == 3 && is_truth {
                Some(format!("{} (dashed)", tr.label))
            } else if i == 3 {
                Some(format!("{} (lighter shades)", tr.label))
            } else {
                None
            };
            lines.push(Line {
                label,
                color: if is_truth {
                    darker(AXES[i], 0.35)
                } else {
                    lighter(AXES[i], k)
                },
                width: if k == 0 || is_truth { 2 } else { 1 },
                dashed: is_truth,
                points: series(&x, y.into_iter()),
            });
        }
    }
    Plot {
        id: id.into(),
        title: title.into(),
        y_label: y_label.into(),
        lines,
        shade: None,
        bands,
    }
}

fn scalar_plot(
    id: &str,
    title: &str,
    y_label: &str,
    (traces, truth): (&[Trace<'_>], Option<usize>),
    t0: f64,
    get: impl Fn(&Kinematics) -> Vec<f64>,
) -> Plot {
    let lines = drawing_order(traces.len(), truth)
        .into_iter()
        .map(|k| {
            let tr = &traces[k];
            let is_truth = Some(k) == truth;
            Line {
                label: Some(if is_truth {
                    format!("{} (dashed)", tr.label)
                } else {
                    tr.label.to_owned()
                }),
                color: if k == 0 {
                    AXES[3]
                } else {
                    PALETTE[(k - 1) % PALETTE.len()]
                },
                width: if k == 0 || is_truth { 2 } else { 1 },
                dashed: is_truth,
                points: series(&ms(&tr.kin.t, t0), get(tr.kin).into_iter()),
            }
        })
        .collect();
    Plot {
        id: id.into(),
        title: title.into(),
        y_label: y_label.into(),
        lines,
        shade: None,
        bands: Vec::new(),
    }
}

const PALETTE: [RGBColor; 5] = [
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(188, 189, 34),
];

/// The plots of a report, in page order.
fn plots(input: &ReportInput<'_>) -> Result<Vec<Plot>, ReportError> {
    let p = input.primary;
    if p.kin.len() < 2 {
        return Err(ReportError::Record(format!(
            "{}: {} sample(s); a report needs at least 2",
            p.label,
            p.kin.len()
        )));
    }
    let t0 = p.kin.t[0];
    let mut traces = vec![p];
    traces.extend(input.truth);
    traces.extend(input.others.iter().copied());
    // The truth (when given) is the second trace: drawn dashed, on top.
    let with_truth = (traces.as_slice(), input.truth.map(|_| 1));
    let mut out = Vec::new();
    let mut acc = scalar_plot(
        "acc",
        "Resultant specific force at the reference point",
        "|f| [g]",
        with_truth,
        t0,
        |k| k.acc.iter().map(|a| a.norm() / G).collect(),
    );
    acc.bands.extend(acc_band(p.kin, t0, G, AXES[3]));
    if let (Some(t1), Some(t2)) = (input.measures.hic15_t1, input.measures.hic15_t2)
        && t2 > t1
    {
        acc.shade = Some((
            (t1 - t0) * 1e3,
            (t2 - t0) * 1e3,
            format!(
                "HIC15 window ({:.1}–{:.1} ms)",
                (t1 - t0) * 1e3,
                (t2 - t0) * 1e3
            ),
        ));
    }
    out.push(acc);
    out.push(vector_plot(
        "omega",
        "Angular velocity (body frame)",
        "ω [rad/s]",
        with_truth,
        t0,
        |k| &k.omega,
        |k| k.sd.as_ref().map(|s| s.omega.as_slice()),
    ));
    out.push(vector_plot(
        "alpha",
        "Angular acceleration (body frame)",
        "α [rad/s²]",
        with_truth,
        t0,
        |k| &k.alpha,
        |k| k.sd.as_ref().map(|s| s.alpha.as_slice()),
    ));
    out.push(scalar_plot(
        "orientation",
        "Orientation: rotation angle from the first sample",
        "angle [deg]",
        with_truth,
        t0,
        angle_from_first,
    ));
    if let Some(q) = &p.kin.quality {
        out.push(Plot {
            id: "quality".into(),
            title: "Quality: rigid-consistency figure over its limit (above 1: not a rigid motion beyond the noise)".into(),
            y_label: "quality [–]".into(),
            lines: vec![Line {
                label: Some(p.label.to_owned()),
                color: AXES[3],
                width: 1,
                dashed: false,
                points: series(&ms(&p.kin.t, t0), q.iter().copied()),
            }],
            shade: None,
            bands: Vec::new(),
        });
    }
    out.extend(error_plots(input, t0)?);
    Ok(out)
}

/// The error plots: every record against the truth, or the others against the primary (none
/// when there is nothing to compare).
fn error_plots(input: &ReportInput<'_>, t0: f64) -> Result<Vec<Plot>, ReportError> {
    let p = input.primary;
    let mut out = Vec::new();
    let (reference, compared): (Trace<'_>, Vec<Trace<'_>>) = match input.truth {
        Some(truth) => (
            truth,
            std::iter::once(p)
                .chain(input.others.iter().copied())
                .collect(),
        ),
        None => (p, input.others.clone()),
    };
    if !compared.is_empty() {
        for tr in &compared {
            check_times(tr, &reference)?;
        }
        let err = |id: &str,
                   title: &str,
                   y: &str,
                   f: &dyn Fn(&Kinematics, &Kinematics) -> Vec<f64>| Plot {
            id: id.into(),
            title: format!("{title} against {}", reference.label),
            y_label: y.into(),
            lines: compared
                .iter()
                .enumerate()
                .map(|(k, tr)| Line {
                    label: Some(tr.label.to_owned()),
                    color: PALETTE[k % PALETTE.len()],
                    width: 1,
                    dashed: false,
                    points: series(&ms(&tr.kin.t, t0), f(tr.kin, reference.kin).into_iter()),
                })
                .collect(),
            shade: None,
            bands: Vec::new(),
        };
        let norm_diff = |a: &[Vec3], b: &[Vec3]| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| (x - y).norm()).collect()
        };
        out.push(err(
            "err_omega",
            "ω error",
            "|ω − ω_ref| [rad/s]",
            &|a, b| norm_diff(&a.omega, &b.omega),
        ));
        out.push(err(
            "err_alpha",
            "α error",
            "|α − α_ref| [rad/s²]",
            &|a, b| norm_diff(&a.alpha, &b.alpha),
        ));
        out.push(err(
            "err_acc",
            "Specific force error",
            "|f − f_ref| [g]",
            &|a, b| {
                norm_diff(&a.acc, &b.acc)
                    .into_iter()
                    .map(|x| x / G)
                    .collect()
            },
        ));
        out.push(err(
            "err_orientation",
            "Orientation error",
            "angle [deg]",
            &|a, b| {
                a.orientation
                    .iter()
                    .zip(&b.orientation)
                    .map(|(x, y)| {
                        UnitQuaternion::from_wxyz(*x)
                            .angle_to(&UnitQuaternion::from_wxyz(*y))
                            .to_degrees()
                    })
                    .collect()
            },
        ));
    }
    Ok(out)
}

fn check_times(a: &Trace<'_>, b: &Trace<'_>) -> Result<(), ReportError> {
    gyrofree::compare(a.kin, b.kin)
        .map(|_| ())
        .map_err(|e| ReportError::Record(format!("{} against {}: {e}", a.label, b.label)))
}

fn range(lines: &[Line], bands: &[Band]) -> ((f64, f64), (f64, f64)) {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let edges = bands.iter().flat_map(|b| [&b.up, &b.down]);
    for points in lines.iter().map(|l| &l.points).chain(edges) {
        for &(x, y) in points {
            if x.is_finite() && y.is_finite() {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
    }
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = (0.0, 1.0);
    }
    if y0.partial_cmp(&y1) != Some(std::cmp::Ordering::Less) {
        (y0, y1) = (y0.min(0.0) - 1.0, y1.max(0.0) + 1.0);
    }
    let pad = 0.05 * (y1 - y0);
    ((x0, x1), (y0 - pad, y1 + pad))
}

/// The corner of the plot whose box (a third of the width, two fifths of the height) holds the
/// fewest points, for the legend.
fn emptiest_corner(
    lines: &[Line],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> SeriesLabelPosition {
    let (w, h) = (x1 - x0, y1 - y0);
    let corners = [
        (
            SeriesLabelPosition::UpperLeft,
            x0,
            x0 + w / 3.0,
            y1 - 0.4 * h,
            y1,
        ),
        (
            SeriesLabelPosition::UpperRight,
            x1 - w / 3.0,
            x1,
            y1 - 0.4 * h,
            y1,
        ),
        (
            SeriesLabelPosition::LowerRight,
            x1 - w / 3.0,
            x1,
            y0,
            y0 + 0.4 * h,
        ),
        (
            SeriesLabelPosition::LowerLeft,
            x0,
            x0 + w / 3.0,
            y0,
            y0 + 0.4 * h,
        ),
    ];
    let count = |(a, b, c, d): (f64, f64, f64, f64)| {
        lines
            .iter()
            .flat_map(|l| l.points.iter())
            .filter(|&&(x, y)| x >= a && x <= b && y >= c && y <= d)
            .count()
    };
    corners
        .into_iter()
        .map(|(pos, a, b, c, d)| (count((a, b, c, d)), pos))
        .min_by_key(|(n, _)| *n)
        .map_or(SeriesLabelPosition::UpperRight, |(_, pos)| pos)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, plot: &Plot) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let ((x0, x1), (y0, y1)) = range(&plot.lines, &plot.bands);
    let mut chart = ChartBuilder::on(root)
        .caption(&plot.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [ms]")
        .y_desc(plot.y_label.as_str())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    if let Some((a, b, label)) = &plot.shade {
        let shade = RGBColor(255, 200, 80);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(*a, y0), (*b, y1)],
                shade.mix(0.35).filled(),
            )))
            .map_err(|e| e.to_string())?
            .label(label.as_str())
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 18, y + 5)], shade.mix(0.5).filled())
            });
    }
    for (i, b) in plot.bands.iter().enumerate() {
        let fill = b.color.mix(0.18);
        let drawn = chart
            .draw_series(std::iter::once(Polygon::new(b.outline(), fill.filled())))
            .map_err(|e| e.to_string())?;
        if i == 0 {
            drawn
                .label("±2 sd")
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], fill.filled()));
        }
    }
    for l in &plot.lines {
        let color = l.color;
        let width = l.width;
        let points = l
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let drawn = if l.dashed {
            chart
                .draw_series(DashedLineSeries::new(
                    points,
                    6,
                    4,
                    color.stroke_width(width),
                ))
                .map_err(|e| e.to_string())?
        } else {
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(width)))
                .map_err(|e| e.to_string())?
        };
        if let Some(label) = &l.label {
            let dashed = l.dashed;
            drawn.label(label.as_str()).legend(move |(x, y)| {
                let style = color.stroke_width(2);
                // A dashed line's legend: two dashes (the second one's length 0 for a solid line
                // drawn as one).
                let (first, second) = if dashed {
                    ((0, 6), (10, 16))
                } else {
                    ((0, 18), (18, 18))
                };
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(first.0, 0), (first.1, 0)], style)
                    + PathElement::new(vec![(second.0, 0), (second.1, 0)], style)
            });
        }
    }
    chart
        .configure_series_labels()
        .position(emptiest_corner(&plot.lines, (x0, x1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

fn svg(plot: &Plot) -> Result<String, ReportError> {
    register_font();
    let mut s = String::new();
    {
        let root = SVGBackend::with_string(&mut s, (WIDTH, HEIGHT)).into_drawing_area();
        draw(&root, plot).map_err(|message| ReportError::Plot {
            plot: plot.id.clone(),
            message,
        })?;
    }
    Ok(s)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The comparisons the report tabulates: every record against the truth, or the others against
/// the primary.
fn comparisons(input: &ReportInput<'_>) -> Vec<(String, String, Comparison)> {
    let (reference, compared): (Trace<'_>, Vec<Trace<'_>>) = match input.truth {
        Some(t) => (
            t,
            std::iter::once(input.primary)
                .chain(input.others.iter().copied())
                .collect(),
        ),
        None => (input.primary, input.others.clone()),
    };
    compared
        .iter()
        .filter_map(|tr| {
            gyrofree::compare(tr.kin, reference.kin)
                .ok()
                .map(|c| (tr.label.to_owned(), reference.label.to_owned(), c))
        })
        .collect()
}

/// The file names `--png DIR` may write, one per plot the report can have (`DIR/acc.png` is
/// the plot whose page element is `plot-acc`): what a command's guard checks before anything is
/// written.
pub const PNG_NAMES: [&str; 9] = [
    "acc.png",
    "omega.png",
    "alpha.png",
    "orientation.png",
    "quality.png",
    "err_omega.png",
    "err_alpha.png",
    "err_acc.png",
    "err_orientation.png",
];

/// Every plot of the report as a PNG file in memory, `(file name, bytes)`, named `<plot>.png`
/// (the page element of the plot is `plot-<plot>`); nothing is written.
///
/// # Errors
/// [`ReportError::Plot`] when a plot cannot be drawn or encoded; as [`render_html`].
pub fn render_pngs(input: &ReportInput<'_>) -> Result<Vec<(String, Vec<u8>)>, ReportError> {
    register_font();
    let mut files = Vec::new();
    for p in plots(input)? {
        let failed = |message: String| ReportError::Plot {
            plot: p.id.clone(),
            message,
        };
        let mut rgb = vec![255u8; WIDTH as usize * HEIGHT as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (WIDTH, HEIGHT)).into_drawing_area();
            draw(&root, &p).map_err(failed)?;
        }
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, WIDTH, HEIGHT);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(|e| failed(e.to_string()))?;
            writer
                .write_image_data(&rgb)
                .map_err(|e| failed(e.to_string()))?;
        }
        files.push((format!("{}.png", p.id), bytes));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::{Trace, decimate, drawing_order, vector_plot};

    /// The truth is drawn last (on top of the estimate and the others), dashed, darker than
    /// its axis' colour; the other records under the primary.
    #[test]
    fn the_truth_is_drawn_dashed_on_top() {
        assert_eq!(drawing_order(4, Some(1)), vec![3, 2, 0, 1]);
        assert_eq!(drawing_order(3, None), vec![2, 1, 0]);
        let kin = gyrofree::Kinematics {
            t: vec![0.0, 1e-3, 2e-3],
            omega: vec![gyrofree::so3::Vec3::new(1.0, 2.0, 3.0); 3],
            ..gyrofree::Kinematics::default()
        };
        let traces = [
            Trace {
                label: "fused",
                kin: &kin,
            },
            Trace {
                label: "truth",
                kin: &kin,
            },
            Trace {
                label: "sqrt",
                kin: &kin,
            },
        ];
        let plot = vector_plot(
            "omega",
            "ω",
            "ω",
            (&traces, Some(1)),
            0.0,
            |k| &k.omega,
            |_| None,
        );
        let n = plot.lines.len();
        assert_eq!(n, 12);
        assert!(plot.lines[n - 4..].iter().all(|l| l.dashed && l.width == 2));
        assert!(plot.lines[..n - 4].iter().all(|l| !l.dashed));
        assert_eq!(plot.lines[n - 1].label.as_deref(), Some("truth (dashed)"));
    }

    #[test]
    fn decimation_keeps_the_extremes_in_time_order() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    f64::from(i),
                    (f64::from(i) * 0.001).sin() + if i == 54_321 { 5.0 } else { 0.0 },
                )
            })
            .collect();
        let d = decimate(pts.clone(), 4000);
        assert!(d.len() <= 4002, "{}", d.len());
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        let max = d.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let want_max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let want_min = pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert_eq!((max, min), (want_max, want_min));
        assert_eq!(decimate(pts[..10].to_vec(), 4000), pts[..10].to_vec());
    }
}
