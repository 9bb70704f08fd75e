//! The benchmark code's contract (counts, fractions, table layout, the CSV round trip) and the
//! allocator as the controller runs it. Nothing here asserts on a time.

#[path = "../../guppy-control/tests/common/mod.rs"]
mod common;

use guppy_control::allocation::Allocator;
use guppy_control::controller::ChassisController;
use guppy_design::bench::workload::{self, Workload};
use guppy_design::bench::{ticks, timing};

#[test]
fn a_disabled_motor_is_held_at_zero_and_the_others_take_over() {
    let mut params = common::guppy_params();
    let wrench = nalgebra::Vector6::new(0.0, 0.0, 30.0, 0.0, 0.0, 0.0);
    let all = Allocator::from_params_as_run(&params)
        .expect("allocates")
        .solve(&wrench);
    assert!(all.thrust()[4].abs() > 1.0, "m4 heaves: {:?}", all.thrust());
    params.disabled_motors = vec![4];
    let mut allocator = Allocator::from_params_as_run(&params).expect("allocates");
    assert_eq!(
        (allocator.lower_bounds()[4], allocator.upper_bounds()[4]),
        (0.0, 0.0)
    );
    assert_eq!(allocator.upper_bounds()[3], params.motor_upper_bounds[3]);
    let held = allocator.solve(&wrench);
    assert_eq!(held.thrust()[4], 0.0);
    assert!(
        (held.achieved[2] - all.achieved[2]).abs() < 0.05 * all.achieved[2].abs(),
        "the other verticals make up for it: {} vs {}",
        held.achieved,
        all.achieved
    );
}

#[test]
fn allocator_timing_counts_every_solve_of_every_pass() {
    let allocator = Allocator::from_params(&common::guppy_params()).expect("allocates");
    let wrenches = workload::generate(Workload::Random, &allocator);
    let rows = timing::workload_rows("guppy", &allocator, &[Workload::Random], 2);
    let t = &rows[0].timing;
    assert_eq!(
        (rows[0].vehicle.as_str(), rows[0].workload.as_str()),
        ("guppy", "random")
    );
    assert_eq!(t.solves, 2 * wrenches.len());
    let expected = workload::saturated_fraction(&wrenches, &allocator);
    assert!((t.saturated_fraction - expected).abs() < 0.02, "{t:?}");
    assert!(t.median_ns <= t.p99_ns && t.p99_ns <= t.max_ns, "{t:?}");
    assert!(t.mean_iterations >= 1.0 && f64::from(t.max_iterations) >= t.mean_iterations);
    let mut table = Vec::new();
    timing::print_table(&mut table, &rows).expect("table");
    let table = String::from_utf8(table).expect("UTF-8");
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 3, "{table}");
    assert!(
        lines[0].starts_with("vehicle")
            && lines[1].starts_with(&format!("{:<16} {:<12} ", "guppy", "random"))
    );
    assert!(lines[2].starts_with("(clock overhead "), "{table}");
}

#[test]
fn tick_timing_runs_one_tick_per_input() {
    let inputs = ticks::tick_inputs(3.0);
    assert_eq!(inputs.len(), 3000);
    assert_eq!(
        inputs.iter().filter(|i| i.hold_command.is_some()).count(),
        1,
        "a hold command every 5 s, at 2.5 s"
    );
    let mut controller = ChassisController::new(&common::guppy_params()).expect("controller");
    let timing = ticks::time_ticks("guppy", &mut controller, &inputs);
    assert_eq!(timing.ticks, 3000);
    assert!((0.0..=1.0).contains(&timing.saturated_fraction));
    let mut table = Vec::new();
    ticks::print_tick_table(&mut table, &[timing]).expect("table");
    let table = String::from_utf8(table).expect("UTF-8");
    assert_eq!(table.lines().count(), 2);
    assert!(
        table
            .lines()
            .nth(1)
            .is_some_and(|l| l.starts_with(&format!("{:<16} {:>8} ", "guppy", 3000)))
    );
}

#[test]
fn a_written_workload_reads_back_bit_for_bit() {
    let allocator = Allocator::from_params(&common::guppy_params()).expect("allocates");
    let wrenches = workload::generate(Workload::Trajectory, &allocator);
    let mut csv = Vec::new();
    workload::write_csv(&mut csv, Workload::Trajectory, &wrenches).expect("CSV");
    let text = String::from_utf8(csv).expect("UTF-8");
    assert!(text.starts_with("# trajectory workload: Fx,Fy,Fz,Tx,Ty,Tz"));
    let read: Vec<nalgebra::Vector6<f64>> = text
        .lines()
        .skip(1)
        .map(|line| {
            let values: Vec<f64> = line
                .split(',')
                .map(|v| v.parse().expect("number"))
                .collect();
            nalgebra::Vector6::from_column_slice(&values)
        })
        .collect();
    assert_eq!(read, wrenches);
}
