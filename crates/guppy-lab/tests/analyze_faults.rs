//! `guppy analyze` finds a thruster fault in a recording: a simulated hold whose front vertical
//! thruster dies at 10 s, recorded with the vehicle's own detector off (as a bag from a vehicle
//! without it), then analysed with the vehicle's params; and a healthy hold gives none.

use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
use guppy_lab::analyze::{AnalyzeSettings, analyze};
use guppy_lab::record::write_recording;
use guppy_msgs::topics::DEFAULT_ODOM_TOPIC;
use guppy_sim::SimVehicle;
use guppy_sim::scenario::{ClosedLoop, ScenarioKind, ScenarioResult};
use nalgebra::{UnitQuaternion, Vector3};

/// A 30 s recorded hold of guppy, `dead` dying at 10 s if given; the analysis's detections.
fn analysed(dead: Option<usize>, name: &str) -> Vec<(f64, usize)> {
    let params = SimVehicle::Guppy.params().expect("params").params;
    let config = guppy_sim::load_builtin(SimVehicle::Guppy)
        .expect("vehicle")
        .config;
    let mut cl = ClosedLoop::new(&params, &config).expect("loop");
    cl.vehicle().set_fault_detector(None);
    while !cl.last_decision().is_some_and(|d| d.active()) {
        cl.tick().expect("tick");
    }
    cl.request_hold(HoldCommand {
        kind: HoldType::Global,
        pose: Pose {
            position: Vector3::zeros(),
            orientation: UnitQuaternion::identity(),
        },
    });
    cl.run_until(10.0, |_, _| {}).expect("runs");
    if let Some(motor) = dead {
        cl.sim().set_thrust_fraction(motor, 0.0).expect("motor");
    }
    cl.run_until(30.0, |_, _| {}).expect("runs");
    let result = ScenarioResult {
        kind: ScenarioKind::Hold,
        vehicle: "guppy".to_owned(),
        metrics: Vec::new(),
        traces: vec![cl.into_trace(name)],
    };
    let path =
        std::env::temp_dir().join(format!("guppy-faults-{name}-{}.mcap", std::process::id()));
    write_recording(&path, &[result], 0).expect("recorded");
    let recording = guppy_bag::read_recording(&path).expect("reads");
    std::fs::remove_file(&path).ok();
    let settings = AnalyzeSettings::from_params(&params, "guppy");
    let analysis = analyze(&recording, DEFAULT_ODOM_TOPIC, &settings).expect("analyses");
    let count = analysis
        .summary_metrics()
        .iter()
        .find(|m| m.name == "fault_detections")
        .map(|m| m.value);
    let found: Vec<(f64, usize)> = analysis
        .trace
        .detections
        .iter()
        .map(|(t, d)| (*t, d.motor))
        .collect();
    assert_eq!(count, Some(found.len() as f64), "the summary counts them");
    found
}

#[test]
fn a_recorded_dead_thruster_is_found_and_a_healthy_hold_gives_none() {
    let found = analysed(Some(4), "dead");
    let first = found.first().copied().expect("a detection");
    assert_eq!(first.1, 4, "{found:?}");
    // Recording times start at the first message; the fault is 10 s into the run.
    assert!(found.iter().all(|f| f.1 == 4), "{found:?}");
    assert!((9.0..13.0).contains(&first.0), "found at {} s", first.0);
    assert!(analysed(None, "healthy").is_empty());
}
