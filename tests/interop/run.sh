#!/usr/bin/env bash
# The DDS interop step of scripts/test: the guppy node and sim-node against a Python Cyclone
# DDS peer acting as a ROS 2 node (run_interop.py), and the ROS 2 parameter services against a
# ros2-client parameter client (crates/guppy-node/tests/dds_params.rs), motor forces published
# on each new odometry sample (dds_outputs.rs), the latched thruster-health status
# (dds_faults.rs), and hostile peers
# (hostile_dds.py: forged DATA_FRAGs, oversized samples, log floods, loopback-only binding),
# then real ROS 2: rclpy with rmw_fastrtps_cpp, Kilted and Jazzy (rclpy.sh, rclpy_interop.py,
# type_hashes.py), and the colcon-built ROS packages of ros/ (tests/ros/colcon.sh).
#
# Installs what it needs, idempotently: a virtualenv in .venv with the PyPI package
# cyclonedds 11.0.1 (which ships the Cyclone C library). Everything DDS runs inside its own
# network namespace (unshare -n) with only loopback up, so nothing leaves the machine and no
# other DDS traffic gets in. Needs root (or CAP_SYS_ADMIN) for unshare.
set -euo pipefail
cd "$(dirname "$0")/../.."

CYCLONEDDS_VERSION=11.0.1
PYTHON=${PYTHON:-python3}
started=$(date +%s)

if ! .venv/bin/python -c "import importlib.metadata as m, sys; sys.exit(m.version('cyclonedds') != '$CYCLONEDDS_VERSION')" 2>/dev/null; then
    echo "-- installing cyclonedds $CYCLONEDDS_VERSION into .venv"
    if ! "$PYTHON" -m venv .venv 2>/dev/null; then
        apt-get update -qq && apt-get install -y -qq --no-install-recommends python3-venv
        "$PYTHON" -m venv .venv
    fi
    .venv/bin/python -m pip install --quiet --disable-pip-version-check "cyclonedds==$CYCLONEDDS_VERSION"
fi
# Real ROS 2 (rclpy with rmw_fastrtps_cpp), Kilted and Jazzy: venvs under target/ros-venv.
tests/interop/rclpy.sh install
if ! command -v ip >/dev/null || ! command -v unshare >/dev/null || ! command -v ss >/dev/null; then
    apt-get update -qq && apt-get install -y -qq --no-install-recommends iproute2 util-linux
fi

echo "-- building guppy and the parameter-service test (ci profile)"
cargo build --profile ci -p guppy --locked
cargo test --profile ci -p guppy-node --test dds_params --test dds_outputs --test dds_faults --locked --no-run
cargo test --profile ci -p guppy-msgs --test type_hashes --locked --no-run
# The ROS 2 packages in ros/ (guppy_msgs, guppy_control) built with colcon against the Kilted
# wheels; cargo's step reuses the build above.
tests/ros/colcon.sh build

# Inside the namespace: loopback up, multicast routed to it (RustDDS announces itself by
# multicast as well as to the localhost unicast ports).
unshare -n bash -c '
    set -euo pipefail
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
    export RUST_LOG="${RUST_LOG:-info,rustdds=warn,ros2_client=warn}"
    cargo test --offline --profile ci -p guppy-node --test dds_params --test dds_outputs --test dds_faults --locked -- --ignored
    .venv/bin/python tests/interop/run_interop.py --guppy "${CARGO_TARGET_DIR:-target}/ci/guppy"
    .venv/bin/python tests/interop/hostile_dds.py --guppy "${CARGO_TARGET_DIR:-target}/ci/guppy"
    tests/interop/rclpy.sh run "${CARGO_TARGET_DIR:-target}/ci/guppy"
    tests/ros/colcon.sh check --run
'
echo "-- interop step took $(( $(date +%s) - started )) s"
