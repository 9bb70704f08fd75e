//! `/state` from any publisher: the node reads it with two subscriptions, one reliable and
//! transient-local (a state manager that latches: the last state published before the node
//! started is delivered) and one best-effort and volatile (matches every publisher with
//! compatible policies, ROS's default volatile QoS included). A latching publisher reaches
//! both, so samples are taken once per (publisher, sequence number).
//!
//! A `/state` publisher that matches neither (another type on the topic, or a QoS policy
//! neither subscription accepts, e.g. exclusive ownership) is found in the DDS discovery data
//! and reported: the node would otherwise wait in its initial state with no word of why.

use guppy_msgs::RosMessage;
use guppy_msgs::guppy_msgs::State;
use ros2_client::Gid;
use ros2_client::dds::rustdds::discovery::DiscoveredWriterData;
use ros2_client::dds::rustdds::{GUID, QosPolicies};

use crate::ros_env::{latched_qos, latest_qos};

/// The vehicle state topic (ROS name).
pub const STATE_TOPIC: &str = guppy_msgs::topics::STATE_TOPIC;

/// How many publishers [`StateDedup`] remembers: far more than the one state manager a
/// vehicle has; past it the memory starts afresh (a duplicate may then pass once, which
/// repeats a state already applied).
pub const DEDUP_PUBLISHERS: usize = 16;

/// The DDS name of `topic` (`/state` -> `rt/state`).
pub fn dds_topic_name(topic: &str) -> String {
    format!("rt{topic}")
}

/// The DDS type name of `guppy_msgs/msg/State` (`guppy_msgs::msg::dds_::State_`).
pub fn state_dds_type() -> String {
    format!("{}::msg::dds_::{}_", State::PACKAGE, State::NAME)
}

/// The QoS the two `/state` subscriptions request, latched first.
pub fn requested_qos() -> [QosPolicies; 2] {
    [
        QosPolicies::from(&latched_qos()),
        QosPolicies::from(&latest_qos()),
    ]
}

/// Remembers the newest sequence number taken from each publisher, so a sample both
/// subscriptions deliver is taken once and an older one arriving late is dropped.
#[derive(Debug, Default)]
pub struct StateDedup {
    newest: Vec<(Gid, i64)>,
}

impl StateDedup {
    /// An empty memory with room for [`DEDUP_PUBLISHERS`].
    pub fn new() -> Self {
        Self {
            newest: Vec::with_capacity(DEDUP_PUBLISHERS),
        }
    }

    /// Whether the sample `sequence` of `publisher` is newer than any taken from it so far
    /// (and, if so, remembers it).
    pub fn is_new(&mut self, publisher: Gid, sequence: i64) -> bool {
        if let Some(entry) = self.newest.iter_mut().find(|(gid, _)| *gid == publisher) {
            if sequence <= entry.1 {
                return false;
            }
            entry.1 = sequence;
            return true;
        }
        if self.newest.len() >= DEDUP_PUBLISHERS {
            self.newest.clear();
        }
        self.newest.push((publisher, sequence));
        true
    }
}

/// Why a publisher of `type_name` offering `offered` reaches none of the subscriptions
/// requesting `requested`, or `None` if it reaches at least one.
pub fn mismatch(
    type_name: &str,
    offered: &QosPolicies,
    requested: &[QosPolicies],
) -> Option<String> {
    let expected = state_dds_type();
    if type_name != expected {
        return Some(format!("its type is {type_name}, not {expected}"));
    }
    let failures: Vec<_> = requested
        .iter()
        .filter_map(|r| offered.compliance_failure_wrt(r))
        .collect();
    (failures.len() == requested.len()).then(|| {
        let policies: Vec<String> = failures.iter().map(|p| format!("{p:?}")).collect();
        format!(
            "its QoS matches neither subscription (incompatible policy: {})",
            policies.join(", ")
        )
    })
}

/// Every discovered `/state` publisher that reaches neither subscription, with the reason.
pub fn unmatched_publishers(writers: &[DiscoveredWriterData]) -> Vec<(GUID, String)> {
    let topic = dds_topic_name(STATE_TOPIC);
    let requested = requested_qos();
    writers
        .iter()
        .filter(|w| w.publication_topic_data.topic_name == topic)
        .filter_map(|w| {
            let data = &w.publication_topic_data;
            mismatch(&data.type_name, &data.qos(), &requested).map(|why| (data.key, why))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::dds::rustdds::QosPolicyBuilder;
    use ros2_client::dds::rustdds::policy::{Durability, Ownership, Reliability};

    fn offered(durability: Durability, reliability: Reliability) -> QosPolicies {
        QosPolicyBuilder::new()
            .durability(durability)
            .reliability(reliability)
            .build()
    }

    fn reliable() -> Reliability {
        Reliability::Reliable {
            max_blocking_time: ros2_client::dds::rustdds::Duration::from_millis(100),
        }
    }

    #[test]
    fn volatile_latched_and_best_effort_publishers_all_match() {
        let requested = requested_qos();
        let state = state_dds_type();
        for qos in [
            offered(Durability::Volatile, reliable()),
            offered(Durability::TransientLocal, reliable()),
            offered(Durability::Volatile, Reliability::BestEffort),
        ] {
            assert_eq!(mismatch(&state, &qos, &requested), None, "{qos:?}");
        }
    }

    #[test]
    fn exclusive_ownership_and_another_type_are_reported() {
        let requested = requested_qos();
        let exclusive = QosPolicyBuilder::new()
            .ownership(Ownership::Exclusive { strength: 1 })
            .build();
        let why = mismatch(&state_dds_type(), &exclusive, &requested).expect("mismatch");
        assert!(why.contains("Ownership"), "{why}");
        let qos = offered(Durability::Volatile, reliable());
        let why = mismatch("std_msgs::msg::dds_::UInt8_", &qos, &requested).expect("mismatch");
        assert!(why.contains("std_msgs::msg::dds_::UInt8_"), "{why}");
    }

    #[test]
    fn dedup_takes_each_sample_once_and_drops_older_ones() {
        let mut dedup = StateDedup::new();
        let a = Gid::from([1; 16]);
        let b = Gid::from([2; 16]);
        assert!(dedup.is_new(a, 1));
        assert!(
            !dedup.is_new(a, 1),
            "the same sample from the second subscription"
        );
        assert!(dedup.is_new(b, 1), "another publisher");
        assert!(dedup.is_new(a, 3));
        assert!(!dedup.is_new(a, 2), "an older sample arriving late");
        for i in 0..(DEDUP_PUBLISHERS as u8 + 4) {
            assert!(dedup.is_new(Gid::from([i + 10; 16]), 1));
        }
        assert!(dedup.newest.len() <= DEDUP_PUBLISHERS);
    }
}
