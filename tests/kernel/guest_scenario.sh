#!/bin/sh
# The scenario run inside the test VM by tests/kernel/can_kernel_test.py.
#
# It runs chrooted into the host's root file system (shared read-only over virtio-9p), with
# /dev/shm a tmpfs for scratch files and $RESULTS (the same path as on the host) writable. vcan0 exists and is up.
# It drives the project's own `guppy t200` against vcan0 while candump (can-utils) records
# every frame, injects the board's frames with cansend, toggles the link, and writes what it
# did with timestamps to events.log; the host analyses the files afterwards.
set -u
. "$RESULTS/params.env"
R=$RESULTS
BB=/bin/busybox

now() { date +%s.%N; }
# ev NAME: a point in time. act NAME CMD...: runs CMD and logs the times just before and just
# after it (starting `date` takes tens of ms under emulation, so one timestamp is not enough).
ev() { t=$(now); echo "$t $t $*" >> "$R/events.log"; }
act() {
    name=$1
    shift
    before=$(now)
    "$@"
    after=$(now)
    echo "$before $after $name" >> "$R/events.log"
}
line() { echo "$1" >&3; }
le32() {
    n=$1
    printf '%02X%02X%02X%02X' $((n & 255)) $(((n >> 8) & 255)) $(((n >> 16) & 255)) $(((n >> 24) & 255))
}

: > "$R/events.log"
ev guest-start "$(uname -r)"

# 1. A missing interface is a start-up error that names it.
"$GUPPY" t200 --can vcan9 < /dev/null > "$R/missing.out" 2> "$R/missing.err"
echo $? > "$R/missing.rc"

# 2. The observer: candump, surviving the link going down, with a big receive buffer, writing
# line-buffered to the guest's tmpfs (a write per frame over 9p would load the emulated machine);
# the log is copied to $R at the end.
# candump_start NAME: records vcan0 into /dev/shm/NAME.log once its socket is registered (no
# other socket is open on vcan0 when it starts). candump_stop NAME: lets candump drain its socket
# queue (at most ~15 s), stops it and copies the log to $R.
candump_start() {
    stdbuf -oL candump -L -D -d -r 4194304 vcan0 > "/dev/shm/$1.log" 2> "$R/$1.err" &
    CANDUMP=$!
    i=0
    until grep -q vcan0 /proc/net/can/rcvlist_all 2> /dev/null; do
        i=$((i + 1))
        if [ $i -gt 100 ]; then
            ev "$1-not-registered"
            break
        fi
        sleep 0.05
    done
}
candump_stop() {
    size=-1
    i=0
    while [ "$size" != "$(stat -c %s "/dev/shm/$1.log")" ] && [ $i -lt 50 ]; do
        size=$(stat -c %s "/dev/shm/$1.log")
        i=$((i + 1))
        sleep 0.3
    done
    kill -INT $CANDUMP
    wait $CANDUMP 2> /dev/null
    cp "/dev/shm/$1.log" "$R/$1.log"
}
candump_start candump
cp /proc/net/can/rcvlist_all "$R/rcvlist_all.txt" 2> /dev/null
ev candump-ready

# 3. A stand-in for the board's heartbeat (0x010, int32 LE ms since boot; a constant 10000 here)
# every 200 ms, from one long-lived cangen (spawning a process per beat is slow under emulation).
hb_start() {
    cangen vcan0 -I 010 -L 4 -D 10270000 -g 200 2>> "$R/cangen.err" &
    HEARTBEAT=$!
}
hb_stop() {
    kill $HEARTBEAT 2> /dev/null
    wait $HEARTBEAT 2> /dev/null
}
# The board's heartbeat stops with the link (cangen gives up on ENETDOWN) and starts again after.
link_down() {
    hb_stop
    $BB ip link set vcan0 down
}
link_up() {
    $BB ip link set vcan0 up
    hb_start
}
hb_start
sleep 0.3

# 4. guppy t200, fed through a fifo so lines arrive when the scenario says, at a real-time
# priority as a thruster driver on the vehicle would run (the emulated CPUs are slow and shared
# with the scenario's own processes).
mkfifo /dev/shm/throttles
chrt -f 20 "$GUPPY" t200 --can vcan0 --tx-hz "$TX_HZ" --require-heartbeat --heartbeat-timeout "$HB_TIMEOUT" \
    --stats-json \
    < /dev/shm/throttles > "$R/guppy.out" 2> "$R/guppy.err" &
GUPPY_PID=$!
exec 3> /dev/shm/throttles
ev guppy-started

sleep 0.5
act throttles-a line "$THROTTLES_A"
sleep 2.5
act throttles-b line "$THROTTLES_B"
sleep 1.5
act estop-engaged cansend vcan0 01B#01
sleep 1
act estop-released cansend vcan0 01B#00
sleep 1.5
act link-down link_down
sleep 0.7
act link-up link_up
sleep 1.5
act heartbeat-paused hb_stop
sleep $((HB_TIMEOUT + 1))
act heartbeat-resumed hb_start
sleep 1.5
act sigterm kill -TERM $GUPPY_PID
wait $GUPPY_PID
echo $? > "$R/guppy.rc"
ev guppy-exited
exec 3>&-

hb_stop
candump_stop candump

# 5. Bad input: exit status 2 (zeros are sent first; candump is no longer listening).
echo "2 0 0 0 0 0 0 0" | "$GUPPY" t200 --can vcan0 > /dev/null 2> "$R/badinput.err"
echo $? > "$R/badinput.rc"

# 6. The node: odometry over DDS on the guest's loopback -> CAN frames on vcan0. The node's own
# latency probe starts it as a child driving vcan0 with the params' CAN settings (can_tx_hz
# grid) and flips the odometry's surge speed; each flip's CLOCK_REALTIME publication time goes to
# flips.log, candump's receive timestamps (the same clock) to candump-node.log. Loopback up with
# multicast routed to it, as RustDDS's discovery needs (the guest has no other interface).
$BB ip link set lo up
$BB ip link set lo multicast on
$BB ip route add 224.0.0.0/4 dev lo
candump_start candump-node
hb_start
ev node-start
"$GUPPY" bench latency --params "$PARAMS" --samples "$ODOM_SAMPLES" --can vcan0 \
    --flip-log "$R/flips.log" < /dev/null > "$R/node.out" 2> "$R/node.err"
echo $? > "$R/node.rc"
ev node-done
hb_stop
candump_stop candump-node

# 7. The kernel's queue full (issue 24): a netem qdisc in front of vcan0 holds at most
# $QUEUE_FRAMES frames; a send beyond that fails with ENOBUFS, as on an adapter whose queue is
# full. candump sees a frame when the queue takes it (vcan's local echo happens at send time).
# First it sends one every 2 ms ($QUEUE_RATE of 16-byte CAN frames, fewer than guppy wants):
# guppy t200 holds one line for 3 s. Then it holds every frame for 60 s (nothing leaves, as on
# a bus with no board acking): the shutdown zeros cannot be confirmed. No heartbeat runs here:
# its frames would take places in the queue.
if [ -z "$TC" ]; then
    echo "no tc (iproute2) on the host" > "$R/queue.skipped"
elif ! grep -q "^sch_netem " /proc/modules; then
    echo "no sch_netem module in this kernel" > "$R/queue.skipped"
elif ! "$TC" qdisc add dev vcan0 root netem rate "$QUEUE_RATE" limit "$QUEUE_FRAMES" 2> "$R/tc.err"; then
    echo "tc qdisc add netem failed: $(cat "$R/tc.err")" > "$R/queue.skipped"
else
    candump_start candump-queue
    ev queue-draining-start
    echo "$THROTTLES_A" | "$GUPPY" t200 --can vcan0 --tx-hz "$TX_HZ" --duration 3 \
        > /dev/null 2> "$R/queue-draining.err"
    echo $? > "$R/queue-draining.rc"
    ev queue-draining-done
    "$TC" qdisc replace dev vcan0 root netem delay 60s limit "$QUEUE_FRAMES" 2>> "$R/tc.err"
    echo "$THROTTLES_A" | "$GUPPY" t200 --can vcan0 --tx-hz "$TX_HZ" --duration 1 \
        > /dev/null 2> "$R/queue-stuck.err"
    echo $? > "$R/queue-stuck.rc"
    ev queue-stuck-done
    "$TC" qdisc del dev vcan0 root 2>> "$R/tc.err"
    candump_stop candump-queue
fi

cat /proc/net/can/stats > "$R/can_stats.txt" 2> /dev/null
ev guest-done
