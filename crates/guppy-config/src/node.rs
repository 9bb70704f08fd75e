//! Which top-level entries of a params file apply to the requested node.

use yaml_rust2::Yaml;
use yaml_rust2::yaml::Hash;

use crate::convert::{key_text, yaml_kind};
use crate::{ConfigError, ROS_PARAMETERS_KEY};

/// How specifically a top-level key names the node; a more specific key overrides a less
/// specific one parameter by parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Specificity {
    /// `/**`: every node.
    Wildcard,
    /// `/**/name`, or `/ns/name` when the node was asked for without a namespace.
    AnyNamespace,
    /// The node's own name, with or without the leading `/`.
    Exact,
}

/// How `key` names `node_name`, if it does. Both may start with `/`.
fn specificity(key: &str, node_name: &str) -> Option<Specificity> {
    let key = key.strip_prefix('/').unwrap_or(key);
    let node = node_name.strip_prefix('/').unwrap_or(node_name);
    let base_name = node.rsplit('/').next().unwrap_or(node);
    // `/**/name` names the node in any namespace.
    let wildcard_namespace = key.strip_prefix("**/") == Some(base_name);
    // Asked for without a namespace, the node may live in any namespace.
    let bare_name_in_namespace = !node.contains('/') && key.rsplit('/').next() == Some(node);
    if key == "**" {
        Some(Specificity::Wildcard)
    } else if key == node {
        Some(Specificity::Exact)
    } else if wildcard_namespace || bare_name_in_namespace {
        Some(Specificity::AnyNamespace)
    } else {
        None
    }
}

/// The `ros__parameters` maps that apply to `node_name`, least specific first, each with its
/// top-level key.
pub(crate) fn node_parameter_maps<'a>(
    top: &'a Hash,
    node_name: &str,
    source_name: &str,
) -> Result<Vec<(String, Option<&'a Hash>)>, ConfigError> {
    let mut matches = Vec::new();
    let mut all_keys = Vec::new();
    for (key, value) in top {
        let key = key_text(key).map_err(|key| ConfigError::InvalidKey {
            source_name: source_name.to_owned(),
            parent: "the top level".to_owned(),
            key,
        })?;
        if let Some(level) = specificity(&key, node_name) {
            matches.push((level, key.clone(), value));
        }
        all_keys.push(key);
    }
    if matches.is_empty() {
        return Err(ConfigError::NodeNotFound {
            source_name: source_name.to_owned(),
            node_name: node_name.to_owned(),
            keys: all_keys,
        });
    }
    matches.sort_by_key(|(level, _, _)| *level);
    reject_ties(&matches, node_name, source_name)?;
    matches
        .into_iter()
        .map(|(_, key, value)| {
            let parameters = ros_parameters(&key, value, source_name)?;
            Ok((key, parameters))
        })
        .collect()
}

fn reject_ties(
    sorted: &[(Specificity, String, &Yaml)],
    node_name: &str,
    source_name: &str,
) -> Result<(), ConfigError> {
    for pair in sorted.windows(2) {
        if pair[0].0 == pair[1].0 {
            let level = pair[0].0;
            return Err(ConfigError::AmbiguousNode {
                source_name: source_name.to_owned(),
                node_name: node_name.to_owned(),
                keys: sorted
                    .iter()
                    .filter(|(other, _, _)| *other == level)
                    .map(|(_, key, _)| key.clone())
                    .collect(),
            });
        }
    }
    Ok(())
}

/// The `ros__parameters` map under a node entry; `None` when it is empty (`ros__parameters:`).
fn ros_parameters<'a>(
    node_key: &str,
    entry: &'a Yaml,
    source_name: &str,
) -> Result<Option<&'a Hash>, ConfigError> {
    let Yaml::Hash(entry) = entry else {
        return Err(ConfigError::NotAMap {
            source_name: source_name.to_owned(),
            what: format!("the entry of node {node_key} (holding {ROS_PARAMETERS_KEY})"),
            found: yaml_kind(entry),
        });
    };
    match entry.get(&Yaml::String(ROS_PARAMETERS_KEY.to_owned())) {
        Some(Yaml::Hash(parameters)) => Ok(Some(parameters)),
        Some(Yaml::Null) => Ok(None),
        Some(other) => Err(ConfigError::NotAMap {
            source_name: source_name.to_owned(),
            what: format!("{node_key}.{ROS_PARAMETERS_KEY}"),
            found: yaml_kind(other),
        }),
        None => Err(ConfigError::MissingRosParameters {
            source_name: source_name.to_owned(),
            node_key: node_key.to_owned(),
            keys: entry
                .keys()
                .map(|key| key_text(key).unwrap_or_else(|text| text))
                .collect(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_match_by_specificity() {
        use Specificity::*;
        let cases = [
            ("control_chassis", "control_chassis", Some(Exact)),
            ("/control_chassis", "control_chassis", Some(Exact)),
            ("control_chassis", "/control_chassis", Some(Exact)),
            ("/ns/control_chassis", "/ns/control_chassis", Some(Exact)),
            ("/ns/control_chassis", "control_chassis", Some(AnyNamespace)),
            ("/other/control_chassis", "/ns/control_chassis", None),
            ("control_chassis", "/ns/control_chassis", None),
            (
                "/**/control_chassis",
                "/ns/control_chassis",
                Some(AnyNamespace),
            ),
            ("/**", "anything", Some(Wildcard)),
            ("/control_chassis_2", "control_chassis", None),
            ("state_manager", "control_chassis", None),
        ];
        for (key, node, expected) in cases {
            assert_eq!(specificity(key, node), expected, "key {key}, node {node}");
        }
    }
}
