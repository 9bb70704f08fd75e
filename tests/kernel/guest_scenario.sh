#!/bin/sh
# The scenario run inside the test VM by tests/kernel/can_kernel_test.py.
#
# It runs chrooted into the host's root file system (shared read-only over virtio-9p), with
# /tmp a tmpfs and $RESULTS (the same path as on the host) writable. vcan0 exists and is up.
# It drives the project's own `guppy t200` against vcan0 while candump (can-utils) records
# every frame, injects the board's frames with cansend, toggles the link, and writes what it
# did with timestamps to events.log; the host analyses the files afterwards.
set -u
. "$RESULTS/params.env"
R=$RESULTS
BB=/bin/busybox

now() { date +%s.%N; }
ev() { echo "$(now) $*" >> "$R/events.log"; }
le32() {
    n=$1
    printf '%02X%02X%02X%02X' $((n & 255)) $(((n >> 8) & 255)) $(((n >> 16) & 255)) $(((n >> 24) & 255))
}

: > "$R/events.log"
ev guest-start "$(uname -r)"

# 1. A missing interface is a start-up error that names it.
"$GUPPY" t200 --can vcan9 < /dev/null > "$R/missing.out" 2> "$R/missing.err"
echo $? > "$R/missing.rc"

# 2. The observer: candump, line-buffered, surviving the link going down, big receive buffer.
stdbuf -oL candump -L -D -d -r 4194304 vcan0 > "$R/candump.log" 2> "$R/candump.err" &
CANDUMP=$!
i=0
until grep -q vcan0 /proc/net/can/rcvlist_all 2> /dev/null; do
    i=$((i + 1))
    if [ $i -gt 100 ]; then
        ev candump-not-registered
        break
    fi
    sleep 0.05
done
cp /proc/net/can/rcvlist_all "$R/rcvlist_all.txt" 2> /dev/null
ev candump-ready

# 3. A stand-in for the board's heartbeat (0x010, int32 LE ms since boot), every 200 ms.
(
    ms=0
    while [ ! -e /tmp/hb.stop ]; do
        if [ ! -e /tmp/hb.pause ]; then
            cansend vcan0 "010#$(le32 $ms)" 2> /dev/null
        fi
        ms=$((ms + 200))
        sleep 0.2
    done
) &
HEARTBEAT=$!
sleep 0.3

# 4. guppy t200, fed through a fifo so lines arrive when the scenario says.
mkfifo /tmp/throttles
"$GUPPY" t200 --can vcan0 --tx-hz "$TX_HZ" --require-heartbeat --stats-json \
    < /tmp/throttles > "$R/guppy.out" 2> "$R/guppy.err" &
GUPPY_PID=$!
exec 3> /tmp/throttles
ev guppy-started

sleep 0.5
echo "$THROTTLES_A" >&3
ev throttles-a
sleep 2.5
echo "$THROTTLES_B" >&3
ev throttles-b
sleep 1.5
cansend vcan0 01B#01
ev estop-engaged
sleep 1
cansend vcan0 01B#00
ev estop-released
sleep 1.5
$BB ip link set vcan0 down
ev link-down
sleep 1
$BB ip link set vcan0 up
ev link-up
sleep 1.5
touch /tmp/hb.pause
ev heartbeat-paused
sleep 3
rm -f /tmp/hb.pause
ev heartbeat-resumed
sleep 1.5
kill -TERM $GUPPY_PID
ev sigterm
wait $GUPPY_PID
echo $? > "$R/guppy.rc"
ev guppy-exited
exec 3>&-

sleep 0.3
kill -INT $CANDUMP
wait $CANDUMP 2> /dev/null
touch /tmp/hb.stop
wait $HEARTBEAT 2> /dev/null

# 5. Bad input: exit status 2 (zeros are sent first; candump is no longer listening).
echo "2 0 0 0 0 0 0 0" | "$GUPPY" t200 --can vcan0 > /dev/null 2> "$R/badinput.err"
echo $? > "$R/badinput.rc"

cat /proc/net/can/stats > "$R/can_stats.txt" 2> /dev/null
ev guest-done
