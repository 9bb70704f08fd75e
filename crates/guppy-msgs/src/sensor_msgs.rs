//! `sensor_msgs`: the IMU and the pressure sensor, as the node reads them.

use serde::{Deserialize, Serialize};

use crate::geometry_msgs::{Quaternion, Vector3};
use crate::ros_message;
use crate::std_msgs::Header;

/// `sensor_msgs/msg/Imu` (REP-145): orientation of the IMU's frame in a world frame (ENU),
/// angular velocity (rad/s) and linear acceleration (m/s^2) in the IMU's frame. A covariance
/// whose first element is -1 says the quantity is not given (orientation from a gyro-only
/// unit, for one); all zeros says it is unknown.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Stamp and the IMU's frame.
    pub header: Header,
    /// Orientation world <- IMU frame.
    pub orientation: Quaternion,
    /// Row-major 3 x 3 covariance about x, y, z (rad^2).
    pub orientation_covariance: [f64; 9],
    /// Angular velocity in the IMU's frame (rad/s).
    pub angular_velocity: Vector3,
    /// Row-major 3 x 3 covariance ((rad/s)^2).
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration in the IMU's frame, gravity included (m/s^2).
    pub linear_acceleration: Vector3,
    /// Row-major 3 x 3 covariance ((m/s^2)^2).
    pub linear_acceleration_covariance: [f64; 9],
}

/// `sensor_msgs/msg/FluidPressure`: absolute pressure (Pa), not gauge.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FluidPressure {
    /// Stamp and the sensor's frame.
    pub header: Header,
    /// Absolute pressure (Pa).
    pub fluid_pressure: f64,
    /// Its variance (Pa^2); 0 is unknown.
    pub variance: f64,
}

ros_message!(
    Imu,
    "sensor_msgs",
    "Imu",
    "RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b"
);
ros_message!(
    FluidPressure,
    "sensor_msgs",
    "FluidPressure",
    "RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RosMessage;

    #[test]
    fn names_follow_the_ros_convention() {
        assert_eq!(Imu::dds_type_name(), "sensor_msgs::msg::dds_::Imu_");
        assert_eq!(
            FluidPressure::ros_type_name(),
            "sensor_msgs/msg/FluidPressure"
        );
    }
}
