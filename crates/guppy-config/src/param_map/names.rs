//! The list of known parameter names, and "did you mean" for unknown ones. The names
//! themselves are the control crate's table's ([`guppy_control::params::names`]).

pub use guppy_control::params::names::*;

/// Every parameter the chassis controller reads: the names of the control crate's table
/// ([`guppy_control::params::table::CONTROLLER`]), in table order.
pub use guppy_control::params::table::KNOWN;

/// Parameters every ROS 2 node may carry; they are not the controller's but are not typos.
const ROS_NODE_PARAMETERS: [&str; 2] = ["use_sim_time", "start_type_description_service"];
/// Prefix of the ROS 2 QoS override parameters (`qos_overrides./topic.publisher.depth`).
const ROS_QOS_PREFIX: &str = "qos_overrides.";

/// Whether `name` is a controller parameter or a standard ROS 2 node parameter.
pub fn is_expected(name: &str) -> bool {
    KNOWN.contains(&name) || ROS_NODE_PARAMETERS.contains(&name) || name.starts_with(ROS_QOS_PREFIX)
}

/// Typos further than this many single-character edits get no suggestion.
const MAX_SUGGESTION_DISTANCE: usize = 3;

/// The known name closest to `name`, if within a few edits (for "did you mean").
pub fn closest_known(name: &str) -> Option<&'static str> {
    KNOWN
        .iter()
        .map(|known| (edit_distance(name, known), *known))
        .filter(|(distance, _)| *distance <= MAX_SUGGESTION_DISTANCE)
        .min_by_key(|(distance, _)| *distance)
        .map(|(_, known)| known)
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut previous: Vec<usize> = (0..=b.len()).collect();
    for (i, a_char) in a.chars().enumerate() {
        let mut current = vec![i + 1];
        for (j, b_char) in b.iter().enumerate() {
            let substitution = previous[j] + usize::from(a_char != *b_char);
            current.push(substitution.min(previous[j + 1] + 1).min(current[j] + 1));
        }
        previous = current;
    }
    previous[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_edits() {
        assert_eq!(edit_distance("robot_mass", "robot_mass"), 0);
        assert_eq!(edit_distance("robot_mas", "robot_mass"), 1);
        assert_eq!(edit_distance("robt_mazs", "robot_mass"), 2);
        assert_eq!(edit_distance("", "abc"), 3);
    }

    #[test]
    fn typo_gets_suggestion_and_stranger_does_not() {
        assert_eq!(closest_known("motor_lower_bound"), Some(MOTOR_LOWER_BOUNDS));
        assert_eq!(
            closest_known("center_of_bouyancy"),
            Some(CENTER_OF_BUOYANCY)
        );
        assert_eq!(closest_known("camera_exposure"), None);
    }

    #[test]
    fn ros_node_parameters_are_expected() {
        assert!(is_expected("use_sim_time"));
        assert!(is_expected("qos_overrides./cmd_vel.subscription.depth"));
        assert!(is_expected("dt_us"));
        assert!(!is_expected("dt_ms"));
    }
}
