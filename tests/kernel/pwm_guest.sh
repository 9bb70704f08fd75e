#!/bin/sh
# The scenario run inside the test VM by tests/kernel/pwm_kernel_test.py.
#
# It runs chrooted into the host's root file system (shared read-only over virtio-9p), with
# /dev/shm a tmpfs for the FIFOs and $RESULTS writable. i2c-dev is loaded and i2c-stub emulates
# a chip at 0x40. It drives the project's own `guppy pwm` against that chip and reads the
# registers back with busybox's i2cdump, writing each dump and the times around it; the host
# computes the expected registers and compares.
set -u
. "$RESULTS/params.env"
R=$RESULTS
BB=/bin/busybox

now() { date +%s.%N; }
ev() { t=$(now); echo "$t $t $*" >> "$R/events.log"; }

: > "$R/events.log"
: > "$R/dumps.log"
ev guest-start "$(uname -r)"

# The stub's bus number (the VM has no other I2C adapter, but do not count on it).
BUS=
for d in /sys/class/i2c-dev/i2c-*; do
    if grep -q "SMBus stub" "$d/name" 2>/dev/null; then
        BUS=${d##*/i2c-}
    fi
done
echo "$BUS" > "$R/bus"
DEV=/dev/i2c-$BUS

# dump NAME [FIRST-LAST]: the registers (all 256, or MODE1 to LED15_OFF_H: each read is a
# logged stub transfer, slow under emulation), with the times just before and just after.
dump() {
    before=$(now)
    $BB i2cdump -y -r "${2:-0x00-0xff}" "$BUS" 0x40 b > "$R/dump.$1" 2>&1
    after=$(now)
    echo "$before $after $1" >> "$R/dumps.log"
}
CH=0x00-0x45
dump initial

# 1. A missing bus and a chip that does not answer: configuration faults at start.
"$GUPPY" pwm --i2c /dev/i2c-99 --arming 0 < /dev/null > "$R/missing.out" 2> "$R/missing.err"
echo $? > "$R/missing.rc"
"$GUPPY" pwm --i2c "$DEV" --address 0x41 --arming 0 < /dev/null > "$R/nochip.out" 2> "$R/nochip.err"
echo $? > "$R/nochip.rc"
dump after-faults

# 2. The table: the first line arrives during arming (neutral must stay out until it ends),
# then each line is held and read back; the end of input ends with neutral.
mkfifo /dev/shm/pwm.in
ev run-start
"$GUPPY" pwm --i2c "$DEV" $PARAMS_ARGS --arming "$ARMING" < /dev/shm/pwm.in > "$R/run.out" 2> "$R/run.err" &
pid=$!
exec 3> /dev/shm/pwm.in
echo "$ARMING_LINE" >&3
# The start sequence ends with MODE1 = RESTART | AI (the stub keeps it); from then on only
# channel writes follow, and until the arming time is over they must all be neutral.
n=0
while [ "$($BB i2cget -y "$BUS" 0x40 0x00 b 2>/dev/null)" != "0xa0" ] && [ $n -lt 600 ]; do
    sleep 0.05
    n=$((n + 1))
done
ev started
i=0
while [ $i -lt "$ARMING_DUMPS" ]; do
    dump arming.$i $CH
    i=$((i + 1))
done
sleep "$ARMED_WAIT"
dump armed
k=0
echo "$LINES" | tr ';' '\n' | while read -r l; do
    echo "$l" >&3
    sleep "$SETTLE"
    dump row.$k $CH
    k=$((k + 1))
done
ev end-of-input
exec 3>&-
wait $pid
echo $? > "$R/run.rc"
dump end $CH

# 3. SIGTERM while driving: neutral after, exit 0.
mkfifo /dev/shm/term.in
"$GUPPY" pwm --i2c "$DEV" $PARAMS_ARGS --arming 0.2 --duration 600 < /dev/shm/term.in > "$R/term.out" 2> "$R/term.err" &
pid=$!
exec 4> /dev/shm/term.in
echo "$TERM_LINE" >&4
sleep "$TERM_WAIT"
dump term.before $CH
ev sigterm
kill -TERM $pid
wait $pid
echo $? > "$R/term.rc"
dump term.after $CH
exec 4>&-

# 4. A bad line (a throttle outside [-1, 1]) after a good one: neutral, exit 2.
printf '%s\n%s\n' "$TERM_LINE" "$BAD_LINE" | "$GUPPY" pwm --i2c "$DEV" $PARAMS_ARGS --arming 0 > "$R/bad.out" 2> "$R/bad.err"
echo $? > "$R/bad.rc"
dump bad.after $CH

# 5. The params file's settings: a channel map, reversed motors, narrower limits, 100 Hz.
mkfifo /dev/shm/params.in
"$GUPPY" pwm --i2c "$DEV" --params "$R/pwm_params.yaml" --arming 0 < /dev/shm/params.in > "$R/params.out" 2> "$R/params.err" &
pid=$!
exec 5> /dev/shm/params.in
echo "$PARAMS_LINE" >&5
sleep "$TERM_WAIT"
dump params.line
exec 5>&-
wait $pid
echo $? > "$R/params.rc"
dump params.end

# 6. The node: thruster_output pca9685 on the stub (default channel map, 50 Hz), odometry
# from guppy sim-node and the state from guppy state, over DDS on the guest's loopback.
ip link set lo up
ip link set lo multicast on
ip route add 224.0.0.0/4 dev lo
# seen TEXT N: waits (at most 60 s) until the node's log has TEXT at least N times.
seen() {
    n=0
    while [ "$(grep -c "$1" "$R/node.err" 2>/dev/null)" -lt "$2" ] && [ $n -lt 300 ]; do
        sleep 0.2
        n=$((n + 1))
    done
}
"$GUPPY" sim-node --vehicle guppy --run-for 400 > "$R/simnode.out" 2> "$R/simnode.err" &
sim=$!
# MODE1 back to 0: the node's start sequence ends with 0xa0 again.
$BB i2cset -y "$BUS" 0x40 0x00 0x00 b
ev node-start
"$GUPPY" node --params "$R/pwm_node.yaml" --param "pwm_i2c_device=$DEV" \
    --param initial_state=HOLDING --param dt_us=10000 --param odom_timeout=2.0 --run-for 400 \
    > "$R/node.out" 2> "$R/node.err" &
node=$!
n=0
while [ "$($BB i2cget -y "$BUS" 0x40 0x00 b 2>/dev/null)" != "0xa0" ] && [ $n -lt 600 ]; do
    sleep 0.05
    n=$((n + 1))
done
ev node-started
# Dumps through the arming time and past it (by the clock: dumps are faster on an idle host).
until_s=$(($(date +%s) + ${NODE_ARMING%.*} + 8))
i=0
while [ $i -lt "$NODE_DUMPS" ] && { [ $i -lt 2 ] || [ "$(date +%s)" -lt $until_s ]; }; do
    dump node.$i $CH
    i=$((i + 1))
    sleep 0.5
done
"$GUPPY" state DISABLED --duration 400 > "$R/state1.out" 2> "$R/state1.err" &
st=$!
seen "state DISABLED$" 1
ev node-disabled
sleep "$SETTLE"
dump node.disabled $CH
kill -TERM $st
wait $st
"$GUPPY" state HOLDING --duration 400 > "$R/state2.out" 2> "$R/state2.err" &
st=$!
seen "state HOLDING$" 1
ev node-holding
sleep 2
dump node.holding
ev node-sigterm
kill -TERM $node
wait $node
echo $? > "$R/node.rc"
dump node.term $CH
kill -TERM $st $sim
wait $st $sim
ev guest-end
