//! The analysis as the simulator's report: metrics table, `metrics.json`, CSV and HTML.

use super::Analysis;
use crate::report::{self, Page, ReportError, Section};
use guppy_sim::scenario::{HOLD_THRESHOLDS, Metric, Trace, step_metric_list};
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;

/// Margin of a segment's plots before and after it (s).
const PLOT_MARGIN_S: f64 = 2.0;

/// The most hold segments, and the most steps, listed as sections (metrics, plots, CSV, the
/// table): the first in time order; the rest are counted in the page, the table and
/// `metrics.json` (`not_listed`). A recording of 10 000 steps made a 500 MB page; with the cap
/// a page holds at most 101 sections' plots, a few MB.
pub const MAX_LISTED_SEGMENTS: usize = 50;
/// The most state changes, odometry gaps and unused-topic lines listed, in the page, the table
/// and `metrics.json`; the rest are counted (`not_listed`).
pub const MAX_LISTED_LINES: usize = 100;

/// One section of the analysis: the whole recording, a hold segment or a step.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzedSection {
    /// `recording`, `hold-N` or `step-N-AXIS`.
    pub name: String,
    /// One line on what it is.
    pub description: String,
    /// Start and end (s from the recording's start).
    pub span_s: (f64, f64),
    /// Its metrics (the scenarios' names and thresholds).
    pub metrics: Vec<Metric>,
    /// Its trace (the recording around it).
    pub traces: Vec<Trace>,
}

/// The part of `trace` from `from_s` to `to_s`, labelled.
fn window(trace: &Trace, from_s: f64, to_s: f64, label: &str) -> Trace {
    Trace {
        label: label.to_owned(),
        samples: trace
            .samples
            .iter()
            .filter(|s| s.t >= from_s && s.t <= to_s)
            .cloned()
            .collect(),
        odometry: Vec::new(),
        lower: trace.lower.clone(),
        upper: trace.upper.clone(),
        detections: Vec::new(),
    }
}

impl Analysis {
    /// The sections: the recording, then each hold segment and step in time order.
    pub fn sections(&self) -> Vec<AnalyzedSection> {
        let span = (
            self.odometry.first().map_or(0.0, |o| o.t),
            self.odometry.last().map_or(0.0, |o| o.t),
        );
        let mut out = vec![AnalyzedSection {
            name: "recording".to_owned(),
            description: format!(
                "the whole recording: odometry, saturation (deadband and motor bounds from {})",
                self.settings_source
            ),
            span_s: span,
            metrics: self.summary_metrics(),
            traces: vec![self.trace.clone()],
        }];
        for (i, hold) in self.holds.iter().enumerate().take(MAX_LISTED_SEGMENTS) {
            out.push(self.hold_section(i, hold));
        }
        for (i, step) in self.steps.iter().enumerate().take(MAX_LISTED_SEGMENTS) {
            out.push(self.step_section(i, step));
        }
        out
    }

    /// Hold segments and steps beyond [`MAX_LISTED_SEGMENTS`]: not listed as sections.
    pub fn not_listed(&self) -> (usize, usize) {
        (
            self.holds.len().saturating_sub(MAX_LISTED_SEGMENTS),
            self.steps.len().saturating_sub(MAX_LISTED_SEGMENTS),
        )
    }

    /// The state changes and unused-topic lines beyond [`MAX_LISTED_LINES`], if any.
    fn lines_not_listed(&self) -> Vec<(&'static str, usize)> {
        [
            ("state changes", beyond(self.states.len())),
            ("unused-topic lines", beyond(self.unused.len())),
        ]
        .into_iter()
        .filter(|(_, n)| *n > 0)
        .collect()
    }

    /// `N`, or `N (the first M listed)` when some are not listed.
    fn count_text(count: usize) -> String {
        if count > MAX_LISTED_SEGMENTS {
            format!("{count} (the first {MAX_LISTED_SEGMENTS} listed)")
        } else {
            count.to_string()
        }
    }

    fn hold_section(&self, i: usize, hold: &super::HoldSegment) -> AnalyzedSection {
        let mut metrics = vec![
            Metric::reported("start_s", hold.start_s),
            Metric::reported("duration_s", hold.end_s - hold.start_s),
        ];
        let (rms, max, attitude) = hold.errors;
        let names = [
            "rms_position_error_m",
            "max_position_error_m",
            "rms_attitude_error_deg",
        ];
        for ((name, value), threshold) in names
            .into_iter()
            .zip([rms, max, attitude])
            .zip(HOLD_THRESHOLDS)
        {
            metrics.push(Metric::judged(name, value, threshold));
        }
        let p = hold.target.position;
        AnalyzedSection {
            name: format!("hold-{}", i + 1),
            description: format!(
                "hold on ({:.3}, {:.3}, {:.3}) m from {:.2} s to {:.2} s, measured from {} s \
             after its start ({} samples)",
                p.x,
                p.y,
                p.z,
                hold.start_s,
                hold.end_s,
                super::HOLD_SETTLE_S,
                hold.samples,
            ),
            span_s: (hold.start_s, hold.end_s),
            metrics,
            traces: vec![window(
                &self.trace,
                hold.start_s - PLOT_MARGIN_S,
                hold.end_s + PLOT_MARGIN_S,
                "hold",
            )],
        }
    }

    fn step_section(&self, i: usize, step: &super::StepSegment) -> AnalyzedSection {
        let mut metrics = vec![
            Metric::reported("start_s", step.start_s),
            Metric::reported("value", step.value),
        ];
        metrics.extend(step_metric_list(step.axis_name(), step.metrics));
        AnalyzedSection {
            name: format!("step-{}-{}", i + 1, step.axis_name()),
            description: format!(
                "{} step to {} from rest, {:.2} s to {:.2} s",
                step.axis_name(),
                step.value,
                step.start_s,
                step.end_s
            ),
            span_s: (step.start_s, step.end_s),
            metrics,
            traces: vec![window(
                &self.trace,
                step.start_s - PLOT_MARGIN_S,
                step.end_s + PLOT_MARGIN_S,
                "step",
            )],
        }
    }

    /// `{"pass", "params", "start_ns", "sections": [{"name", "description", "start_s",
    /// "end_s", "pass", "metrics", "thresholds"}], "odometry_gaps": [{"from_s", "length_s"}],
    /// "unused": [...], "damage", "not_listed": {"holds", "steps"}}`.
    pub fn json(&self, sections: &[AnalyzedSection]) -> Value {
        let list: Vec<Value> = sections
            .iter()
            .map(|s| {
                let section = section_of(s, "");
                let metrics: serde_json::Map<String, Value> = s
                    .metrics
                    .iter()
                    .map(|m| (m.name.clone(), json_number(m.value)))
                    .collect();
                let thresholds: serde_json::Map<String, Value> = s
                    .metrics
                    .iter()
                    .filter_map(|m| Some((m.name.clone(), threshold_json(m.threshold?))))
                    .collect();
                json!({
                    "name": s.name,
                    "description": s.description,
                    "start_s": json_number(s.span_s.0),
                    "end_s": json_number(s.span_s.1),
                    "pass": section.pass(),
                    "metrics": metrics,
                    "thresholds": thresholds,
                })
            })
            .collect();
        let states: Vec<Value> = self
            .states
            .iter()
            .take(MAX_LISTED_LINES)
            .map(|s| json!({"t_s": json_number(s.t), "state": s.state}))
            .collect();
        let gaps: Vec<Value> = self
            .gaps
            .iter()
            .take(MAX_LISTED_LINES)
            .map(|g| json!({"from_s": json_number(g.from_s), "length_s": json_number(g.length_s)}))
            .collect();
        json!({
            "pass": sections.iter().all(|s| section_of(s, "").pass()),
            "params": self.settings_source,
            "start_ns": self.start_ns,
            "sections": list,
            "odometry_gaps": gaps,
            "states": states,
            "unused": &self.unused[..self.unused.len().min(MAX_LISTED_LINES)],
            "damage": self.damage,
            "not_listed": {
                "holds": self.not_listed().0,
                "steps": self.not_listed().1,
                "states": beyond(self.states.len()),
                "odometry_gaps": beyond(self.gaps.len()),
                "unused": beyond(self.unused.len()),
            },
        })
    }

    /// Writes `metrics.json`, one CSV per section and `index.html` into `dir`; `source` names
    /// the recording in the page.
    pub fn write_report(
        &self,
        dir: &Path,
        sections: &[AnalyzedSection],
        source: &str,
    ) -> Result<(), ReportError> {
        report::create_dir(dir)?;
        let views: Vec<Section> = sections.iter().map(|s| section_of(s, source)).collect();
        report::write_named(
            dir,
            "metrics.json",
            serde_json::to_string_pretty(&self.json(sections))?,
        )?;
        report::write_sections(dir, &views)?;
        report::write_named(
            dir,
            "index.html",
            report::html_page(&self.page(source), &views),
        )
    }

    fn page(&self, source: &str) -> Page {
        let mut facts = vec![
            ("recording".to_owned(), source.to_owned()),
            ("params".to_owned(), self.settings_source.clone()),
            (
                "hold segments".to_owned(),
                Self::count_text(self.holds.len()),
            ),
            ("steps".to_owned(), Self::count_text(self.steps.len())),
            ("odometry gaps".to_owned(), self.gaps.len().to_string()),
        ];
        for s in self.states.iter().take(MAX_LISTED_LINES) {
            facts.push(("state".to_owned(), format!("{} from {:.2} s", s.state, s.t)));
        }
        for line in self.unused.iter().take(MAX_LISTED_LINES) {
            facts.push(("not used".to_owned(), line.clone()));
        }
        for (what, count) in self.lines_not_listed() {
            facts.push(("not listed".to_owned(), format!("{count} more {what}")));
        }
        if let Some(damage) = &self.damage {
            facts.push(("file ends early".to_owned(), damage.clone()));
        }
        Page {
            title: format!("guppy analyze: {source}"),
            heading: "guppy analyze report".to_owned(),
            facts,
            key_html: ANALYZE_KEY.to_owned(),
        }
    }

    /// The plain-text table of every section's metrics, then the unused messages.
    pub fn print_table(
        &self,
        out: &mut impl Write,
        sections: &[AnalyzedSection],
    ) -> std::io::Result<()> {
        let views: Vec<Section> = sections.iter().map(|s| section_of(s, "")).collect();
        report::print_section_table(out, &views)?;
        let (holds, steps) = self.not_listed();
        if holds + steps > 0 {
            writeln!(
                out,
                "not listed: {holds} more hold segments and {steps} more steps (the first \
                 {MAX_LISTED_SEGMENTS} of each are)"
            )?;
        }
        for s in self.states.iter().take(MAX_LISTED_LINES) {
            writeln!(out, "state {} from {:.2} s", s.state, s.t)?;
        }
        for line in self.unused.iter().take(MAX_LISTED_LINES) {
            writeln!(out, "not used: {line}")?;
        }
        for (what, count) in self.lines_not_listed() {
            writeln!(out, "not listed: {count} more {what}")?;
        }
        if let Some(damage) = &self.damage {
            writeln!(out, "the file ends early: {damage}")?;
        }
        writeln!(
            out,
            "deadband and motor bounds from {}",
            self.settings_source
        )
    }
}

/// The key to the plots of `guppy analyze`.
const ANALYZE_KEY: &str = "Plots: <b style=\"color:#1f77b4\">blue</b> is what was recorded \
    (the odometry's pose and body twist, the allocated thrust on /sim/motor_forces, the achieved \
    wrench); <b style=\"color:#ff7f0e\">orange dashed</b> is what was asked (the hold target \
    while one is in force, /cmd_vel, the desired wrench); the applied thrust is not recorded; \
    <b style=\"color:#d62728\">red dotted</b> lines are the params' thrust bounds and the \
    <b style=\"color:#d62728\">red bands</b> mark the samples with a motor at a bound. World \
    frame ENU (odom), body frame FLU (base_link). Samples are at the odometry's times; each \
    section's are in the CSV linked above its plots.";

fn section_of<'a>(s: &'a AnalyzedSection, vehicle: &'a str) -> Section<'a> {
    Section {
        name: &s.name,
        description: &s.description,
        vehicle,
        metrics: &s.metrics,
        traces: &s.traces,
        xy_path: false,
    }
}

/// How many of `count` are beyond [`MAX_LISTED_LINES`].
fn beyond(count: usize) -> usize {
    count.saturating_sub(MAX_LISTED_LINES)
}

fn json_number(value: f64) -> Value {
    serde_json::Number::from_f64(value).map_or(Value::Null, Value::Number)
}

fn threshold_json(threshold: guppy_sim::scenario::Threshold) -> Value {
    report::threshold_json(Some(threshold))
}
