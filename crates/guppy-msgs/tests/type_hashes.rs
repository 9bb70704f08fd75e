//! The embedded type hashes against rosidl's and the ROS 2 wheels'. Ignored by default: it
//! needs the file `tests/interop/type_hashes.py --expected FILE` writes under a ROS 2 venv
//! (`tests/interop/rclpy.sh run` does both, for Jazzy and Kilted):
//! `GUPPY_EXPECTED_TYPE_HASHES=FILE cargo test -p guppy-msgs --test type_hashes -- --ignored`.

use std::collections::BTreeMap;

#[test]
#[ignore = "needs GUPPY_EXPECTED_TYPE_HASHES from tests/interop/type_hashes.py"]
fn every_embedded_hash_equals_the_ros_one() {
    let path = std::env::var("GUPPY_EXPECTED_TYPE_HASHES")
        .expect("GUPPY_EXPECTED_TYPE_HASHES names the file type_hashes.py --expected wrote");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let expected: BTreeMap<String, String> =
        serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut wrong = Vec::new();
    for (name, hash) in guppy_msgs::type_hashes::all() {
        match expected.get(&name) {
            Some(ros) if ros == hash => println!("same {name} {hash}"),
            Some(ros) => wrong.push(format!("{name}: embedded {hash}, ROS {ros}")),
            None => wrong.push(format!("{name}: not in {path}")),
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
