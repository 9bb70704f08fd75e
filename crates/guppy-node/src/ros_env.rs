//! How this process joins ROS 2: the environment variables ROS 2 honours, read here because
//! ros2-client does not, and the topic / QoS helpers every node of ours uses.
//!
//! - `ROS_DOMAIN_ID` (0..=232, default 0): the DDS domain.
//! - `ROS_LOCALHOST_ONLY=1` (Humble) or `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (Jazzy):
//!   DDS binds to the loopback interface only. `ROS_AUTOMATIC_DISCOVERY_RANGE=OFF` is treated
//!   as LOCALHOST (the closest RustDDS has).
//!   Every RTPS socket then binds to 127.0.0.1 (unicast) or to the multicast group (multicast
//!   listeners), so no other host can send to the node (the patched rustdds, see
//!   `patches/rustdds/GUPPY_PATCH.md`).
//! - `GUPPY_DDS_MAX_SAMPLE_BYTES` (default [`DEFAULT_MAX_SAMPLE_BYTES`]): the largest sample
//!   reassembled from DDS fragments; a peer declaring a larger one is ignored.
//! - `RMW_IMPLEMENTATION`: the service request/reply mapping of the peers.
//!   `rmw_cyclonedds_cpp` -> Cyclone (request id inside the payload), anything else (Fast DDS,
//!   ROS 2's default) -> Enhanced (request id in the inline QoS).

use std::net::{IpAddr, Ipv4Addr};

use guppy_msgs::RosMessage;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::ros2::QosProfile;
use ros2_client::{Context, MessageTypeName, Name, ServiceMapping};

use crate::error::{NodeError, ros};

/// Largest `ROS_DOMAIN_ID` ROS 2 accepts.
pub const MAX_DOMAIN_ID: u16 = 232;

/// Default largest sample reassembled from DATA_FRAGs (bytes): far above anything the node
/// subscribes to (a Twist is 52 bytes, an Odometry under 1 KiB plus its frame names, a
/// `ros_discovery_info` of a large graph tens of KiB), and it bounds what one fragment
/// declaring a huge sample can make the node allocate.
pub const DEFAULT_MAX_SAMPLE_BYTES: usize = 64 * 1024;
/// Accepted range of `GUPPY_DDS_MAX_SAMPLE_BYTES` (bytes).
pub const MAX_SAMPLE_BYTES_RANGE: std::ops::RangeInclusive<usize> = 4096..=(64 << 20);

/// The ROS 2 environment of this process.
#[derive(Clone, Debug, PartialEq)]
pub struct RosEnv {
    /// DDS domain.
    pub domain_id: u16,
    /// Bind DDS to loopback only.
    pub localhost_only: bool,
    /// Service mapping for servers we offer.
    pub service_mapping: ServiceMapping,
    /// `RMW_IMPLEMENTATION` as given.
    pub rmw_implementation: Option<String>,
    /// Largest sample reassembled from DDS fragments (bytes).
    pub max_sample_bytes: usize,
}

impl RosEnv {
    /// From the process environment.
    pub fn from_env() -> Result<Self, NodeError> {
        Self::from_lookup(|name| std::env::var(name).ok())
    }

    /// From any variable lookup (for tests).
    pub fn from_lookup(get: impl Fn(&str) -> Option<String>) -> Result<Self, NodeError> {
        let domain_id = match get("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(text) => text
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|id| *id <= MAX_DOMAIN_ID)
                .ok_or(NodeError::Environment {
                    name: "ROS_DOMAIN_ID",
                    value: text.clone(),
                    rule: "must be an integer 0..=232",
                })?,
        };
        let localhost_only = get("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1")
            || get("ROS_AUTOMATIC_DISCOVERY_RANGE").is_some_and(|v| {
                let v = v.trim();
                v.eq_ignore_ascii_case("LOCALHOST") || v.eq_ignore_ascii_case("OFF")
            });
        let max_sample_bytes =
            match get("GUPPY_DDS_MAX_SAMPLE_BYTES").filter(|v| !v.trim().is_empty()) {
                None => DEFAULT_MAX_SAMPLE_BYTES,
                Some(text) => text
                    .trim()
                    .parse::<usize>()
                    .ok()
                    .filter(|n| MAX_SAMPLE_BYTES_RANGE.contains(n))
                    .ok_or(NodeError::Environment {
                        name: "GUPPY_DDS_MAX_SAMPLE_BYTES",
                        value: text.clone(),
                        rule: "must be an integer number of bytes, 4096..=67108864",
                    })?,
            };
        let rmw_implementation = get("RMW_IMPLEMENTATION").filter(|v| !v.trim().is_empty());
        let service_mapping = match rmw_implementation.as_deref().map(str::trim) {
            Some("rmw_cyclonedds_cpp") => ServiceMapping::Cyclone,
            _ => ServiceMapping::Enhanced,
        };
        Ok(Self {
            domain_id,
            localhost_only,
            service_mapping,
            rmw_implementation,
            max_sample_bytes,
        })
    }

    /// A one-line description for the log.
    pub fn describe(&self) -> String {
        format!(
            "domain {}, {}, service mapping {:?} (RMW_IMPLEMENTATION={})",
            self.domain_id,
            if self.localhost_only {
                "loopback only"
            } else {
                "all interfaces"
            },
            self.service_mapping,
            self.rmw_implementation.as_deref().unwrap_or("unset"),
        )
    }

    /// A ros2-client context (one DDS participant) for this environment. Every endpoint of
    /// it announces its type's RIHS01 hash ([`guppy_msgs::type_hashes`]) as ROS 2 from Iron
    /// on does; built for Humble (`humble` feature) it announces none, as Humble.
    pub fn context(&self) -> Result<Context, NodeError> {
        self.context_with_topic_limits(&[])
    }

    /// [`context`](Self::context), with the largest sample of each named DDS topic (bytes)
    /// instead of `max_sample_bytes` (the node's parameter requests).
    pub fn context_with_topic_limits(
        &self,
        limits: &[(String, usize)],
    ) -> Result<Context, NodeError> {
        let mut builder = ros2_client::dds::rustdds::DomainParticipantBuilder::new(self.domain_id)
            .max_fragmented_sample_size(self.max_sample_bytes);
        for (topic, bytes) in limits {
            builder = builder.max_fragmented_sample_size_of_topic(topic, *bytes);
        }
        if self.localhost_only {
            builder = builder.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
        }
        let participant = builder.build().map_err(ros("DDS participant"))?;
        Context::from_domain_participant_with_type_hashes(
            participant,
            guppy_msgs::type_hashes::type_hash,
        )
        .map_err(ros("ROS 2 context"))
    }
}

/// Longest frame name accepted in a subscribed message (`header.frame_id`,
/// `child_frame_id`), bytes: ROS frame names are short; a longer one is refused as oversized.
pub const MAX_FRAME_ID_BYTES: usize = 256;

/// A subscribed message read with its length checked: `Exact(None)` when the sample has 4 or
/// more bytes after the message (it is not of this type, or is padded with garbage, and is
/// refused rather than taken with its tail ignored). Up to 3 bytes are CDR's end padding.
#[derive(Clone, Debug, PartialEq)]
pub struct Exact<M>(pub Option<M>);

impl<'de, M: serde::Deserialize<'de>> serde::Deserialize<'de> for Exact<M> {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ExactVisitor<M>(std::marker::PhantomData<M>);

        impl<'de, M: serde::Deserialize<'de>> serde::de::Visitor<'de> for ExactVisitor<M> {
            type Value = Exact<M>;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a message and nothing after it")
            }

            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Exact<M>, A::Error> {
                let message: M = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(0, &self))?;
                // CDR reads sequentially: a 4-byte value after the message exists only if
                // the sample is longer than the message plus padding.
                let trailing = matches!(seq.next_element::<u32>(), Ok(Some(_)));
                Ok(Exact((!trailing).then_some(message)))
            }
        }

        deserializer.deserialize_tuple(2, ExactVisitor(std::marker::PhantomData))
    }
}

/// A ROS name (`/cmd_vel`, `/sim/motor_forces/m_0`, or relative `cmd_vel`).
pub fn ros_name(full: &str) -> Result<Name, NodeError> {
    let (namespace, base) = match full.rsplit_once('/') {
        Some(("", base)) => ("/", base),
        Some((namespace, base)) => (namespace, base),
        None => ("", full),
    };
    Name::new(namespace, base).map_err(|e| NodeError::Config {
        message: format!("{full} is not a valid ROS name: {e:?}"),
    })
}

/// The ROS type name of a message type.
pub fn type_name<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::PACKAGE, M::NAME)
}

/// ROS 2's default QoS: reliable, volatile, keep last 10.
pub fn default_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        })
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// Input subscriptions (cmd_vel, odometry): best effort, keep last 10. Best effort matches
/// reliable and best-effort (sensor-data) publishers alike; every sample read is checked and
/// the newest goes to the control thread.
pub fn latest_qos() -> QosProfile {
    QosProfile::subscription_default().history(History::KeepLast { depth: 10 })
}

/// Latched topics (`/state`): reliable, transient-local, keep last 1, so the last value
/// published before we joined is delivered.
pub fn latched_qos() -> QosProfile {
    default_qos()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(vars: &[(&str, &str)]) -> Result<RosEnv, NodeError> {
        let vars: Vec<(String, String)> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        RosEnv::from_lookup(|name| vars.iter().find(|(k, _)| k == name).map(|(_, v)| v.clone()))
    }

    #[test]
    fn defaults() {
        let e = env(&[]).expect("ok");
        assert_eq!(e.domain_id, 0);
        assert!(!e.localhost_only);
        assert_eq!(e.service_mapping, ServiceMapping::Enhanced);
    }

    #[test]
    fn variables_are_honoured() {
        let e = env(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
            ("RMW_IMPLEMENTATION", "rmw_cyclonedds_cpp"),
        ])
        .expect("ok");
        assert_eq!(e.domain_id, 42);
        assert!(e.localhost_only);
        assert_eq!(e.service_mapping, ServiceMapping::Cyclone);
        assert!(
            env(&[("ROS_LOCALHOST_ONLY", "1")])
                .expect("ok")
                .localhost_only
        );
        assert!(
            !env(&[("ROS_LOCALHOST_ONLY", "0")])
                .expect("ok")
                .localhost_only
        );
        assert_eq!(
            env(&[("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")])
                .expect("ok")
                .service_mapping,
            ServiceMapping::Enhanced
        );
    }

    #[test]
    fn exact_refuses_bytes_after_the_message() {
        use guppy_msgs::geometry_msgs::{Twist, Vector3};
        let twist = Twist {
            linear: Vector3 {
                x: 0.1,
                y: 0.0,
                z: 0.0,
            },
            ..Twist::default()
        };
        let mut bytes = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(&twist).expect("cdr");
        assert_eq!(bytes.len(), 48);
        let read = |b: &[u8]| {
            cdr_encoding::from_bytes::<Exact<Twist>, byteorder::LittleEndian>(b)
                .expect("decodes")
                .0
        };
        assert_eq!(read(&bytes), Exact(Some(twist)));
        bytes.extend([0; 3]); // end padding
        assert_eq!(read(&bytes), Exact(Some(twist)));
        bytes.extend(vec![7; 8 << 10]); // a Twist-named message with 8 KiB after it
        assert_eq!(read(&bytes), Exact(None));
        assert!(
            cdr_encoding::from_bytes::<Exact<Twist>, byteorder::LittleEndian>(&bytes[..40])
                .is_err()
        );
    }

    #[test]
    fn max_sample_size_is_read_and_bounded() {
        assert_eq!(
            env(&[]).expect("ok").max_sample_bytes,
            DEFAULT_MAX_SAMPLE_BYTES
        );
        assert_eq!(
            env(&[("GUPPY_DDS_MAX_SAMPLE_BYTES", "1048576")])
                .expect("ok")
                .max_sample_bytes,
            1 << 20
        );
        for value in ["0", "100", "4294967296", "1e6", "-5"] {
            let message = env(&[("GUPPY_DDS_MAX_SAMPLE_BYTES", value)])
                .expect_err("invalid")
                .to_string();
            assert!(message.contains("GUPPY_DDS_MAX_SAMPLE_BYTES"), "{message}");
            assert!(message.contains(value), "{message}");
        }
    }

    #[test]
    fn bad_domain_is_an_error_naming_it() {
        for value in ["233", "-1", "x"] {
            let message = env(&[("ROS_DOMAIN_ID", value)])
                .expect_err("invalid")
                .to_string();
            assert!(message.contains("ROS_DOMAIN_ID"), "{message}");
            assert!(message.contains(value), "{message}");
        }
    }

    #[test]
    fn names_split_into_namespace_and_base() {
        assert!(ros_name("/cmd_vel").is_ok());
        assert!(ros_name("/sim/motor_forces/m_0").is_ok());
        assert!(ros_name("odom").is_ok());
    }
}
