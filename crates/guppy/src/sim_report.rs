//! The scenarios' results: the table, `metrics.json` and the HTML report.

use guppy_sim::scenario::{ScenarioResult, Threshold, Trace};
use serde_json::{Value, json};
use std::io::Write;
use std::path::Path;

fn threshold_json(threshold: Option<Threshold>) -> Value {
    match threshold {
        Some(Threshold::AtMost(v)) => json!({"max": v}),
        Some(Threshold::AtLeast(v)) => json!({"min": v}),
        None => Value::Null,
    }
}

fn threshold_text(threshold: Option<Threshold>) -> String {
    match threshold {
        Some(Threshold::AtMost(v)) => format!("<= {v}"),
        Some(Threshold::AtLeast(v)) => format!(">= {v}"),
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

/// The plain-text table: scenario, metric, value, threshold, pass.
pub fn print_table(out: &mut impl Write, results: &[ScenarioResult]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<13} {:<34} {:>12} {:>10} {:>5}",
        "scenario", "metric", "value", "threshold", "pass"
    )?;
    for result in results {
        for metric in &result.metrics {
            writeln!(
                out,
                "{:<13} {:<34} {:>12.4} {:>10} {:>5}",
                result.kind.name(),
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
    let passed = results.iter().filter(|r| r.pass()).count();
    writeln!(out, "{passed} of {} scenarios pass", results.len())
}

/// Writes `metrics.json`, one CSV per trace (`<scenario>-<run>.csv`) and `index.html` into
/// `dir`.
pub fn write_report(dir: &Path, results: &[ScenarioResult], json: &Value) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(
        dir.join("metrics.json"),
        serde_json::to_string_pretty(json)?,
    )?;
    for result in results {
        for trace in &result.traces {
            let name = format!("{}-{}.csv", result.kind.name(), trace.label);
            std::fs::write(dir.join(name), trace_csv(trace))?;
        }
    }
    Ok(())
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
