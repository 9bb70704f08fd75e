//! Proves that a solve never touches the heap: a counting global allocator records every
//! allocation made on this thread while the allocator solves thousands of wrenches.

use guppy_control::allocation::Allocator;
use guppy_control::geometry::motor_coefficients;

mod common;
use nalgebra::{Matrix6, Vector6};

#[global_allocator]
static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

/// Allocations and frees made on this thread so far.
fn allocations() -> u64 {
    let counts = guppy_alloc_count::counts();
    counts.allocations + counts.frees
}

#[test]
fn solve_does_not_allocate() {
    let poses = common::guppy_poses();
    let a = motor_coefficients(&poses);
    let mut allocator = Allocator::new(&a, &Matrix6::identity(), 0.1, &[-49.4; 8], &[64.2; 8])
        .expect("valid problem");

    // Deterministic wrenches from small (unsaturated) to far beyond reach, plus a NaN.
    let mut rng = guppy_control::rng::SplitMix64::new(0x2545_f491_4f6c_dd1d);
    let mut next = move || rng.next_symmetric();
    let wrenches: Vec<Vector6<f64>> = (0..10_000)
        .map(|i| {
            let scale = [5.0, 80.0, 400.0][i % 3];
            Vector6::from_fn(|_, _| next() * scale)
        })
        .chain(std::iter::once(Vector6::repeat(f64::NAN)))
        .collect();

    let probe = allocations();
    drop(std::hint::black_box(vec![0u8; 16]));
    assert!(allocations() > probe, "the counter must see allocations");

    let before = allocations();
    let mut saturated = 0;
    for wrench in &wrenches {
        let result = allocator.solve(wrench);
        saturated += usize::from(result.any_saturated());
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "solve() allocated {} times",
        after - before
    );
    assert!(
        saturated > 3000,
        "the workload must exercise the active set"
    );
}

/// The whole tick: PIDs, feed-forward, station keeping (including hold commands and mode
/// changes), allocation and the T200 curve, after construction.
#[test]
fn tick_does_not_allocate() {
    use guppy_control::controller::{ChassisController, Inputs, Odometry};
    use guppy_control::params::PidGains;
    use guppy_control::station_keeping::{HoldCommand, HoldType, Pose};
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};

    let mut params = common::guppy_params();
    params.pid_gains_vel_linear = PidGains::new(200.0, 20.0, 1.0);
    params.pid_gains_pose_linear = PidGains::new(300.0, 5.0, 12.0);
    params.drag_coefficients = Vector6::repeat(0.8);
    params.drag_areas = Vector6::repeat(0.1);
    let mut controller = ChassisController::new(&params).expect("valid");

    let inputs: Vec<(Inputs, f64)> = (0..10_000)
        .map(|k| {
            let t = k as f64 * 0.001;
            let phase = (t * 0.7).sin();
            let mut inputs = Inputs {
                command: Vector6::new(
                    0.4 * phase,
                    0.0,
                    0.2 * (t * 0.3).cos(),
                    0.0,
                    0.0,
                    0.3 * phase,
                ),
                odometry: Odometry {
                    position: Vector3::new(t * 0.1, 0.02 * phase, -1.0),
                    orientation: *UnitQuaternion::from_euler_angles(0.1 * phase, -0.05, t)
                        .quaternion(),
                    twist: Vector6::new(0.3 * phase, 0.01, 0.0, 0.0, 0.02, 0.1),
                },
                enabled: k % 2500 != 0,
                hold_command: None,
            };
            if k % 1000 == 500 {
                inputs.hold_command = Some(HoldCommand {
                    kind: HoldType::from_u8((k / 1000 % 4) as u8).expect("0..4"),
                    pose: Pose {
                        position: Vector3::new(1.0, -1.0, 0.5),
                        orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, 0.5),
                    },
                });
            }
            if k == 7777 {
                inputs.odometry.orientation = Quaternion::new(f64::NAN, 0.0, 0.0, 0.0);
            }
            (inputs, 0.001)
        })
        .collect();

    let before = allocations();
    let mut active = 0;
    let mut saturated = 0;
    for (inputs, dt) in &inputs {
        let out = controller.tick(inputs, *dt);
        active += usize::from(out.active);
        saturated += usize::from(out.allocation.any_saturated());
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "tick() allocated {} times",
        after - before
    );
    assert!(
        active > 9000 && saturated > 0,
        "active {active}, saturated {saturated}"
    );
}
