//! `guppy sim-node`: the simulated vehicle over ROS 2 (motor forces in, odometry and the
//! sensors the vehicle file switches on out), playing Gazebo's part.

use std::path::PathBuf;

use guppy_node::ros_env::RosEnv;
use guppy_sim::SimVehicle;
use guppy_sim_node::{SimNodeOptions, run_sim_node};

use crate::InputError;
use crate::node_cmd::seconds;

/// Arguments of `guppy sim-node`.
#[derive(clap::Args, Debug)]
pub struct SimNodeArgs {
    /// Built-in simulated vehicle: guppy or bluerov2-heavy.
    #[arg(
        long,
        value_name = "NAME",
        value_parser = crate::vehicles::parse,
        conflicts_with = "model",
        required_unless_present = "model"
    )]
    vehicle: Option<SimVehicle>,
    /// Simulated-vehicle file (ROS 2 params for node guppy_sim) instead of a built-in one.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Node name.
    #[arg(long, default_value = guppy_sim::SIM_NODE_NAME)]
    node_name: String,
    /// Node namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Odometry topic.
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_ODOM_TOPIC)]
    odom_topic: String,
    /// Ground-truth topic (nav_msgs/Odometry of the true state).
    #[arg(long, default_value = guppy_msgs::topics::GROUND_TRUTH_TOPIC)]
    truth_topic: String,
    /// Publish no odometry: the node then has only the IMU, pressure and DVL the vehicle file
    /// (or --sensor) switches on.
    #[arg(long)]
    no_odometry: bool,
    /// Switch a simulated sensor on over the vehicle file: imu, pressure or dvl (repeatable).
    #[arg(long, value_name = "NAME", value_parser = ["imu", "pressure", "dvl"])]
    sensor: Vec<String>,
    /// IMU topic (sensor_msgs/Imu).
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_IMU_TOPIC)]
    imu_topic: String,
    /// Pressure topic (sensor_msgs/FluidPressure).
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_PRESSURE_TOPIC)]
    pressure_topic: String,
    /// DVL topic (geometry_msgs/TwistWithCovarianceStamped).
    #[arg(long, default_value = guppy_msgs::topics::DEFAULT_DVL_TOPIC)]
    dvl_topic: String,
    /// Seed of the noise and current.
    #[arg(long)]
    seed: Option<u64>,
    /// Odometry without noise.
    #[arg(long)]
    noiseless: bool,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S")]
    run_for: Option<f64>,
}

/// `guppy sim-node`.
pub fn run_sim_node_cmd(args: SimNodeArgs) -> anyhow::Result<()> {
    let loaded = match (&args.vehicle, &args.model) {
        (Some(vehicle), _) => guppy_sim::load_builtin(*vehicle)?,
        (None, Some(path)) => guppy_sim::load_sim_file(path)?,
        (None, None) => return Err(InputError("give --vehicle or --model".to_owned()).into()),
    };
    crate::output::warn_each("vehicle", &loaded.warnings);
    let mut sim = loaded.config;
    if let Some(seed) = args.seed {
        sim.seed = seed;
    }
    if args.noiseless {
        sim.odometry = sim.odometry.noiseless();
    }
    for name in &args.sensor {
        match name.as_str() {
            "imu" => sim.sensors.imu.enabled = true,
            "pressure" => sim.sensors.pressure.enabled = true,
            "dvl" => sim.sensors.dvl.enabled = true,
            other => {
                return Err(
                    InputError(format!("--sensor {other}: not imu, pressure or dvl")).into(),
                );
            }
        }
    }
    let env = RosEnv::from_env()?;
    let summary = run_sim_node(
        SimNodeOptions {
            node_name: args.node_name,
            namespace: args.namespace,
            sim,
            odom_topic: args.odom_topic,
            truth_topic: args.truth_topic,
            publish_odometry: !args.no_odometry,
            imu_topic: args.imu_topic,
            pressure_topic: args.pressure_topic,
            dvl_topic: args.dvl_topic,
            run_for: seconds(args.run_for, "--run-for")?,
            stop: crate::stop_on_signals()?,
        },
        env,
    )?;
    tracing::info!(
        "sim-node stopped at {:.2} s simulated: {} odometry, {} IMU, {} pressure, {} DVL \
         messages, {} force messages ({} rejected), {:.3} s dropped",
        summary.sim_time_s,
        summary.odometry_published,
        summary.sensors_published[0],
        summary.sensors_published[1],
        summary.sensors_published[2],
        summary.forces_received,
        summary.forces_rejected,
        summary.dropped_s
    );
    Ok(())
}
