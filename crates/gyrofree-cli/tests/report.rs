//! `gyrofree report` rendered in a real browser: headless Chromium parses the page (the first
//! plot's title and axis labels are SVG text in its DOM), draws the first plot alone with ink
//! across its box and none outside it, and a screenshot of the whole page is not blank; the
//! page holds the measures exactly as `metrics --json` computes them; `--png` writes every plot;
//! `demo --out-dir` writes the report with the truth and every method. Without a Chromium the
//! browser part is skipped, saying so — except in CI (`CI` set), where that is a failure.

mod common;
use common::*;

use std::path::Path;
use std::process::{Command, Output};

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Exit 2: the input refused.
fn refused(o: &Output) {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Every key of `metrics --json` of `kin` is in the page with the same value, in an element of
/// the measures table (`data-key`, `data-value`); numbers shown with 4 significant digits and
/// their unit, times in ms; the measures named as a person reads them (no raw key as a row).
fn assert_measures_match(html: &str, kin: &Path) {
    let o = run(&["metrics", s(kin), "--json"]);
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let obj = v.as_object().unwrap();
    assert!(obj.len() > 20, "{v}");
    for (key, value) in obj {
        let cell = format!(
            "data-key=\"{key}\" data-value=\"{}\">",
            html_escape(&serde_json::to_string(value).unwrap())
        );
        assert!(html.contains(&cell), "{key} = {value} is not in the page");
        assert!(
            !html.contains(&format!("<td>{key}</td>")),
            "{key}: a raw key as a measure's name"
        );
        let Some(x) = value.as_f64() else { continue };
        let at = html.find(&cell).unwrap() + cell.len();
        let text = &html[at..at + html[at..].find('<').unwrap()];
        let is_time = key.ends_with("_time") || key.ends_with("_t1") || key.ends_with("_t2");
        let number: f64 = text.split_whitespace().next().unwrap().parse().unwrap();
        if is_time {
            // In ms, to 0.01 ms below 10 ms and 0.1 ms from there.
            assert!(text.ends_with(" ms"), "{key}: {text:?} is not in ms");
            assert!(
                (number - 1e3 * x).abs() <= 0.051,
                "{key}: shown {text:?} for {x} s"
            );
            continue;
        }
        assert!(
            (number - x).abs() <= 5e-4 * x.abs(),
            "{key}: shown {text:?} for {x}"
        );
        let digits = text
            .split_whitespace()
            .next()
            .unwrap()
            .split('e')
            .next()
            .unwrap()
            .trim_start_matches('-')
            .replace('.', "")
            .trim_start_matches('0')
            .len();
        assert!(
            x == 0.0 || digits == 4,
            "{key}: {text:?} has not 4 significant digits"
        );
        let unit = if key.ends_with("_g") { " g" } else { "" };
        assert!(
            text.ends_with(unit),
            "{key}: {text:?} lacks its unit {unit:?}"
        );
    }
    for name in [
        "PLA (peak linear acceleration)",
        "HIC15",
        "BrIC",
        "DAMAGE",
        "Settings:",
    ] {
        assert!(html.contains(name), "the measures table lacks {name:?}");
    }
    assert!(
        html.contains(" constants)</span>"),
        "BrIC's constants are not named"
    );
}

fn chromium() -> Option<String> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|c| {
            Command::new(c)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .map(str::to_owned)
}

/// A decoded PNG: width, height, RGB(A) samples per pixel, the samples.
fn decode(png_path: &Path) -> (usize, usize, usize, Vec<u8>) {
    let decoder = png::Decoder::new(std::fs::File::open(png_path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (
        info.width as usize,
        info.height as usize,
        info.color_type.samples(),
        buf,
    )
}

/// Within the pixel rectangle `[x0, x1) × [y0, y1)` of a PNG: the fraction of pixels that are
/// not near-white, the number of distinct colours, and the fraction of its columns that hold
/// ink.
fn ink_in(png_path: &Path, x0: usize, y0: usize, x1: usize, y1: usize) -> (f64, usize, f64) {
    let (w, h, ch, px) = decode(png_path);
    let (x1, y1) = (x1.min(w), y1.min(h));
    let mut inked = 0usize;
    let mut colours = std::collections::HashSet::new();
    let mut columns = vec![false; x1.saturating_sub(x0)];
    for y in y0..y1 {
        for x in x0..x1 {
            let p = &px[(y * w + x) * ch..(y * w + x) * ch + 3];
            if p.iter().any(|&c| c < 200) {
                inked += 1;
                columns[x - x0] = true;
            }
            colours.insert([p[0] / 16, p[1] / 16, p[2] / 16]);
        }
    }
    let n = ((x1 - x0) * (y1 - y0)).max(1);
    let cols = columns.iter().filter(|&&c| c).count() as f64 / columns.len().max(1) as f64;
    (inked as f64 / n as f64, colours.len(), cols)
}

/// [`ink_in`] over the whole picture.
fn ink(png_path: &Path) -> (f64, usize) {
    let (w, h, _, _) = decode(png_path);
    let (f, c, _) = ink_in(png_path, 0, 0, w, h);
    (f, c)
}

/// Headless Chromium on `page`: a screenshot of `width` × `height` pixels at `shot`.
fn screenshot(browser: &str, page: &Path, shot: &Path, width: u32, height: u32) {
    let o = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
            &format!("--screenshot={}", shot.display()),
            &format!("--window-size={width},{height}"),
            &format!("file://{}", page.display()),
        ])
        .output()
        .unwrap();
    assert!(
        shot.exists(),
        "no screenshot: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn the_report_renders_in_a_browser_with_its_plots_and_measures() {
    let d = tmp("demo");
    ok(&run(&["demo", "--out-dir", s(&d)]));
    let report = d.join("report.html");
    let html = std::fs::read_to_string(&report).unwrap();
    // Force, ω, α, orientation, and the four error traces against the truth.
    assert_eq!(html.matches("<svg").count(), 8);
    for id in [
        "acc",
        "omega",
        "alpha",
        "orientation",
        "err_omega",
        "err_alpha",
        "err_acc",
        "err_orientation",
    ] {
        assert!(html.contains(&format!("id=\"plot-{id}\"")), "{id}");
    }
    assert!(html.contains("HIC15 window"));
    for label in ["truth", "fused", "integrate", "sqrt"] {
        assert!(html.contains(label), "{label}");
    }
    // Self-contained: nothing fetched (the SVG namespace URI is a name, not a fetch).
    for fetch in [
        "<script",
        "<link",
        "@import",
        "src=\"http",
        "href=\"http",
        "url(http",
        "<img",
    ] {
        assert!(!html.contains(fetch), "{fetch}");
    }
    assert_measures_match(&html, &d.join("kin_fused.csv"));
    // The comparison against the truth in per cent with 3 significant digits (16 digits before),
    // and the truth drawn dashed, on top (its legend says so).
    let cmp = &html[html.find("<h2>Comparison</h2>").unwrap()..];
    let cmp = &cmp[..cmp.find("</table>").unwrap()];
    let cells: Vec<&str> = cmp
        .split("<td class=\"v\" data-value=\"")
        .skip(1)
        .map(|c| &c[c.find('>').unwrap() + 1..c.find("</td>").unwrap()])
        .collect();
    assert!(cells.len() >= 12, "{cmp}");
    for c in &cells {
        let number = c.split_whitespace().next().unwrap();
        let digits = number
            .trim_start_matches('-')
            .replace('.', "")
            .trim_start_matches('0')
            .len();
        assert!(
            digits <= 3,
            "comparison cell {c:?} has more than 3 significant digits"
        );
        assert!(c.ends_with(" %") || c.ends_with(" rad"), "{c:?}");
    }
    assert!(
        html.contains("truth (dashed)"),
        "the truth's legend does not say dashed"
    );
    // The report command: a record with its quality column, compared with the others.
    let q = d.join("kin_q.csv");
    ok(&run(&[
        "reconstruct",
        "--array",
        s(&d.join("array.json")),
        "--data",
        s(&d.join("data.csv")),
        "--out",
        s(&q),
        "--quality",
    ]));
    let out = d.join("r.html");
    let pngs = d.join("png");
    ok(&run(&[
        "report",
        s(&q),
        "--compare",
        s(&d.join("kin_integrate.csv")),
        "--title",
        "A <title>",
        "--out",
        s(&out),
        "--png",
        s(&pngs),
    ]));
    let page = std::fs::read_to_string(&out).unwrap();
    // Force, ω, α, orientation, quality, and four errors of the other record.
    assert_eq!(page.matches("<svg").count(), 9);
    assert!(page.contains("A &lt;title&gt;"));
    assert_measures_match(&page, &q);
    let mut written: Vec<String> = std::fs::read_dir(&pngs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    written.sort();
    assert_eq!(written.len(), 9, "{written:?}");
    for f in &written {
        let (fraction, colours) = ink(&pngs.join(f));
        assert!(
            fraction > 0.01 && colours > 4,
            "{f}: {fraction} inked, {colours} colours"
        );
    }
    // --truth and --compare are exclusive; a record of other times is refused.
    let o = run(&[
        "report",
        s(&q),
        "--truth",
        s(&d.join("truth.csv")),
        "--compare",
        s(&q),
        "--out",
        s(&out),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let short: String = std::fs::read_to_string(&q)
        .unwrap()
        .lines()
        .take(50)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(d.join("short.csv"), short).unwrap();
    let o = run(&[
        "report",
        s(&q),
        "--truth",
        s(&d.join("short.csv")),
        "--out",
        s(&d.join("x.html")),
    ]);
    refused(&o);
    assert!(!d.join("x.html").exists());
    // In a real browser. CI installs Chromium (.ci/run): there its absence is a failure.
    let Some(browser) = chromium() else {
        assert!(
            std::env::var_os("CI").is_none(),
            "no chromium on this CI machine: .ci/run must install Debian's chromium"
        );
        println!("skipped: no chromium on this machine (.ci/run installs Debian's chromium)");
        return;
    };
    // The page as the browser parsed it shows the plots: the first plot's title and axis
    // labels are text of an SVG in the DOM.
    let o = Command::new(&browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--dump-dom",
            &format!("file://{}", report.display()),
        ])
        .output()
        .unwrap();
    let dom = String::from_utf8_lossy(&o.stdout);
    assert!(
        dom.matches("<svg").count() >= 4,
        "fewer than 4 plots in the DOM"
    );
    for label in [
        "Resultant specific force at the reference point",
        "|f| [g]",
        "t [ms]",
    ] {
        assert!(
            dom.contains(label),
            "the DOM lacks the first plot's {label:?}"
        );
    }
    // The first plot alone at the page's corner (its own 1100 × 360 box): ink inside, across
    // the plot's width, in many colours (axes, one line per record); none outside.
    let html = std::fs::read_to_string(&report).unwrap();
    let first = &html[html.find("<svg").unwrap()..];
    let first = &first[..first.find("</svg>").unwrap() + 6];
    assert!(
        first.contains("width=\"1100\" height=\"360\""),
        "first plot's size changed"
    );
    let page = d.join("first-plot.html");
    std::fs::write(
        &page,
        format!(
            "<!DOCTYPE html><html><body style=\"margin:0;background:#fff\">{first}</body></html>"
        ),
    )
    .unwrap();
    let shot = d.join("first-plot.png");
    screenshot(&browser, &page, &shot, 1280, 600);
    let (inside, colours, columns) = ink_in(&shot, 0, 0, 1100, 360);
    let (below, _, _) = ink_in(&shot, 0, 380, 1280, 600);
    let (right, _, _) = ink_in(&shot, 1120, 0, 1280, 600);
    println!(
        "first plot: {:.1} % inked in its box, {colours} colours, ink in {:.0} % of its columns; outside {below:.4} / {right:.4}",
        100.0 * inside,
        100.0 * columns
    );
    assert!(
        inside > 0.01 && colours > 8 && columns > 0.8,
        "the first plot's box is (nearly) blank: {inside} inked, {colours} colours, {columns} of columns"
    );
    assert!(
        below < 1e-3 && right < 1e-3,
        "ink outside the plot: {below} {right}"
    );
    // The whole report: ink and colour throughout.
    let shot = d.join("shot.png");
    screenshot(&browser, &report, &shot, 1280, 1600);
    let (fraction, colours) = ink(&shot);
    println!(
        "screenshot: {:.1} % inked, {colours} colours",
        100.0 * fraction
    );
    assert!(
        fraction > 0.02 && colours > 10,
        "blank page? {fraction} inked, {colours} colours"
    );
}

/// `--png` is inside the all-or-none rule and the guard: a PNG name that links to an input, an
/// input named like a PNG, and a page that cannot be written each leave every file as it was and
/// no PNG behind (f85aa45 turned the linked input into a PNG, overwrote `acc.png`, and left 4
/// PNGs after the failed page).
#[test]
fn pngs_never_replace_an_input_and_come_with_the_page_or_not_at_all() {
    let d = tmp("report-png");
    ok(&run(&["demo", "--out-dir", s(&d.join("demo"))]));
    let kin = d.join("demo/kin_fused.csv");
    let original = std::fs::read(&kin).unwrap();
    // DIR/omega.png is a link to the kinematics input.
    let dir = d.join("P");
    std::fs::create_dir_all(&dir).unwrap();
    std::os::unix::fs::symlink(&kin, dir.join("omega.png")).unwrap();
    let o = run(&[
        "report",
        s(&kin),
        "--png",
        s(&dir),
        "--out",
        s(&d.join("r.html")),
    ]);
    refused(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("same file"));
    assert_eq!(std::fs::read(&kin).unwrap(), original);
    assert!(!d.join("r.html").exists());
    // The input itself is named acc.png, and --png is its folder.
    let q = d.join("Q");
    std::fs::create_dir_all(&q).unwrap();
    std::fs::copy(&kin, q.join("acc.png")).unwrap();
    let o = run_in(&q, &["report", "acc.png", "--png", ".", "--out", "r.html"]);
    refused(&o);
    assert_eq!(std::fs::read(q.join("acc.png")).unwrap(), original);
    // The page cannot be written (its folder does not exist): no PNG, no PNG folder.
    let fresh = d.join("fresh");
    let o = run(&[
        "report",
        s(&kin),
        "--png",
        s(&fresh),
        "--out",
        s(&d.join("nodir/r.html")),
    ]);
    refused(&o);
    assert!(!fresh.exists(), "PNGs left behind");
    // And when all is well, the page and every PNG are there.
    let o = run(&[
        "report",
        s(&kin),
        "--png",
        s(&fresh),
        "--out",
        s(&d.join("r.html")),
    ]);
    ok(&o);
    let mut names: Vec<String> = std::fs::read_dir(&fresh)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["acc.png", "alpha.png", "omega.png", "orientation.png"]
    );
    for n in &names {
        assert!(gyrofree_report::PNG_NAMES.contains(&n.as_str()));
        let (fraction, colours) = ink(&fresh.join(n));
        assert!(fraction > 0.01 && colours > 4, "{n}: {fraction} {colours}");
    }
}

/// Pixels of `png` whose colour is within 6 of `c` per channel.
fn pixels_near(png: &Path, c: [u8; 3]) -> usize {
    let (w, h, ch, px) = decode(png);
    (0..w * h)
        .filter(|i| {
            let p = &px[i * ch..i * ch + 3];
            p.iter().zip(c).all(|(&a, b)| a.abs_diff(b) <= 6)
        })
        .count()
}

/// A kinematics file with `_sd` columns draws ±2 sd bands on the specific force, ω and α (the
/// bands' fill colour is on the plots, and nowhere without the columns); the demo's page shows
/// each measure as value ± sd with the sd in `data-sd`.
#[test]
fn uncertainty_is_seen_as_bands_and_value_plus_minus_sd() {
    let d = tmp("report-sd");
    ok(&run(&["demo", "--out-dir", s(&d.join("demo"))]));
    let (array, data) = (d.join("demo/array.json"), d.join("demo/data.csv"));
    let kin = d.join("k.csv");
    ok(&reconstruct(&array, &data, &kin, &["--uncertainty"]));
    // The sd scaled up 40× so the bands are wide enough to count their pixels.
    let text = std::fs::read_to_string(&kin).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let mut wide = format!("{header}\n");
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let row: Vec<String> = f
            .iter()
            .enumerate()
            .map(|(i, x)| if i >= f.len() - 9 { x * 40.0 } else { *x }.to_string())
            .collect();
        wide.push_str(&row.join(","));
        wide.push('\n');
    }
    let wide_kin = d.join("wide.csv");
    std::fs::write(&wide_kin, wide).unwrap();
    // The band of the x axis: its red at 18 % over white.
    let fill = |c: [u8; 3]| c.map(|x| (255.0 - (255.0 - f64::from(x)) * 0.18).round() as u8);
    let red = fill([214, 39, 40]);
    let black = fill([20, 20, 20]);
    let mut counts = std::collections::BTreeMap::new();
    for (file, want) in [(&wide_kin, true), (&d.join("demo/kin_fused.csv"), false)] {
        let png = d.join(if want { "with" } else { "without" });
        let page = d.join(if want { "with.html" } else { "without.html" });
        ok(&run(&[
            "report",
            s(file),
            "--out",
            s(&page),
            "--png",
            s(&png),
        ]));
        let html = std::fs::read_to_string(&page).unwrap();
        assert_eq!(html.contains("±2 sd"), want);
        for (plot, colour) in [("omega.png", red), ("alpha.png", red), ("acc.png", black)] {
            let n = pixels_near(&png.join(plot), colour);
            counts.entry(plot).or_insert_with(Vec::new).push(n);
        }
    }
    for (plot, n) in &counts {
        assert!(
            n[0] > n[1] + 300,
            "{plot}: band-coloured pixels {} with sd, {} without",
            n[0],
            n[1]
        );
    }
    let html = std::fs::read_to_string(d.join("demo/report.html")).unwrap();
    for key in ["pla_g", "prv", "pra", "hic15", "hic36", "bric", "damage"] {
        let at = html
            .find(&format!("data-key=\"{key}_sd\""))
            .unwrap_or_else(|| panic!("{key} missing"));
        let cell = &html[at..at + html[at..].find('<').unwrap()];
        assert!(
            cell.contains("data-sd=\"") && cell.contains(" ± "),
            "{cell}"
        );
    }
}
