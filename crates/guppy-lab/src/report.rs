//! The scenarios' results: the table, `metrics.json`, one CSV per trace and `index.html`.
//!
//! `index.html` is one self-contained file (inline CSS and SVG, no script, nothing fetched):
//! the vehicle, seed and verdict, the metrics table with failures highlighted, then per
//! scenario and run the plots of [`plot`]: pose vs target (and for `square` the x-y path vs the
//! waypoints), body velocity vs command, thrust per motor with its bounds (allocated and
//! applied), saturation, desired vs achieved wrench. The same results give the same bytes.

mod plot;

use guppy_sim::scenario::{Metric, ScenarioKind, ScenarioResult, TRACE_HZ, Threshold, Trace};
use plot::{Plot, Series, Style};
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A threshold as JSON: `{"max": v}`, `{"min": v}`, both, or null.
pub fn threshold_json(threshold: Option<Threshold>) -> Value {
    match threshold {
        Some(Threshold::AtMost(v)) => json!({"max": v}),
        Some(Threshold::AtLeast(v)) => json!({"min": v}),
        Some(Threshold::Between(min, max)) => json!({"min": min, "max": max}),
        None => Value::Null,
    }
}

fn threshold_text(threshold: Option<Threshold>) -> String {
    match threshold {
        Some(threshold) => threshold.to_string(),
        None => "-".to_owned(),
    }
}

/// `{"pass": bool, "scenarios": [{"name", "vehicle", "pass", "metrics", "thresholds"}]}`.
pub fn metrics_json(results: &[ScenarioResult]) -> Value {
    let scenarios: Vec<Value> = results
        .iter()
        .map(|r| {
            let metrics: serde_json::Map<String, Value> = r
                .metrics
                .iter()
                .map(|m| (m.name.clone(), json_number(m.value)))
                .collect();
            let thresholds: serde_json::Map<String, Value> = r
                .metrics
                .iter()
                .filter(|m| m.threshold.is_some())
                .map(|m| (m.name.clone(), threshold_json(m.threshold)))
                .collect();
            json!({
                "name": r.kind.name(),
                "vehicle": r.vehicle,
                "pass": r.pass(),
                "metrics": metrics,
                "thresholds": thresholds,
            })
        })
        .collect();
    json!({
        "pass": results.iter().all(ScenarioResult::pass),
        "scenarios": scenarios,
    })
}

/// JSON has no infinity or NaN: those become null.
fn json_number(value: f64) -> Value {
    serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
}

/// The table, then where the report (in `report_dir`) and the recording, if any, went.
pub fn print_summary(
    out: &mut impl Write,
    results: &[ScenarioResult],
    report_dir: &Path,
    recording: Option<(&Path, &crate::record::RecordingSummary)>,
) -> std::io::Result<()> {
    print_table(out, results)?;
    writeln!(out, "report: {}", report_dir.join("index.html").display())?;
    if let Some((path, recording)) = recording {
        writeln!(
            out,
            "recording: {} ({} messages on {} topics, {} runs)",
            path.display(),
            recording.messages,
            recording.topics,
            recording.runs
        )?;
    }
    Ok(())
}

/// The plain-text table: scenario, metric, value, threshold, pass.
pub fn print_table(out: &mut impl Write, results: &[ScenarioResult]) -> std::io::Result<()> {
    let sections: Vec<Section> = results.iter().map(Section::of_scenario).collect();
    print_section_table(out, &sections)?;
    let passed = results.iter().filter(|r| r.pass()).count();
    writeln!(out, "{passed} of {} scenarios pass", results.len())
}

/// The plain-text table of `sections`: section, metric, value, threshold, pass.
pub fn print_section_table(out: &mut impl Write, sections: &[Section]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<13} {:<34} {:>12} {:>10} {:>5}",
        "scenario", "metric", "value", "threshold", "pass"
    )?;
    for section in sections {
        for metric in section.metrics {
            writeln!(
                out,
                "{:<13} {:<34} {:>12.4} {:>10} {:>5}",
                section.name,
                metric.name,
                metric.value,
                threshold_text(metric.threshold),
                if metric.threshold.is_none() {
                    "-"
                } else if metric.passes() {
                    "yes"
                } else {
                    "NO"
                }
            )?;
        }
    }
    Ok(())
}

/// Why a report could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// A file or the directory could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the file system said.
        #[source]
        source: std::io::Error,
    },
    /// The metrics could not be serialised.
    #[error("metrics.json: {0}")]
    Json(#[from] serde_json::Error),
}

fn write_file(path: PathBuf, contents: impl AsRef<[u8]>) -> Result<(), ReportError> {
    std::fs::write(&path, contents).map_err(|source| ReportError::Io { path, source })
}

/// Writes `metrics.json`, one CSV per trace (`<scenario>-<run>.csv`) and `index.html` into
/// `dir`. `seed` is the simulation's seed, shown in the page.
pub fn write_report(
    dir: &Path,
    results: &[ScenarioResult],
    json: &Value,
    seed: u64,
) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    write_file(
        dir.join("metrics.json"),
        serde_json::to_string_pretty(json)?,
    )?;
    let sections: Vec<Section> = results.iter().map(Section::of_scenario).collect();
    write_sections(dir, &sections)?;
    write_file(dir.join("index.html"), html_report(results, seed))
}

/// Writes one CSV per trace of `sections` (`<section>-<run>.csv`) into `dir`, which exists.
pub fn write_sections(dir: &Path, sections: &[Section]) -> Result<(), ReportError> {
    for section in sections {
        for trace in section.traces {
            write_file(dir.join(csv_name(section, trace)), trace_csv(trace))?;
        }
    }
    Ok(())
}

/// Creates `dir` if needed.
pub fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Writes `contents` to `dir/name`.
pub fn write_named(dir: &Path, name: &str, contents: impl AsRef<[u8]>) -> Result<(), ReportError> {
    write_file(dir.join(name), contents)
}

/// One section of the page: a scenario of `guppy sim`, or a segment of `guppy analyze`.
#[derive(Clone, Copy, Debug)]
pub struct Section<'a> {
    /// Its name (the anchor, the CSV files' prefix).
    pub name: &'a str,
    /// One line on what it is.
    pub description: &'a str,
    /// The vehicle's name.
    pub vehicle: &'a str,
    /// Its metrics.
    pub metrics: &'a [Metric],
    /// Its runs' traces.
    pub traces: &'a [Trace],
    /// Whether to plot the x-y path against the targets (the square).
    pub xy_path: bool,
}

impl<'a> Section<'a> {
    /// A scenario's section.
    pub fn of_scenario(result: &'a ScenarioResult) -> Self {
        Self {
            name: result.kind.name(),
            description: result.kind.description(),
            vehicle: &result.vehicle,
            metrics: &result.metrics,
            traces: &result.traces,
            xy_path: result.kind == ScenarioKind::Square,
        }
    }

    /// Whether every metric passes.
    pub fn pass(&self) -> bool {
        self.metrics.iter().all(Metric::passes)
    }
}

/// What the page says above its table: its title, heading, the facts (name, value) in the
/// summary box, and the key to the plots' colours.
#[derive(Clone, Debug)]
pub struct Page {
    /// The `<title>` (its verdict is appended).
    pub title: String,
    /// The `<h1>`.
    pub heading: String,
    /// The summary's (name, value) pairs.
    pub facts: Vec<(String, String)>,
    /// The key paragraph (HTML).
    pub key_html: String,
}

fn csv_name(section: &Section, trace: &Trace) -> String {
    format!("{}-{}.csv", section.name, trace.label)
}

/// A trace as CSV: time, true pose, target, twist, command, allocated and applied thrust,
/// saturation, desired and achieved wrench.
pub fn trace_csv(trace: &Trace) -> String {
    let motors = trace.lower.len();
    let mut header: Vec<String> = [
        "t",
        "x",
        "y",
        "z",
        "roll_deg",
        "pitch_deg",
        "yaw_deg",
        "target_x",
        "target_y",
        "target_z",
        "target_roll_deg",
        "target_pitch_deg",
        "target_yaw_deg",
        "u",
        "v",
        "w",
        "p",
        "q",
        "r",
        "cmd_u",
        "cmd_v",
        "cmd_w",
        "cmd_p",
        "cmd_q",
        "cmd_r",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    header.extend((0..motors).map(|i| format!("thrust_{i}")));
    header.extend((0..motors).map(|i| format!("applied_{i}")));
    header.push("saturated".to_owned());
    for prefix in ["desired", "achieved"] {
        header.extend(["fx", "fy", "fz", "tx", "ty", "tz"].map(|a| format!("{prefix}_{a}")));
    }
    let mut text = header.join(",") + "\n";
    for s in &trace.samples {
        let mut row: Vec<f64> = vec![s.t];
        row.extend(s.position.iter().chain(s.rpy_deg.iter()));
        row.extend(s.target_position.iter().chain(s.target_rpy_deg.iter()));
        row.extend(s.twist.iter().chain(s.command.iter()));
        row.extend(s.thrust.iter().chain(s.applied_thrust.iter()));
        row.push(if s.saturated { 1.0 } else { 0.0 });
        row.extend(s.desired_wrench.iter().chain(s.achieved_wrench.iter()));
        let cells: Vec<String> = row.iter().map(|v| format!("{v}")).collect();
        text += &cells.join(",");
        text += "\n";
    }
    text
}

/// `text` with `&`, `<`, `>`, `"` and `'` escaped, for HTML text and attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The page's style: layout, the table, and the plots' line classes (see [`plot::Style`]).
const CSS: &str = "\
body{font:14px/1.45 system-ui,-apple-system,'Segoe UI',sans-serif;color:#1d1d1f;margin:24px auto;max-width:1380px;padding:0 16px}
h1{font-size:24px;margin:0 0 8px}h2{font-size:20px;margin:36px 0 4px;padding-top:12px;border-top:2px solid #ccc}
h3{font-size:16px;margin:18px 0 4px}h4{font-size:14px;margin:14px 0 4px;color:#444}
.summary{display:flex;gap:28px;align-items:center;flex-wrap:wrap;margin:8px 0 12px}
.summary dl{display:grid;grid-template-columns:auto auto;gap:2px 12px;margin:0}.summary dt{color:#666}.summary dd{margin:0;font-weight:600}
.verdict{font-size:22px;font-weight:700;padding:6px 18px;border-radius:6px}
.pass.verdict,.badge.pass{background:#e3f4e1;color:#1b5e20}.fail.verdict,.badge.fail{background:#fde2e1;color:#a50e0e}
.badge{font-size:12px;font-weight:700;padding:1px 8px;border-radius:4px;vertical-align:middle;text-transform:uppercase}
nav a{margin-right:14px}nav a.fail{color:#a50e0e;font-weight:700}
table.metrics{border-collapse:collapse;margin:8px 0}
table.metrics th,table.metrics td{padding:2px 10px;text-align:left;border-bottom:1px solid #e3e3e3}
table.metrics th{border-bottom:2px solid #bbb}table.metrics td.num{text-align:right;font-variant-numeric:tabular-nums}
table.metrics tr.first td{border-top:1px solid #999}
table.metrics tr.fail td{background:#fde2e1;color:#a50e0e;font-weight:700}
.key{color:#444;font-size:13px}.files{color:#555;font-size:13px;margin:2px 0}
.grid{display:flex;flex-wrap:wrap;gap:6px}
svg.plot{max-width:100%;height:auto;background:#fff}
svg.plot text{font:11px system-ui,sans-serif;fill:#333}svg.plot text.title{font-weight:700;font-size:12px}
svg.plot .grid{stroke:#e6e6e6;stroke-width:1}svg.plot .frame{fill:none;stroke:#888;stroke-width:1}
svg.plot polyline,svg.plot line{fill:none;stroke-linejoin:round}
svg.plot .s0{stroke:#1f77b4;stroke-width:1.4}svg.plot .s1{stroke:#ff7f0e;stroke-width:1.4;stroke-dasharray:5 3}
svg.plot .s2{stroke:#2ca02c;stroke-width:1.2}
svg.plot .ref{stroke:#d62728;stroke-width:1.2;stroke-dasharray:2 3}
svg.plot .band{fill:#d62728;fill-opacity:.22;stroke:none}svg.plot .mark{fill:#ff7f0e;stroke:#a04d00;stroke-width:.8}
";

/// Width and height of the three-per-row plots (pose, velocity, wrench), px.
const WIDE: (f64, f64) = (444.0, 220.0);
/// Width and height of the four-per-row thrust plots, px.
const NARROW: (f64, f64) = (330.0, 200.0);

/// Unique vehicle names of the sections, in order.
fn vehicles(sections: &[Section]) -> String {
    let mut names: Vec<&str> = Vec::new();
    for section in sections {
        if !names.contains(&section.vehicle) {
            names.push(section.vehicle);
        }
    }
    names.join(", ")
}

fn value_text(value: f64) -> String {
    if value.is_finite() {
        format!("{value:.4}")
    } else {
        format!("{value}")
    }
}

fn pass_text(metric: &Metric) -> &'static str {
    if metric.threshold.is_none() {
        "-"
    } else if metric.passes() {
        "yes"
    } else {
        "NO"
    }
}

fn verdict(pass: bool) -> &'static str {
    if pass { "pass" } else { "fail" }
}

fn anchor(name: &str) -> String {
    format!("s-{name}")
}

/// The table rows (scenario, metric, value, threshold, pass) of `results`.
fn metric_rows(html: &mut String, sections: &[Section], link: bool) {
    for section in sections {
        for (i, metric) in section.metrics.iter().enumerate() {
            let mut classes = Vec::new();
            if i == 0 {
                classes.push("first");
            }
            if !metric.passes() {
                classes.push("fail");
            }
            let scenario = match (i, link) {
                (0, true) => format!(
                    r##"<a href="#{}">{}</a>"##,
                    anchor(section.name),
                    escape(section.name)
                ),
                (0, false) => escape(section.name),
                _ => String::new(),
            };
            let _ = writeln!(
                html,
                r#"<tr class="{}"><td>{scenario}</td><td>{}</td><td class="num">{}</td><td class="num">{}</td><td>{}</td></tr>"#,
                classes.join(" "),
                escape(&metric.name),
                escape(&value_text(metric.value)),
                escape(&threshold_text(metric.threshold)),
                pass_text(metric),
            );
        }
    }
}

fn metric_table(html: &mut String, sections: &[Section], link: bool) {
    html.push_str(
        "<table class=\"metrics\"><thead><tr><th>scenario</th><th>metric</th><th>value</th>\
         <th>threshold</th><th>pass</th></tr></thead><tbody>\n",
    );
    metric_rows(html, sections, link);
    html.push_str("</tbody></table>\n");
}

/// The whole page of `guppy sim`.
pub fn html_report(results: &[ScenarioResult], seed: u64) -> String {
    let sections: Vec<Section> = results.iter().map(Section::of_scenario).collect();
    let vehicle = vehicles(&sections);
    let passed = sections.iter().filter(|s| s.pass()).count();
    let page = Page {
        title: format!("guppy sim: {vehicle} (seed {seed})"),
        heading: "guppy sim report".to_owned(),
        facts: vec![
            ("vehicle".to_owned(), vehicle),
            ("seed".to_owned(), seed.to_string()),
            (
                "scenarios".to_owned(),
                format!("{passed} of {} pass", sections.len()),
            ),
        ],
        key_html: SIM_KEY.to_owned(),
    };
    html_page(&page, &sections)
}

/// The key to the plots of `guppy sim`.
const SIM_KEY: &str = "Plots: <b style=\"color:#1f77b4\">blue</b> is the simulation's truth \
         (the true pose and body twist, the allocated thrust, the achieved wrench); \
         <b style=\"color:#ff7f0e\">orange dashed</b> is what was asked (the hold target, the \
         commanded twist, the desired wrench); <b style=\"color:#2ca02c\">green</b> is the thrust \
         the simulated thrusters applied; <b style=\"color:#d62728\">red dotted</b> lines are the \
         thrust bounds and the <b style=\"color:#d62728\">red bands</b> mark the ticks where the \
         allocation saturated. World frame ENU (odom), body frame FLU (base_link). Each run's \
         samples (50 Hz) are in the CSV linked above its plots.";

/// A page in the report's layout: summary, metrics table, then each section with its plots.
pub fn html_page(page: &Page, sections: &[Section]) -> String {
    let pass = sections.iter().all(Section::pass);
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <title>{}: {}</title>\n<style>\n{CSS}</style>\n</head>\n<body>\n",
        escape(&page.title),
        if pass { "PASS" } else { "FAIL" },
    );
    let mut facts = String::new();
    for (name, value) in &page.facts {
        let _ = write!(facts, "<dt>{}</dt><dd>{}</dd>", escape(name), escape(value));
    }
    let _ = writeln!(
        html,
        "<h1>{}</h1>\n<div class=\"summary\"><div class=\"verdict {v}\">{V}</div>\
         <dl>{facts}<dt>written by</dt><dd>guppy {}</dd></dl></div>",
        escape(&page.heading),
        env!("CARGO_PKG_VERSION"),
        v = verdict(pass),
        V = if pass { "PASS" } else { "FAIL" },
    );
    html.push_str("<nav>");
    for section in sections {
        let _ = write!(
            html,
            r##"<a class="{}" href="#{}">{}</a>"##,
            verdict(section.pass()),
            anchor(section.name),
            escape(section.name)
        );
    }
    html.push_str("<a href=\"metrics.json\">metrics.json</a></nav>\n");
    metric_table(&mut html, sections, true);
    let _ = writeln!(html, "<p class=\"key\">{}</p>", page.key_html);
    for section in sections {
        scenario_section(&mut html, section);
    }
    html.push_str("</body>\n</html>\n");
    html
}

fn scenario_section(html: &mut String, section: &Section) {
    let _ = writeln!(
        html,
        "<section id=\"{}\">\n<h2>{} <span class=\"badge {v}\">{v}</span></h2>\n<p>{}</p>",
        anchor(section.name),
        escape(section.name),
        escape(section.description),
        v = verdict(section.pass()),
    );
    metric_table(html, std::slice::from_ref(section), false);
    for trace in section.traces {
        trace_plots(html, section, trace);
    }
    html.push_str("</section>\n");
}

/// Time series of one quantity of the samples.
fn series(trace: &Trace, label: &str, style: Style, value: impl Fn(usize) -> f64) -> Series {
    Series::new(
        label,
        (0..trace.samples.len())
            .map(|i| (trace.samples[i].t, value(i)))
            .collect(),
        style,
    )
}

/// The x intervals of the samples where the allocation saturated.
fn saturated_intervals(trace: &Trace) -> Vec<(f64, f64)> {
    let period = 1.0 / TRACE_HZ;
    let samples = &trace.samples;
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if !s.saturated {
            continue;
        }
        let end = samples.get(i + 1).map_or(s.t + period, |n| n.t);
        match out.last_mut() {
            Some(last) if (last.1 - s.t).abs() < 1e-9 => last.1 = end,
            _ => out.push((s.t, end)),
        }
    }
    out
}

fn grid(html: &mut String, heading: &str, plots: &[Plot]) {
    let _ = writeln!(html, "<h4>{}</h4>\n<div class=\"grid\">", escape(heading));
    for plot in plots {
        html.push_str(&plot.to_svg());
        html.push('\n');
    }
    html.push_str("</div>\n");
}

fn trace_plots(html: &mut String, section: &Section, trace: &Trace) {
    let samples = &trace.samples;
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        let _ = writeln!(html, "<h3>run {}: no samples</h3>", escape(&trace.label));
        return;
    };
    let csv = csv_name(section, trace);
    let _ = writeln!(
        html,
        "<h3>run {}</h3>\n<p class=\"files\">{} samples at {} Hz, t = {:.2} to {:.2} s; \
         data: <a href=\"{}\">{}</a></p>",
        escape(&trace.label),
        samples.len(),
        sample_rate_text(samples.len(), first.t, last.t),
        first.t,
        last.t,
        escape(&csv),
        escape(&csv),
    );
    let frame = TimeFrame {
        x_range: Some((first.t, last.t)),
    };
    let bands = saturated_intervals(trace);
    grid(
        html,
        "Pose vs target (world ENU)",
        &pose_plots(&frame, trace),
    );
    if section.xy_path {
        grid(
            html,
            "Path in the x-y plane vs the square",
            &[xy_plot(trace)],
        );
    }
    grid(
        html,
        "Body velocity vs command (base_link FLU)",
        &velocity_plots(&frame, trace),
    );
    grid(
        html,
        "Thrust per motor (allocated and applied, one scale)",
        &thrust_plots(&frame, trace),
    );
    grid(
        html,
        "Saturation",
        &[saturation_strip(&frame, trace, &bands)],
    );
    grid(
        html,
        "Desired vs achieved wrench (base_link FLU)",
        &wrench_plots(&frame, trace, &bands),
    );
}

/// The samples' mean rate (Hz), as a whole number; the trace rate for a single sample.
fn sample_rate_text(count: usize, first_s: f64, last_s: f64) -> String {
    let span = last_s - first_s;
    let rate = if count > 1 && span > 0.0 {
        (count - 1) as f64 / span
    } else {
        TRACE_HZ
    };
    format!("{}", rate.round())
}

/// The time axis every plot of one run shares (s, from its first to its last sample).
struct TimeFrame {
    x_range: Option<(f64, f64)>,
}

impl TimeFrame {
    /// An empty plot over the run's time; `size` in px, `min_span` in the y axis's unit.
    fn plot(&self, title: &str, y_label: &str, size: (f64, f64), min_span: f64) -> Plot {
        let mut plot = Plot::new(title, y_label, size.0, size.1);
        plot.x_range = self.x_range;
        plot.min_span = min_span;
        plot
    }
}

/// Position (m) and attitude (deg) against their targets.
fn pose_plots(frame: &TimeFrame, trace: &Trace) -> Vec<Plot> {
    let samples = &trace.samples;
    let mut pose = Vec::new();
    for (axis, name) in ["x", "y", "z"].into_iter().enumerate() {
        let mut plot = frame.plot(
            &format!("position {name}"),
            &format!("{name} (m)"),
            WIDE,
            0.02,
        );
        plot.series.push(series(trace, "true", Style::Actual, |i| {
            samples[i].position[axis]
        }));
        plot.series
            .push(series(trace, "target", Style::Target, |i| {
                samples[i].target_position[axis]
            }));
        pose.push(plot);
    }
    for (axis, name) in ["roll", "pitch", "yaw"].into_iter().enumerate() {
        let mut plot = frame.plot(name, &format!("{name} (deg)"), WIDE, 0.2);
        let mut truth = series(trace, "true", Style::Actual, |i| samples[i].rpy_deg[axis]);
        let mut target = series(trace, "target", Style::Target, |i| {
            samples[i].target_rpy_deg[axis]
        });
        truth.break_above = Some(180.0);
        target.break_above = Some(180.0);
        plot.series.push(truth);
        plot.series.push(target);
        pose.push(plot);
    }
    pose
}

/// Body velocity (m/s, rad/s) against the command.
fn velocity_plots(frame: &TimeFrame, trace: &Trace) -> Vec<Plot> {
    let samples = &trace.samples;
    let names = [
        ("surge u", "u (m/s)"),
        ("sway v", "v (m/s)"),
        ("heave w", "w (m/s)"),
        ("roll rate p", "p (rad/s)"),
        ("pitch rate q", "q (rad/s)"),
        ("yaw rate r", "r (rad/s)"),
    ];
    let mut velocity = Vec::new();
    for (axis, (title, label)) in names.into_iter().enumerate() {
        let mut plot = frame.plot(title, label, WIDE, 0.02);
        plot.series.push(series(trace, "true", Style::Actual, |i| {
            samples[i].twist[axis]
        }));
        plot.series
            .push(series(trace, "command", Style::Target, |i| {
                samples[i].command[axis]
            }));
        velocity.push(plot);
    }
    velocity
}

/// The thrust range (N) over every motor's allocated and applied thrust, and whether some
/// thrust comes within half of its bound. Bounds far outside the data would flatten the
/// lines: they are drawn only in that case, and otherwise stated in the titles.
fn thrust_scale(trace: &Trace, motors: usize) -> (Option<(f64, f64)>, bool) {
    let (mut lo, mut hi, mut reach) = (f64::INFINITY, f64::NEG_INFINITY, 0.0_f64);
    for s in &trace.samples {
        for motor in 0..motors {
            for v in [s.thrust.get(motor), s.applied_thrust.get(motor)]
                .into_iter()
                .flatten()
                .copied()
                .filter(|v| v.is_finite())
            {
                lo = lo.min(v);
                hi = hi.max(v);
                let bound = if v >= 0.0 {
                    trace.upper[motor]
                } else {
                    -trace.lower[motor]
                };
                reach = reach.max(v.abs() / bound.max(1e-9));
            }
        }
    }
    let on_scale = reach >= 0.5;
    if on_scale {
        for motor in 0..motors {
            lo = lo.min(trace.lower[motor]);
            hi = hi.max(trace.upper[motor]);
        }
    }
    ((lo <= hi).then(|| plot::y_range(lo, hi, 0.5)), on_scale)
}

/// Thrust per motor (N) with its bounds, on one scale for all motors.
fn thrust_plots(frame: &TimeFrame, trace: &Trace) -> Vec<Plot> {
    let samples = &trace.samples;
    let motors = trace.lower.len().min(trace.upper.len());
    let (shared, on_scale) = thrust_scale(trace, motors);
    let mut thrust = Vec::new();
    for motor in 0..motors {
        let (lower, upper) = (trace.lower[motor], trace.upper[motor]);
        let title = format!(
            "m{motor}: bounds {} to {} N{}",
            plot::tick_label(lower, 0.1),
            plot::tick_label(upper, 0.1),
            if on_scale { "" } else { " (off scale)" }
        );
        let mut plot = frame.plot(&title, "thrust (N)", NARROW, 0.5);
        plot.y_range = shared;
        plot.series
            .push(series(trace, "allocated", Style::Actual, |i| {
                samples[i].thrust.get(motor).copied().unwrap_or(f64::NAN)
            }));
        plot.series
            .push(series(trace, "applied", Style::Second, |i| {
                samples[i]
                    .applied_thrust
                    .get(motor)
                    .copied()
                    .unwrap_or(f64::NAN)
            }));
        if on_scale {
            plot.ref_lines = vec![lower, upper];
            plot.ref_label = "bounds".to_owned();
        }
        thrust.push(plot);
    }
    thrust
}

/// A strip marking the intervals (s) in which the allocation saturated.
fn saturation_strip(frame: &TimeFrame, trace: &Trace, bands: &[(f64, f64)]) -> Plot {
    let samples = &trace.samples;
    let saturated = samples.iter().filter(|s| s.saturated).count();
    let mut strip = frame.plot(
        &format!(
            "allocation saturated in {saturated} of {} samples ({:.1} %)",
            samples.len(),
            100.0 * saturated as f64 / samples.len() as f64
        ),
        "",
        (1340.0, 96.0),
        1.0,
    );
    strip.y_ticks = false;
    strip.series.clear();
    strip.bands = bands.to_vec();
    strip.band_label = "saturated".to_owned();
    strip
}

/// Desired against achieved wrench (N, N m), saturated intervals shaded.
fn wrench_plots(frame: &TimeFrame, trace: &Trace, bands: &[(f64, f64)]) -> Vec<Plot> {
    let samples = &trace.samples;
    let names = [
        ("force Fx", "Fx (N)", 0.5),
        ("force Fy", "Fy (N)", 0.5),
        ("force Fz", "Fz (N)", 0.5),
        ("torque Tx", "Tx (N m)", 0.05),
        ("torque Ty", "Ty (N m)", 0.05),
        ("torque Tz", "Tz (N m)", 0.05),
    ];
    let mut wrench = Vec::new();
    for (axis, (title, label, min_span)) in names.into_iter().enumerate() {
        let mut plot = frame.plot(title, label, WIDE, min_span);
        plot.series
            .push(series(trace, "achieved", Style::Actual, |i| {
                samples[i].achieved_wrench[axis]
            }));
        plot.series
            .push(series(trace, "desired", Style::Target, |i| {
                samples[i].desired_wrench[axis]
            }));
        plot.bands = bands.to_vec();
        if !bands.is_empty() {
            plot.band_label = "saturated".to_owned();
        }
        wrench.push(plot);
    }
    wrench
}

/// The path in the x-y plane against the hold targets, which for `square` are its waypoints.
fn xy_plot(trace: &Trace) -> Plot {
    let samples = &trace.samples;
    let mut plot = Plot::new("x-y path (world, equal scale)", "y (m)", 560.0, 520.0);
    plot.x_label = "x (m)".to_owned();
    plot.equal_aspect = true;
    plot.min_span = 0.1;
    let mut target = Series::new(
        "target",
        samples
            .iter()
            .map(|s| (s.target_position.x, s.target_position.y))
            .collect(),
        Style::Target,
    );
    target.keep_points = true;
    let mut truth = Series::new(
        "true path",
        samples
            .iter()
            .map(|s| (s.position.x, s.position.y))
            .collect(),
        Style::Actual,
    );
    truth.keep_points = true;
    plot.series = vec![target, truth];
    // The distinct targets in order: the waypoints.
    for s in samples {
        let p = (s.target_position.x, s.target_position.y);
        let new = plot
            .markers
            .last()
            .is_none_or(|q| (p.0 - q.0).hypot(p.1 - q.1) > 1e-3);
        if new && plot.markers.len() < 200 {
            plot.markers.push(p);
        }
    }
    plot.marker_label = "waypoints".to_owned();
    plot
}

#[cfg(test)]
mod tests {
    use super::*;
    use guppy_sim::scenario::Sample;
    use nalgebra::{Vector3, Vector6};

    fn trace(label: &str) -> Trace {
        let samples = (0..500)
            .map(|i| {
                let t = i as f64 / TRACE_HZ;
                Sample {
                    t,
                    position: Vector3::new(t.sin(), 0.0, -0.01 * t),
                    rpy_deg: Vector3::new(0.0, 0.0, (t * 40.0) % 360.0 - 180.0),
                    target_position: Vector3::zeros(),
                    target_rpy_deg: Vector3::zeros(),
                    hold_target: None,
                    twist: Vector6::repeat(0.1),
                    command: Vector6::zeros(),
                    thrust: vec![10.0 * t.cos(); 2],
                    applied_thrust: vec![9.0 * t.cos(); 2],
                    saturated: (100..150).contains(&i),
                    desired_wrench: Vector6::repeat(1.0),
                    achieved_wrench: Vector6::repeat(0.9),
                    measured: None,
                    state: guppy_control::VehicleState::Holding,
                    active: true,
                }
            })
            .collect();
        Trace {
            label: label.to_owned(),
            samples,
            odometry: Vec::new(),
            lower: vec![-10.0; 2],
            upper: vec![10.0; 2],
            detections: Vec::new(),
        }
    }

    fn result(pass: bool) -> ScenarioResult {
        ScenarioResult {
            kind: ScenarioKind::Hold,
            vehicle: "<my & \"sub\">".to_owned(),
            metrics: vec![
                Metric {
                    name: "rms_position_error_m".to_owned(),
                    value: if pass { 0.01 } else { 0.5 },
                    threshold: Some(Threshold::AtMost(0.03)),
                },
                Metric {
                    name: "reported_m".to_owned(),
                    value: f64::NAN,
                    threshold: None,
                },
            ],
            traces: vec![trace("a<b")],
        }
    }

    #[test]
    fn escape_covers_markup_and_quotes() {
        assert_eq!(
            escape(r#"<a href="x">&'"#),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;"
        );
    }

    #[test]
    fn failures_are_highlighted_and_text_escaped() {
        let html = html_report(&[result(false)], 3);
        assert!(html.contains("class=\"verdict fail\">FAIL<"));
        assert!(html.contains(
            "<tr class=\"first fail\"><td><a href=\"#s-hold\">hold</a></td><td>rms_position_error_m</td>"
        ));
        assert!(html.contains(
            "<td>reported_m</td><td class=\"num\">NaN</td><td class=\"num\">-</td><td>-</td>"
        ));
        assert!(html.contains("<span class=\"badge fail\">fail</span>"));
        assert!(html.contains("&lt;my &amp; &quot;sub&quot;&gt;"));
        assert!(!html.contains("<my"));
        assert!(html.contains("run a&lt;b"));
        // Two motors on scale (the thrust reaches its bounds), a saturation band.
        assert_eq!(html.matches("<svg ").count(), 6 + 6 + 2 + 1 + 6);
        assert!(html.contains("<title>m0: bounds \u{2212}10.0 to 10.0 N</title>"));
        assert!(html.contains("<title>allocation saturated in 50 of 500 samples (10.0 %)</title>"));
        let passing = html_report(&[result(true)], 3);
        assert!(passing.contains("class=\"verdict pass\">PASS<"));
        assert!(!passing.contains("class=\"first fail\""));
    }

    #[test]
    fn saturated_samples_become_intervals() {
        let intervals = saturated_intervals(&trace("x"));
        assert_eq!(intervals.len(), 1);
        assert!((intervals[0].0 - 2.0).abs() < 1e-9 && (intervals[0].1 - 3.0).abs() < 1e-9);
    }
}
