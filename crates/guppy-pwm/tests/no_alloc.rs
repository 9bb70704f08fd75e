//! The output's tick calls allocate nothing, with pulses changing every tick, while writes
//! fail, and while arming or disabled.
#![allow(clippy::unwrap_used, missing_docs)]

use guppy_control::VehicleState;
use guppy_control::tick::{OutputCommand, ThrusterOutput};
use guppy_pwm::{Pca9685Model, Pca9685Output, PwmConfig};

#[global_allocator]
static GLOBAL: guppy_alloc_count::CountingAllocator = guppy_alloc_count::CountingAllocator;

fn allocations() -> u64 {
    let counts = guppy_alloc_count::counts();
    counts.allocations + counts.frees
}

#[test]
fn update_allocates_nothing() {
    let chip = Pca9685Model::new();
    let mut out = Pca9685Output::start(chip.clone(), PwmConfig::default_for(8), 0).unwrap();
    let mut throttles = [0.0; 8];
    let before = allocations();
    for tick in 0..5000u64 {
        let now = tick * 1_000_000;
        for (i, t) in throttles.iter_mut().enumerate() {
            *t = ((tick + i as u64) % 21) as f64 / 10.0 - 1.0;
        }
        if tick % 97 == 0 {
            chip.fail_next(3, libc::EIO);
        }
        let state = if tick % 500 < 20 {
            VehicleState::Disabled
        } else {
            VehicleState::Teleop
        };
        let command = OutputCommand {
            throttles: &throttles,
            enabled: state.drives(),
            state,
            new_input: tick % 3 == 0,
        };
        out.board_status(now);
        out.update(now, &command);
    }
    let status = out.status();
    assert_eq!(allocations(), before);
    assert!(status.armed && status.write_errors > 0 && status.writes > 10_000);
}
