//! The simulated IMU, pressure sensor and DVL: off unless enabled, their rates, the pressure
//! of the true depth, the DVL's lost pings, and no change to the other streams' noise.

mod common;

use common::config;
use guppy_sim::{SimVehicle, Simulator};

fn drain<T>(pop: impl FnMut() -> Option<T>) -> Vec<T> {
    std::iter::from_fn(pop).collect()
}

#[test]
fn sensors_are_off_unless_the_vehicle_file_enables_them() {
    let mut sim = Simulator::new(&config(SimVehicle::Guppy)).expect("valid");
    for _ in 0..1000 {
        sim.step().expect("steps");
    }
    assert!(sim.pop_imu().is_none() && sim.pop_pressure().is_none() && sim.pop_dvl().is_none());
}

#[test]
fn rates_depth_and_lost_pings() {
    let mut c = config(SimVehicle::Guppy);
    c.sensors.imu.enabled = true;
    c.sensors.pressure.enabled = true;
    c.sensors.dvl.enabled = true;
    c.sensors.dvl.dropout_probability = 0.5;
    let odometry_only = Simulator::new(&config(SimVehicle::Guppy)).expect("valid");
    let mut sim = Simulator::new(&c).expect("valid");
    let (mut imu, mut pressure, mut dvl) = (Vec::new(), Vec::new(), Vec::new());
    let mut worst_pa: f64 = 0.0;
    for _ in 0..10_000 {
        sim.step().expect("steps");
        imu.extend(drain(|| sim.pop_imu()));
        for p in drain(|| sim.pop_pressure()) {
            // 2 m below the surface at the start; the buoyant vehicle rises, so compare with
            // the depth when the sample was taken: no later than now, within a few mm.
            let depth = c.sensors.pressure.surface_z_m - sim.body().position_world_m.z;
            let expected = c.sensors.pressure.surface_pressure_pa
                + c.vehicle.water_density_kg_m3 * c.vehicle.gravity_m_s2 * depth;
            worst_pa = worst_pa.max((p.pressure_pa - expected).abs());
            pressure.push(p);
        }
        dvl.extend(drain(|| sim.pop_dvl()));
    }
    // 10 s: 100 Hz, 25 Hz, 10 Hz with half the pings lost (binomial, 100 draws).
    assert!((999..=1001).contains(&imu.len()), "{}", imu.len());
    assert!((249..=251).contains(&pressure.len()), "{}", pressure.len());
    assert!((25..=75).contains(&dvl.len()), "{}", dvl.len());
    // 20 Pa of noise, and the vehicle's rise during the 40 ms latency (under 0.3 m/s).
    assert!(
        worst_pa < 5.0 * 20.0 + 1000.0 * 9.81 * 0.3 * 0.04,
        "{worst_pa}"
    );
    // The sensors' own streams: the odometry's noise is the same with them on.
    let mut other = odometry_only;
    let mut again = Simulator::new(&c).expect("valid");
    for _ in 0..100 {
        other.step().expect("steps");
        again.step().expect("steps");
    }
    let first = other.pop_odometry();
    assert!(first.is_some());
    assert_eq!(first, again.pop_odometry());
}
