//! The identification's input: odometry and allocated thrusts as time series, from a
//! recording ([`guppy_bag::Recording`]) or built directly.

use nalgebra::{UnitQuaternion, Vector6};

use super::IdentifyError;
use super::signal::HeldSeries;
use guppy_bag::Recording;

/// One odometry sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometrySample {
    /// Measurement time (s, from the recording's first odometry stamp).
    pub t_s: f64,
    /// Attitude, world ENU <- body FLU.
    pub orientation: UnitQuaternion<f64>,
    /// Body twist `[u, v, w, p, q, r]` (m/s, rad/s, body FLU).
    pub twist: Vector6<f64>,
}

/// Odometry and the allocated thrust per motor, on one clock.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IdentData {
    /// Odometry in time order, one per stamp.
    pub odometry: Vec<OdometrySample>,
    /// Allocated thrust per motor (N), each value held until the next.
    pub motors: Vec<HeldSeries>,
    /// What was dropped while reading (non-finite or repeated messages).
    pub notes: Vec<String>,
}

/// The odometry on `odometry_topic` (by header stamp) and the thrusts on
/// `{motor_prefix}0` .. `{motor_prefix}{motors - 1}` (by log time) of `recording`.
pub fn from_recording(
    recording: &Recording,
    odometry_topic: &str,
    motor_prefix: &str,
    motors: usize,
) -> Result<IdentData, IdentifyError> {
    let messages = recording.odometry(odometry_topic);
    if messages.is_empty() {
        return Err(IdentifyError::NoOdometry {
            topic: odometry_topic.to_owned(),
            topics: recording.topics.keys().cloned().collect(),
        });
    }
    let mut raw: Vec<(i64, UnitQuaternion<f64>, Vector6<f64>)> = Vec::new();
    let mut dropped = 0;
    for m in messages {
        let o = &m.message;
        let q = &o.pose.pose.orientation;
        let quaternion = nalgebra::Quaternion::new(q.w, q.x, q.y, q.z);
        let twist = Vector6::from(&o.twist.twist);
        let norm = quaternion.norm();
        if !(norm.is_finite() && norm > 0.5 && twist.iter().all(|v| v.is_finite())) {
            dropped += 1;
            continue;
        }
        raw.push((
            o.header.stamp.as_nanos(),
            UnitQuaternion::from_quaternion(quaternion),
            twist,
        ));
    }
    raw.sort_by_key(|r| r.0);
    let before = raw.len();
    raw.dedup_by_key(|r| r.0);
    let t0 = raw.first().map(|r| r.0).unwrap_or(0);
    let mut data = IdentData::default();
    note(
        &mut data.notes,
        dropped,
        "odometry messages with a non-finite or zero pose/twist",
    );
    note(
        &mut data.notes,
        before - raw.len(),
        "odometry messages repeating a stamp",
    );
    data.odometry = raw
        .iter()
        .map(|(ns, q, nu)| OdometrySample {
            t_s: (ns - t0) as f64 * 1e-9,
            orientation: *q,
            twist: *nu,
        })
        .collect();
    for motor in 0..motors {
        let topic = format!("{motor_prefix}{motor}");
        let series = motor_series(recording, &topic, t0, &mut data.notes)?;
        data.motors.push(series);
    }
    Ok(data)
}

fn note(notes: &mut Vec<String>, count: usize, what: &str) {
    if count > 0 {
        notes.push(format!("{count} {what} dropped"));
    }
}

fn motor_series(
    recording: &Recording,
    topic: &str,
    t0_ns: i64,
    notes: &mut Vec<String>,
) -> Result<HeldSeries, IdentifyError> {
    let messages = recording.float32(topic);
    if messages.is_empty() {
        return Err(IdentifyError::NoThrust {
            topic: topic.to_owned(),
        });
    }
    let mut points: Vec<(u64, f64)> = Vec::with_capacity(messages.len());
    let mut dropped = 0;
    for m in messages {
        let value = f64::from(m.message.data);
        if value.is_finite() && value.abs() < 1e6 {
            points.push((m.log_time_ns, value));
        } else {
            dropped += 1;
        }
    }
    note(
        notes,
        dropped,
        &format!("{topic} messages non-finite or over 1e6 N"),
    );
    points.sort_by_key(|p| p.0);
    Ok(HeldSeries {
        t_s: points
            .iter()
            .map(|(ns, _)| (i128::from(*ns) - i128::from(t0_ns)) as f64 * 1e-9)
            .collect(),
        value: points.iter().map(|(_, v)| *v).collect(),
    })
}

/// Contiguous runs of odometry: a new segment starts after a gap over `max_gap_s`.
pub fn segments(odometry: &[OdometrySample], max_gap_s: f64) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=odometry.len() {
        if i == odometry.len() || odometry[i].t_s - odometry[i - 1].t_s > max_gap_s {
            if i > start {
                out.push(start..i);
            }
            start = i;
        }
    }
    out
}
