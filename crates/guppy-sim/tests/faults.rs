//! Thruster faults found at run time (guppy-control's `fault` detector in the vehicle's tick)
//! against the simulated vehicles: the right motor named and dropped in time, the hold
//! recovered; and no detection under a steady current, bad model figures, a saturated
//! allocation or a thrust too small to tell. The full per-motor sweep is
//! `guppy sim --scenario thruster-fail` (docs/thruster-faults.md); this runs two motors.

use guppy_sim::SimVehicle;
use guppy_sim::fault_scenario::{FaultCase, run_on_motors};
use guppy_sim::scenario::{self, LoopSettings, ScenarioKind};
use nalgebra::Vector3;

mod common;

fn setup(vehicle: SimVehicle) -> (guppy_control::params::ChassisControllerParams, LoopSettings) {
    let params = vehicle.params().expect("built-in params load").params;
    let settings = LoopSettings::defaults(params.motor_count()).expect("defaults");
    (params, settings)
}

#[test]
fn a_dead_or_weak_thruster_is_named_dropped_and_the_hold_recovers() {
    // A horizontal and a vertical thruster on each vehicle.
    for vehicle in SimVehicle::ALL {
        let (params, settings) = setup(vehicle);
        let config = common::config(vehicle);
        let outcomes = run_on_motors(&params, &config, &settings, &[1, 4]).expect("runs");
        for o in &outcomes {
            let label = format!("{} motor {} {:?}", vehicle.name(), o.motor, o.case);
            assert_eq!(
                o.early_detections, 0,
                "{label}: false alarm before the fault"
            );
            assert!(!o.named_wrong(), "{label}: named {:?}", o.detection);
            // In a hold every detectable fault must be found in time. During a surge step (the
            // test pauses while the reference accelerates) a dead horizontal thruster can go
            // unfound: Guppy's motor 1 has been since the pose integral holds still while an
            // axis moves (station keeping's MOVING_FACTOR); a known gap, in
            // docs/thruster-faults.md. It must still never be named wrong or early.
            if o.detectable && o.case != FaultCase::DeadSurge {
                assert!(
                    o.named_right(),
                    "{label}: not found ({} N)",
                    o.thrust_before_n
                );
                let t = o.detection_time_s.expect("found");
                assert!(t <= o.case.goal_s() + 1.5, "{label}: found after {t} s");
            }
            if let Some((rms, max, attitude)) = o.recovered {
                assert!(
                    rms <= 0.05 && max <= 0.15 && attitude <= 2.0,
                    "{label}: {rms} {max} {attitude}"
                );
            }
        }
        // Guppy's vertical thrusters carry its 45 N of net buoyancy: each case must be found.
        if vehicle == SimVehicle::Guppy {
            let vertical = outcomes.iter().filter(|o| o.motor == 4);
            assert!(vertical.clone().all(|o| o.named_right()), "{outcomes:?}");
        }
    }
}

#[test]
fn the_bluerov2_vertical_thrusters_in_a_hold_are_too_small_to_tell() {
    // The BlueROV2 Heavy is within 1 N of neutral: its vertical thrusters carry a quarter
    // Newton each in a hold. Losing one costs nothing, and the detector says nothing.
    let (params, settings) = setup(SimVehicle::Bluerov2Heavy);
    let config = common::config(SimVehicle::Bluerov2Heavy);
    let outcomes = run_on_motors(&params, &config, &settings, &[5]).expect("runs");
    let hold = outcomes
        .iter()
        .find(|o| o.case == FaultCase::DeadHold)
        .expect("the dead-hold case ran");
    assert!(!hold.detectable, "{hold:?}");
    assert!(hold.detection.is_none(), "{hold:?}");
    let (rms, max, _) = hold.recovered.expect("a hold case");
    assert!(rms <= 0.05 && max <= 0.15, "{hold:?}");
}

#[test]
fn no_detection_under_a_steady_current_bad_model_figures_or_saturation() {
    for vehicle in SimVehicle::ALL {
        let (params, settings) = setup(vehicle);
        let nominal = common::config(vehicle);
        let mut current = nominal.clone();
        current.current.velocity_world_m_s = Vector3::new(0.15, 0.15, 0.0);
        // The controller's model is the params file's: the simulated vehicle heavier, with
        // twice the damping, is a bad mass and drag figure to it.
        let mut bad_model = nominal.clone();
        bad_model.vehicle.mass_kg *= 1.3;
        bad_model.vehicle.volume_m3 *= 1.3;
        bad_model.vehicle.linear_damping *= 2.0;
        bad_model.vehicle.quadratic_damping *= 2.0;
        let runs = [
            (ScenarioKind::Hold, &current, "current"),
            (ScenarioKind::Steps, &bad_model, "bad model"),
            (ScenarioKind::Square, &bad_model, "bad model"),
            (ScenarioKind::Saturation, &nominal, "saturation"),
        ];
        for (kind, config, what) in runs {
            let result =
                scenario::run(kind, vehicle.name(), &params, config, &settings).expect("runs");
            let found: Vec<_> = result.traces.iter().flat_map(|t| &t.detections).collect();
            assert!(
                found.is_empty(),
                "{} {} ({what}): {found:?}",
                vehicle.name(),
                kind.name()
            );
        }
    }
}
