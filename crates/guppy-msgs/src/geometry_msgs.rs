//! `geometry_msgs`: vectors, poses, twists and wrenches.

use serde::{Deserialize, Serialize};

use crate::ros_message;
use crate::std_msgs::Header;

/// `geometry_msgs/msg/Vector3`: a free vector (units and frame by context).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x component.
    pub x: f64,
    /// y component.
    pub y: f64,
    /// z component.
    pub z: f64,
}

/// `geometry_msgs/msg/Point`: a position (m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// z (m).
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`, in ROS order (x, y, z, w). The default is the identity.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x (vector part).
    pub x: f64,
    /// y (vector part).
    pub y: f64,
    /// z (vector part).
    pub z: f64,
    /// w (scalar part).
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// `geometry_msgs/msg/Pose`: position and orientation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position (m).
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/Twist`: linear (m/s) and angular (rad/s) velocity. On `/cmd_vel`, body
/// frame FLU.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity (m/s).
    pub linear: Vector3,
    /// Angular velocity (rad/s).
    pub angular: Vector3,
}

/// `geometry_msgs/msg/Wrench`: force (N) and torque (N m).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force (N).
    pub force: Vector3,
    /// Torque (N m).
    pub torque: Vector3,
}

/// `geometry_msgs/msg/WrenchStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WrenchStamped {
    /// Stamp and frame (`base_link` for the controller's wrenches).
    pub header: Header,
    /// The wrench.
    pub wrench: Wrench,
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseStamped {
    /// Stamp and frame (`odom` for the controller's hold target).
    pub header: Header,
    /// The pose: position (m) and orientation (frame <- body).
    pub pose: Pose,
}

/// A row-major 6 x 6 covariance (`float64[36]`): a fixed-size array, serialised without a
/// length, as CDR has it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Covariance(pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Self {
        Self([0.0; 36])
    }
}

impl Serialize for Covariance {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut tuple = serializer.serialize_tuple(36)?;
        for value in &self.0 {
            tuple.serialize_element(value)?;
        }
        tuple.end()
    }
}

impl<'de> Deserialize<'de> for Covariance {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Covariance;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("36 numbers")
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Covariance, A::Error> {
                let mut values = [0.0; 36];
                for (i, value) in values.iter_mut().enumerate() {
                    *value = seq
                        .next_element()?
                        .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
                }
                Ok(Covariance(values))
            }
        }
        deserializer.deserialize_tuple(36, Visitor)
    }
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Covariance over x, y, z, rotation about x, y, z (m^2, rad^2).
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Covariance over the six components.
    pub covariance: Covariance,
}

/// `geometry_msgs/msg/TwistWithCovarianceStamped`: a DVL's velocity in its own frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovarianceStamped {
    /// Stamp and the frame the twist is in.
    pub header: Header,
    /// The twist (m/s, rad/s) and its covariance.
    pub twist: TwistWithCovariance,
}

ros_message!(
    Vector3,
    "geometry_msgs",
    "Vector3",
    "RIHS01_cc12fe83e4c02719f1ce8070bfd14aecd40f75a96696a67a2a1f37f7dbb0765d"
);
ros_message!(
    Point,
    "geometry_msgs",
    "Point",
    "RIHS01_6963084842a9b04494d6b2941d11444708d892da2f4b09843b9c43f42a7f6881"
);
ros_message!(
    Quaternion,
    "geometry_msgs",
    "Quaternion",
    "RIHS01_8a765f66778c8ff7c8ab94afcc590a2ed5325a1d9a076ffff38fbce36f458684"
);
ros_message!(
    Pose,
    "geometry_msgs",
    "Pose",
    "RIHS01_d501954e9476cea2996984e812054b68026ae0bfae789d9a10b23daf35cc90fa"
);
ros_message!(
    Twist,
    "geometry_msgs",
    "Twist",
    "RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a"
);
ros_message!(
    Wrench,
    "geometry_msgs",
    "Wrench",
    "RIHS01_018e8519d57c16adbe97c9fe1460ef21fec7e31bc541de3d653a35895677ce52"
);
ros_message!(
    WrenchStamped,
    "geometry_msgs",
    "WrenchStamped",
    "RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77"
);
ros_message!(
    PoseStamped,
    "geometry_msgs",
    "PoseStamped",
    "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
);
ros_message!(
    PoseWithCovariance,
    "geometry_msgs",
    "PoseWithCovariance",
    "RIHS01_9a7c0fd234b7f45c6098745ecccd773ca1085670e64107135397aee31c02e1bb"
);
ros_message!(
    TwistWithCovariance,
    "geometry_msgs",
    "TwistWithCovariance",
    "RIHS01_49f574f033f095d8b6cd1beaca5ca7925e296e84af1716d16c89d38b059c8c18"
);
ros_message!(
    TwistWithCovarianceStamped,
    "geometry_msgs",
    "TwistWithCovarianceStamped",
    "RIHS01_77b67434531e6529b7a0091357b186b6ebdb17fd9ffd3e0c7ce9d3fb11a44563"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::RosMessage;

    #[test]
    fn dds_type_names_follow_the_ros_convention() {
        assert_eq!(Twist::dds_type_name(), "geometry_msgs::msg::dds_::Twist_");
        assert_eq!(
            WrenchStamped::ros_type_name(),
            "geometry_msgs/msg/WrenchStamped"
        );
    }

    #[test]
    fn covariance_round_trips_as_36_numbers() {
        let mut values = [0.0; 36];
        for (i, v) in values.iter_mut().enumerate() {
            *v = i as f64 * 0.5;
        }
        let json = serde_json::to_string(&Covariance(values)).expect("serialise");
        assert_eq!(json.matches(',').count(), 35);
        let back: Covariance = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back, Covariance(values));
        assert!(serde_json::from_str::<Covariance>("[1.0, 2.0]").is_err());
    }

    #[test]
    fn default_quaternion_is_identity() {
        assert_eq!(Quaternion::default().w, 1.0);
    }
}

/// Conversions from and to nalgebra, component for component: vectors `[x, y, z]`, twists and
/// wrenches `[linear/force x, y, z, angular/torque x, y, z]`, quaternions ROS `(x, y, z, w)`.
mod nalgebra_conversions {
    use super::{Point, Quaternion, Twist, Vector3, Wrench};

    impl From<&nalgebra::Vector3<f64>> for Vector3 {
        fn from(v: &nalgebra::Vector3<f64>) -> Self {
            Self {
                x: v.x,
                y: v.y,
                z: v.z,
            }
        }
    }

    impl From<&nalgebra::Vector3<f64>> for Point {
        fn from(v: &nalgebra::Vector3<f64>) -> Self {
            Self {
                x: v.x,
                y: v.y,
                z: v.z,
            }
        }
    }

    impl From<&nalgebra::UnitQuaternion<f64>> for Quaternion {
        fn from(q: &nalgebra::UnitQuaternion<f64>) -> Self {
            let q = q.quaternion();
            Self {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            }
        }
    }

    impl From<&nalgebra::Vector6<f64>> for Twist {
        fn from(v: &nalgebra::Vector6<f64>) -> Self {
            Self {
                linear: (&v.fixed_rows::<3>(0).into_owned()).into(),
                angular: (&v.fixed_rows::<3>(3).into_owned()).into(),
            }
        }
    }

    impl From<&Twist> for nalgebra::Vector6<f64> {
        fn from(t: &Twist) -> Self {
            Self::new(
                t.linear.x,
                t.linear.y,
                t.linear.z,
                t.angular.x,
                t.angular.y,
                t.angular.z,
            )
        }
    }

    impl From<&nalgebra::Vector6<f64>> for Wrench {
        fn from(v: &nalgebra::Vector6<f64>) -> Self {
            Self {
                force: (&v.fixed_rows::<3>(0).into_owned()).into(),
                torque: (&v.fixed_rows::<3>(3).into_owned()).into(),
            }
        }
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn conversions_keep_every_component_in_order() {
            let v = nalgebra::Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
            let twist = Twist::from(&v);
            assert_eq!((twist.linear.z, twist.angular.x), (3.0, 4.0));
            assert_eq!(nalgebra::Vector6::from(&twist), v);
            let wrench = Wrench::from(&v);
            assert_eq!((wrench.force.x, wrench.torque.z), (1.0, 6.0));
            let q = nalgebra::UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0);
            let ros = Quaternion::from(&q);
            assert_eq!((ros.x, ros.y), (0.0, 0.0));
            assert!((ros.z - 0.5f64.sin()).abs() < 1e-15 && (ros.w - 0.5f64.cos()).abs() < 1e-15);
        }
    }
}
