#!/usr/bin/env python3
"""Real-kernel test of `guppy pwm` against the kernel's i2c-stub standing in for a PCA9685.

Boots the same Debian kernel as the CAN test (tests/kernel/can_kernel_test.py, whose --prepare
caches it with the i2c-dev and i2c-stub modules) under QEMU, loads i2c-dev and
`i2c-stub chip_addr=0x40`, and runs tests/kernel/pwm_guest.sh inside the VM: `guppy pwm` is
fed a table of throttle lines and busybox's i2cdump reads all 256 registers back after each.
This script computes the expected registers on its own, from the datasheet's formulas
(prescale = round(osc / (4096 f)) - 1; OFF count = round(pulse x osc / (prescale + 1)),
rounding half up; the pulse 1500 + 400 t us clamped to 1100..1900), and compares: MODE1,
MODE2, PRE_SCALE, every used channel's ON/OFF registers, unused channels untouched; neutral
during the arming time, after the end of input, after SIGTERM and after a bad line; exit
statuses (0, 0, 2; 2 for a missing bus and for no chip at the address). Then the node
(`thruster_output: pca9685`) drives the stub in the guest, with odometry from `guppy sim-node`
and the state from `guppy state` over DDS on the guest's loopback: neutral on every channel
through its arming time, pulses once armed, neutral once DISABLED arrives and after SIGTERM.

Usage: pwm_kernel_test.py --guppy PATH [--cache DIR] [--work DIR] [--keep]
       pwm_kernel_test.py --prepare [--cache DIR]   (download the kernel only)

Prints SKIPPED (exit 0) only when QEMU is not installed or cannot start at all.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import can_kernel_test as ckt  # noqa: E402  (the kernel cache, the initramfs writer, QEMU)

OSC_HZ = 25e6
FREQ_HZ = 50.0
MOTORS = 8
MIN_US, NEUTRAL_US, MAX_US = 1100.0, 1500.0, 1900.0
# Long enough for the binary to start under emulation (loaded over 9p) and for several dumps
# after the start sequence (each is about 0.5 s under TCG: i2c-stub logs every transfer).
ARMING_S = 12.0
ARMING_DUMPS = 5
ARMED_WAIT_S = ARMING_S + 1.0
TERM_WAIT_S = 3.0
SETTLE_S = 0.6
# Throttle lines: the bounds, inside the dead band (+-25 us is +-0.0625), at its edge, NaN,
# beyond the limits after clamping is impossible (lines outside [-1, 1] are refused).
ARMING_LINE = "1 -1 1 -1 1 -1 1 -1"
LINES = [
    "0 0 0 0 0 0 0 0",
    "1 -1 0.5 -0.5 0.0625 -0.0625 0.03 -0.03",
    "-1 1 -0.5 0.5 0.01 -0.01 0.999 -0.999",
    "0.25 -0.25 0.75 -0.75 0.1 -0.1 nan 0",
    "1 1 1 1 1 1 1 1",
]
TERM_LINE = "0.5 -0.5 0.5 -0.5 0.5 -0.5 0.5 -0.5"
BAD_LINE = "2 0 0 0 0 0 0 0"

# The params-file phase: config/guppy.yaml with these PWM settings.
PARAMS_FILE = HERE.parent.parent / "config" / "guppy.yaml"
PARAMS_CHANNELS = [7, 6, 5, 4, 3, 2, 1, 0]
PARAMS_REVERSED = [1, 6]
PARAMS_MIN_US, PARAMS_MAX_US, PARAMS_FREQ_HZ = 1200.0, 1800.0, 100.0
PARAMS_LINE = "1 -1 0.5 -0.5 0.25 -0.25 1 -1"
PARAMS_EXTRA = (
    "    thruster_output: pca9685\n"
    f"    pwm_channels: {PARAMS_CHANNELS}\n"
    f"    pwm_reversed: {PARAMS_REVERSED}\n"
    f"    pwm_min_us: {PARAMS_MIN_US}\n"
    f"    pwm_max_us: {PARAMS_MAX_US}\n"
    f"    pwm_frequency_hz: {PARAMS_FREQ_HZ}\n"
)

# The node phase: config/guppy.yaml driving the stub (default channel map, 50 Hz), HOLDING
# from the start (--param), odometry from `guppy sim-node` in the guest; a 100 Hz loop keeps
# the emulated machine's load down. Dumps about every second through the arming time and after.
NODE_ARMING_S = 20.0
NODE_DUMPS = 40
NODE_EXTRA = (
    "    thruster_output: pca9685\n"
    f"    pwm_arming_s: {NODE_ARMING_S}\n"
)

MODE1_EXPECTED = 0xA0  # RESTART | AI as last written: i2c-stub keeps it (a real chip reads 0x20)
MODE2_EXPECTED = 0x04  # OUTDRV


def log(message: str) -> None:
    print(f"[kernel-pwm] {message}", flush=True)


def half_up(x: float) -> int:
    return math.floor(x + 0.5)


PRESCALE = half_up(OSC_HZ / (4096 * FREQ_HZ)) - 1


def prescale_for(freq_hz: float) -> int:
    return half_up(OSC_HZ / (4096 * freq_hz)) - 1


def pulse_us(throttle: float, reversed_: bool = False, low: float = MIN_US, high: float = MAX_US) -> float:
    if throttle != throttle:
        throttle = 0.0
    throttle = max(-1.0, min(1.0, throttle))
    if reversed_:
        throttle = -throttle
    return max(low, min(high, NEUTRAL_US + 400.0 * throttle))


def off_count(pulse: float, prescale: int = PRESCALE) -> int:
    return max(1, min(4095, half_up(pulse * OSC_HZ / ((prescale + 1) * 1e6))))


def params_expected() -> tuple[int, dict[int, int]]:
    """The params phase: its prescale and the OFF count per channel."""
    prescale = prescale_for(PARAMS_FREQ_HZ)
    counts = {}
    for motor, value in enumerate(float(v) for v in PARAMS_LINE.split()):
        pulse = pulse_us(value, motor in PARAMS_REVERSED, PARAMS_MIN_US, PARAMS_MAX_US)
        counts[PARAMS_CHANNELS[motor]] = off_count(pulse, prescale)
    return prescale, counts


NEUTRAL_COUNT = off_count(NEUTRAL_US)


def expected_counts(line: str) -> list[int]:
    values = [float(v) for v in line.split()]
    return [off_count(pulse_us(v)) for v in values]


def parse_dump(path: Path, first: int = 0x00, last: int = 0xFF) -> list[int] | None:
    """i2cdump's rows (`NN: xx xx ...`, blanks outside its -r range) as 256 registers, -1
    where not read; None when a register of first..last is missing."""
    regs = [-1] * 256
    row = re.compile(r"^([0-9a-f]{2}): (.*)$")
    for text in path.read_text(errors="replace").splitlines():
        m = row.match(text.strip("\n").lower())
        if not m:
            continue
        base = int(m.group(1), 16)
        for i in range(16):
            token = m.group(2)[3 * i : 3 * i + 2]
            if re.fullmatch(r"[0-9a-f]{2}", token):
                regs[base + i] = int(token, 16)
    if any(regs[i] < 0 for i in range(first, last + 1)):
        return None
    return regs


def channel(regs: list[int], ch: int) -> tuple[int, int, int, int]:
    """(ON count, OFF count, full-on bit, full-off bit)."""
    b = 6 + 4 * ch
    return (
        regs[b] | (regs[b + 1] & 0x0F) << 8,
        regs[b + 2] | (regs[b + 3] & 0x0F) << 8,
        regs[b + 1] >> 4 & 1,
        regs[b + 3] >> 4 & 1,
    )


class Checks:
    def __init__(self) -> None:
        self.passed = 0
        self.failed = 0

    def check(self, ok: bool, what: str, detail: str = "") -> None:
        if ok:
            self.passed += 1
            log(f"ok: {what}")
        else:
            self.failed += 1
            log(f"FAIL: {what}" + (f" ({detail})" if detail else ""))


def read_rc(results: Path, name: str) -> str:
    path = results / f"{name}.rc"
    return path.read_text().strip() if path.exists() else "missing"


def dump_times(results: Path) -> dict[str, tuple[float, float]]:
    times = {}
    for text in (results / "dumps.log").read_text().splitlines():
        before, after, name = text.split()[:3]
        times[name] = (float(before), float(after))
    return times


def event_times(results: Path) -> dict[str, float]:
    return {p[2]: float(p[0]) for p in (l.split() for l in (results / "events.log").read_text().splitlines()) if len(p) >= 3}


def check_counts(regs: list[int] | None, want: list[int], what: str, checks: Checks) -> None:
    if regs is None:
        checks.check(False, what, "incomplete dump")
        return
    got = [channel(regs, ch) for ch in range(MOTORS)]
    wanted = [(0, w, 0, 0) for w in want]
    checks.check(got == wanted, what, f"got {got}, want {wanted}")


def analyse(results: Path, checks: Checks) -> list[tuple[str, list[int]]]:
    """The checks; returns the register table (line, OFF counts) for the log."""
    table = []
    times = dump_times(results)
    events = event_times(results)
    full = {"initial", "after-faults", "armed", "params.line"}
    dumps = {name: parse_dump(results / f"dump.{name}", 0, 0xFF if name in full else 0x45) for name in times}
    checks.check(read_rc(results, "missing") == "2", "a missing bus: exit status 2",
                 f"exit {read_rc(results, 'missing')}: {(results / 'missing.err').read_text(errors='replace')[-300:]}")  # fmt: skip
    missing_err = (results / "missing.err").read_text(errors="replace")
    checks.check("/dev/i2c-99" in missing_err, "the missing bus is named in the error", missing_err[-300:])
    nochip_err = (results / "nochip.err").read_text(errors="replace")
    checks.check(read_rc(results, "nochip") == "2" and "0x41" in nochip_err,
                 "no chip at 0x41: exit status 2, the address named", f"exit {read_rc(results, 'nochip')}: {nochip_err[-300:]}")  # fmt: skip
    initial = dumps.get("initial")
    checks.check(initial is not None and initial == dumps.get("after-faults"),
                 "the failed starts wrote nothing to the chip at 0x40")  # fmt: skip

    run_start = events["run-start"]
    arming_end = run_start + ARMING_S
    started = events.get("started", arming_end)
    checks.check(started < arming_end, "the start sequence ended (MODE1 = 0xa0) within the arming time",
                 f"{started - run_start:.2f} s after the start")  # fmt: skip
    judged = 0
    for i in range(ARMING_DUMPS):
        name = f"arming.{i}"
        regs = dumps.get(name)
        if regs is None or times[name][0] < started or times[name][1] >= arming_end:
            continue
        judged += 1
        chans = [channel(regs, ch) for ch in range(MOTORS)]
        checks.check(all(c == (0, NEUTRAL_COUNT, 0, 0) for c in chans),
                     f"{name} ({times[name][1] - run_start:.1f} s after the start, arming {ARMING_S:g} s): "
                     f"neutral ({NEUTRAL_COUNT}) on every channel although the line asks otherwise", f"{chans}")  # fmt: skip
    checks.check(judged >= 2, "at least two dumps fell between the start sequence and the end of arming",
                 f"{judged} did")  # fmt: skip
    armed = dumps.get("armed")
    if armed is not None:
        checks.check(armed[0x00] == MODE1_EXPECTED, f"MODE1 = {MODE1_EXPECTED:#04x}", f"{armed[0]:#04x}")
        checks.check(armed[0x01] == MODE2_EXPECTED, f"MODE2 = {MODE2_EXPECTED:#04x}", f"{armed[1]:#04x}")
        checks.check(armed[0xFE] == PRESCALE, f"PRE_SCALE = {PRESCALE}", f"{armed[0xFE]}")
    check_counts(armed, expected_counts(ARMING_LINE), "after the arming time: the line sent during it", checks)
    table.append((ARMING_LINE, expected_counts(ARMING_LINE)))
    for k, line in enumerate(LINES):
        want = expected_counts(line.replace("nan", "0"))
        check_counts(dumps.get(f"row.{k}"), want, f"line {line!r}: OFF counts {want}", checks)
        table.append((line, want))
    for name in ["armed", "row.0", f"row.{len(LINES) - 1}"]:
        regs = dumps.get(name)
        if regs is not None:
            rest = [channel(regs, ch) for ch in range(MOTORS, 16)]
            checks.check(all(c == (0, 0, 0, 0) for c in rest), f"{name}: channels 8-15 untouched", f"{rest}")
    checks.check(read_rc(results, "run") == "0", "end of input: exit 0", f"exit {read_rc(results, 'run')}")
    check_counts(dumps.get("end"), [NEUTRAL_COUNT] * MOTORS, "end of input: neutral on every channel", checks)
    check_counts(dumps.get("term.before"), expected_counts(TERM_LINE), "before SIGTERM: the line", checks)
    checks.check(read_rc(results, "term") == "0", "SIGTERM: exit 0", f"exit {read_rc(results, 'term')}")
    check_counts(dumps.get("term.after"), [NEUTRAL_COUNT] * MOTORS, "after SIGTERM: neutral on every channel", checks)
    checks.check(read_rc(results, "bad") == "2", "a bad line: exit 2", f"exit {read_rc(results, 'bad')}")
    check_counts(dumps.get("bad.after"), [NEUTRAL_COUNT] * MOTORS, "after a bad line: neutral on every channel", checks)
    prescale, by_channel = params_expected()
    regs = dumps.get("params.line")
    if regs is not None:
        checks.check(regs[0xFE] == prescale, f"--params at {PARAMS_FREQ_HZ:g} Hz: PRE_SCALE = {prescale}", f"{regs[0xFE]}")
    want = [by_channel[ch] for ch in range(MOTORS)]
    check_counts(regs, want, f"--params (channels {PARAMS_CHANNELS}, reversed {PARAMS_REVERSED}, "
                 f"{PARAMS_MIN_US:g}-{PARAMS_MAX_US:g} us): OFF counts by channel {want}", checks)  # fmt: skip
    checks.check(read_rc(results, "params") == "0", "--params: exit 0", f"exit {read_rc(results, 'params')}")
    neutral = off_count(NEUTRAL_US, prescale)
    check_counts(dumps.get("params.end"), [neutral] * MOTORS, f"--params: neutral ({neutral}) at the end", checks)
    table.append((f"{PARAMS_LINE} (--params)", want))
    analyse_node(results, dumps, times, events, checks)
    return table


def is_neutral(regs: list[int] | None) -> bool:
    return regs is not None and all(channel(regs, ch) == (0, NEUTRAL_COUNT, 0, 0) for ch in range(MOTORS))


def analyse_node(results: Path, dumps: dict, times: dict, events: dict, checks: Checks) -> None:
    """The node phase: neutral while the ESCs arm although it drives, pulses after, neutral
    in the tick DISABLED arrives and after SIGTERM."""
    start = events.get("node-start")
    started = events.get("node-started")
    node_err = (results / "node.err").read_text(errors="replace") if (results / "node.err").exists() else ""
    if start is None or started is None:
        checks.check(False, "node: the start sequence ran", node_err[-500:])
        return
    arming_end = start + NODE_ARMING_S
    during = [f"node.{i}" for i in range(NODE_DUMPS) if f"node.{i}" in times and times[f"node.{i}"][1] < arming_end]
    after = [f"node.{i}" for i in range(NODE_DUMPS)
             if f"node.{i}" in times and times[f"node.{i}"][0] > started + NODE_ARMING_S + 1.0]  # fmt: skip
    checks.check(len(during) >= 2, "node: at least two dumps during the arming time", f"{len(during)}")
    bad = [n for n in during if not is_neutral(dumps.get(n))]
    checks.check(not bad, f"node: neutral ({NEUTRAL_COUNT}) on every channel in all {len(during)} dumps of the "
                 f"{NODE_ARMING_S:g} s arming time", f"not neutral: {bad}")  # fmt: skip
    driving = [n for n in after if dumps.get(n) is not None and not is_neutral(dumps[n])]
    checks.check(bool(driving), "node: pulses other than neutral once armed (holding depth, buoyant)",
                 f"{len(after)} dumps after arming, none driving")  # fmt: skip
    lo, hi = off_count(MIN_US), off_count(MAX_US)
    within = all(lo <= channel(dumps[n], ch)[1] <= hi for n in driving for ch in range(MOTORS))
    checks.check(within, f"node: every OFF count within {lo}..{hi} (1100-1900 us)")
    checks.check(is_neutral(dumps.get("node.disabled")), "node: neutral on every channel once DISABLED arrived")
    holding = dumps.get("node.holding")
    checks.check(holding is not None and not is_neutral(holding), "node: pulses again after HOLDING")
    if holding is not None:
        checks.check(holding[0xFE] == PRESCALE, f"node: PRE_SCALE = {PRESCALE}", f"{holding[0xFE]}")
    checks.check(read_rc(results, "node") == "0", "node: SIGTERM, exit 0", f"exit {read_rc(results, 'node')}: {node_err[-500:]}")
    check_counts(dumps.get("node.term"), [NEUTRAL_COUNT] * MOTORS, "node: neutral on every channel after SIGTERM", checks)
    checks.check("PCA9685 neutral on all 8 motors" in node_err, "node: its exit line says every ESC took neutral",
                 node_err[-300:])  # fmt: skip
    first = [channel(dumps[n], ch)[1] for n in driving[:1] for ch in range(MOTORS)]
    log(f"node: {len(during)} dumps during arming all neutral; first driving dump OFF counts {first}")


INIT = r"""#!/bin/busybox sh
/bin/busybox mkdir -p /proc /sys /dev /newroot
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
/bin/busybox --install -s /bin
echo "GUPPY-INIT kernel $(uname -r)"
for m in $(cat /modules.order); do
    insmod /modules/$m.ko || echo "GUPPY-FAIL insmod $m"
done
insmod /modules/i2c_dev.ko || echo "GUPPY-FAIL insmod i2c_dev"
insmod /modules/i2c_stub.ko chip_addr=0x40 || echo "GUPPY-FAIL insmod i2c_stub"
mount -t 9p -o trans=virtio,version=9p2000.L,ro,msize=262144,cache=loose hostroot /newroot \
    || echo "GUPPY-FAIL mount hostroot"
mount -t proc proc /newroot/proc
mount -t sysfs sys /newroot/sys
mount -t devtmpfs dev /newroot/dev
mkdir -p /newroot/dev/shm
mount -t tmpfs shm /newroot/dev/shm
mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 results /newroot@RESULTS@ \
    || echo "GUPPY-FAIL mount results"
echo "GUPPY-GUEST-START"
chroot /newroot /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin RESULTS=@RESULTS@ \
    /bin/sh @RESULTS@/pwm_guest.sh > /newroot@RESULTS@/guest.log 2>&1
echo "GUPPY-GUEST-EXIT $?"
sync
umount /newroot@RESULTS@
reboot -f
"""


def build_initramfs(kdir: Path, results: Path, out: Path) -> None:
    cpio = ckt.Cpio()
    for d in ["bin", "dev", "proc", "sys", "newroot", "modules"]:
        cpio.directory(d)
    cpio.char_device("dev/console", 5, 1)
    cpio.file("bin/busybox", Path("/bin/busybox").read_bytes(), 0o100755)
    # The CAN modules stay out; virtio and 9p are what the guest needs.
    order = [m for m in (kdir / "modules.order").read_text().split() if "can" not in m and m != "sch_netem"]
    extra = (kdir / "modules.extra").read_text().split()
    for key in order + extra:
        cpio.file(f"modules/{key}.ko", (kdir / "modules" / f"{key}.ko").read_bytes())
    cpio.file("modules.order", ("\n".join(order) + "\n").encode())
    cpio.file("init", INIT.replace("@RESULTS@", str(results)).encode(), 0o100755)
    out.write_bytes(cpio.bytes())


def boot(qemu: str, kdir: Path, initrd: Path, results: Path, console: Path) -> tuple[str, Path, int | None] | None:
    kernels = [kdir / "vmlinux"] if (kdir / "vmlinux").exists() else []
    kernels.append(kdir / "vmlinuz")
    accels = (["kvm"] if ckt.kvm_really_works() else []) + ["tcg"]
    for accel in accels:
        for kernel in kernels:
            cmd = ckt.qemu_command(qemu, kernel, initrd, results, accel)
            log(f"booting {kernel.name} under QEMU {accel.upper()}")
            watchdog = 30.0 if (accel == "kvm" or kernel.name == "vmlinux") else None
            rc, init_seen = ckt.run_vm(cmd, console, watchdog, timeout_s=420.0)
            if init_seen:
                return accel, kernel, rc
            log(f"{kernel.name} under {accel} did not reach init (exit {rc}); trying the next way")
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--guppy", help="the guppy binary")
    parser.add_argument("--cache", help="kernel cache directory")
    parser.add_argument("--work", help="work directory (kept)")
    parser.add_argument("--keep", action="store_true", help="keep the work directory")
    parser.add_argument("--prepare", action="store_true", help="only download and unpack the kernel (needs apt)")
    args = parser.parse_args()
    kdir = ckt.prepare_kernel(ckt.cache_root(args.cache))
    if args.prepare:
        log(f"kernel ready in {kdir}")
        return 0
    if not args.guppy:
        parser.error("--guppy is required")
    guppy = str(Path(args.guppy).resolve())
    if not os.access(guppy, os.X_OK):
        log(f"FAIL: {guppy} is not an executable")
        return 1
    qemu = shutil.which("qemu-system-x86_64")
    if qemu is None:
        print("SKIPPED: kernel PWM test: qemu-system-x86_64 is not installed (apt-get install qemu-system-x86)")
        return 0
    version = subprocess.run([qemu, "--version"], capture_output=True, text=True, check=False)
    if version.returncode != 0:
        print(f"SKIPPED: kernel PWM test: QEMU cannot run: {version.stderr.strip() or version.returncode}")
        return 0
    if not Path("/bin/busybox").exists():
        log("FAIL: /bin/busybox not found (apt-get install busybox-static)")
        return 1
    if not (kdir / "modules.extra").exists():
        log(f"FAIL: {kdir} has no i2c modules: run tests/kernel/can_kernel_test.py --prepare")
        return 1

    t_start = time.monotonic()
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="guppy-pwm-vm-"))
    work.mkdir(parents=True, exist_ok=True)
    results = work / "results"
    shutil.rmtree(results, ignore_errors=True)
    results.mkdir()
    shutil.copy2(HERE / "pwm_guest.sh", results / "pwm_guest.sh")
    params_text = PARAMS_FILE.read_text()
    marker = "  ros__parameters:\n"
    if marker not in params_text:
        log(f"FAIL: {PARAMS_FILE} has no `{marker.strip()}` line")
        return 1
    (results / "pwm_params.yaml").write_text(params_text.replace(marker, marker + PARAMS_EXTRA, 1))
    (results / "pwm_node.yaml").write_text(params_text.replace(marker, marker + NODE_EXTRA, 1))
    (results / "params.env").write_text(
        f"GUPPY='{guppy}'\nARMING='{ARMING_S:g}'\nARMING_DUMPS='{ARMING_DUMPS}'\n"
        f"ARMED_WAIT='{ARMED_WAIT_S:g}'\nTERM_WAIT='{TERM_WAIT_S:g}'\nSETTLE='{SETTLE_S:g}'\nARMING_LINE='{ARMING_LINE}'\n"
        f"LINES='{';'.join(LINES)}'\nTERM_LINE='{TERM_LINE}'\nBAD_LINE='{BAD_LINE}'\n"
        f"PARAMS_ARGS='--motors {MOTORS}'\nPARAMS_LINE='{PARAMS_LINE}'\nNODE_DUMPS='{NODE_DUMPS}'\nNODE_ARMING='{NODE_ARMING_S:g}'\n"
    )
    initrd = work / "initramfs.cpio"
    build_initramfs(kdir, results, initrd)
    console = work / "console.log"
    outcome = boot(qemu, kdir, initrd, results, console)
    console_text = console.read_text(errors="replace")
    checks = Checks()
    if outcome is None:
        log("console tail:\n" + "\n".join(console_text.splitlines()[-30:]))
        if not console_text.strip():
            print("SKIPPED: kernel PWM test: QEMU started but produced no output at all")
            return 0
        checks.check(False, "the kernel boots to init")
        return 1
    accel, kernel, rc = outcome
    for line in console_text.splitlines():
        if "GUPPY-FAIL" in line or "Kernel panic" in line:
            log(f"console: {line.strip()}")
    checks.check("GUPPY-GUEST-EXIT" in console_text, "the guest scenario ran to its end", f"QEMU exit {rc}")
    bus = (results / "bus").read_text().strip() if (results / "bus").exists() else ""
    checks.check(bus != "", "i2c-stub's bus found in /sys/class/i2c-dev")
    if (results / "dumps.log").exists() and bus:
        table = analyse(results, checks)
        log(f"registers read back (i2c-stub on /dev/i2c-{bus}, {accel.upper()}): MODE1 {MODE1_EXPECTED:#04x}, "
            f"MODE2 {MODE2_EXPECTED:#04x}, PRE_SCALE {PRESCALE} ({OSC_HZ / (4096 * (PRESCALE + 1)):.3f} Hz); "
            f"ON = 0 on every channel; OFF counts (channels 0-7) per line:")  # fmt: skip
        for line, counts in table:
            log(f"  {line:<44} -> {' '.join(f'{c:4d}' for c in counts)}")
    else:
        checks.check(False, "the guest wrote its results")
    if checks.failed:
        for name in ["guest.log", "run.err", "term.err", "bad.err", "node.err", "simnode.err", "state1.err"]:
            path = results / name
            if path.exists():
                log(f"{name} tail:\n" + path.read_text(errors="replace")[-2000:])
        log("console tail:\n" + "\n".join(console_text.splitlines()[-20:]))
    log(f"whole test {time.monotonic() - t_start:.1f} s; files in {work}")
    if not checks.failed and not args.keep and not args.work:
        shutil.rmtree(work, ignore_errors=True)
    print(f"kernel-pwm: {checks.passed} passed, {checks.failed} failed", flush=True)
    return 1 if checks.failed else 0


if __name__ == "__main__":
    sys.exit(main())
