#!/usr/bin/env bash
# The patched crates' own unit tests (`--lib`): patches/rustdds and patches/ros2-client, each a
# package of its own (not a workspace member) with its own lock file, built with the features
# guppy builds them with (rustdds: mio_1; ros2-client: dds, mio_1, jazzy) and ros2-client
# against the patched rustdds. In the workspace's target directory (target/patches/).
#
# Built outside (the dev-dependencies come from the crate registry the first time), run
# inside a network namespace with only loopback up (unshare -n): many of the tests open DDS
# participants and sockets. None needs more than loopback, so none is skipped. Not built, as
# guppy does not use the features: rustdds's `security` tests (10; OpenSSL, PKCS#11) and
# ros2-client's Zenoh backend tests (20, feature `zenoh`). Needs root (or CAP_SYS_ADMIN).
set -euo pipefail
cd "$(dirname "$0")/../.."
started=$(date +%s)
# A package outside the workspace would otherwise build in its own patches/<crate>/target.
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"

# The `patches` profile: the dev profile without debug information or incremental state,
# which only slow a build that runs once (CI builds from scratch; the tests run in seconds).
profile=(--config 'profile.patches.inherits="dev"' --config 'profile.patches.debug=false'
    --config 'profile.patches.incremental=false' --profile patches)
rustdds_args=(--manifest-path patches/rustdds/Cargo.toml --lib --locked "${profile[@]}"
    --no-default-features --features mio_1)
ros2_client_args=(--manifest-path patches/ros2-client/Cargo.toml --lib --locked "${profile[@]}"
    --no-default-features --features dds,mio_1,jazzy
    --config 'patch.crates-io.rustdds.path="patches/rustdds"')
# How many tests each runs: a change here means tests were added, lost or not built.
expected_rustdds=713
expected_ros2_client=65

if ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then
    apt-get update -qq && apt-get install -y -qq --no-install-recommends iproute2 util-linux
fi

cargo test "${rustdds_args[@]}" --no-run
cargo test "${ros2_client_args[@]}" --no-run

log_dir=$(mktemp -d)
trap 'rm -rf "$log_dir"' EXIT
# Inside the namespace: loopback up, multicast routed to it (RustDDS announces itself by
# multicast as well as to the localhost unicast ports).
export log_dir
unshare -n bash -c '
    set -euo pipefail
    ip link set lo up
    ip link set lo multicast on
    ip route add 224.0.0.0/4 dev lo
    cargo test --offline '"${rustdds_args[*]@Q}"' >"$log_dir/rustdds" 2>&1 \
        || { cat "$log_dir/rustdds"; exit 1; }
    cargo test --offline '"${ros2_client_args[*]@Q}"' >"$log_dir/ros2-client" 2>&1 \
        || { cat "$log_dir/ros2-client"; exit 1; }
'

# The libtest summary: "test result: ok. 707 passed; 0 failed; 0 ignored; ...".
check_count() {
    local crate=$1 expected=$2 summary passed failed ignored
    summary=$(grep -E '^test result: ' "$log_dir/$crate")
    if [[ $(wc -l <<<"$summary") -ne 1 ]]; then
        echo "$crate: expected one test binary's summary, got:"
        echo "$summary"
        exit 1
    fi
    passed=$(sed -E 's/.* ([0-9]+) passed;.*/\1/' <<<"$summary")
    failed=$(sed -E 's/.* ([0-9]+) failed;.*/\1/' <<<"$summary")
    ignored=$(sed -E 's/.* ([0-9]+) ignored;.*/\1/' <<<"$summary")
    echo "   $crate: $passed passed, $failed failed, $ignored ignored"
    if [[ $failed -ne 0 || $ignored -ne 0 || $passed -ne $expected ]]; then
        echo "$crate: expected $expected tests to run and pass, none ignored"
        echo "(tests/patches/unit_tests.sh; update the count there if tests were added)"
        exit 1
    fi
}
check_count rustdds "$expected_rustdds"
check_count ros2-client "$expected_ros2_client"
echo "   the patched crates' unit tests took $(($(date +%s) - started)) s"
