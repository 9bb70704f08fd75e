#!/usr/bin/env python3
"""Real-kernel SocketCAN test of `guppy t200` and `guppy node` (stdlib only).

The machines that run the tests have no CAN in their kernel, so this boots Debian's generic
kernel (package linux-image-amd64, downloaded and unpacked once into a cache) under QEMU, loads
can, can-raw and vcan, creates vcan0 and runs tests/kernel/guest_scenario.sh inside the VM. The
guest sees the host's root file system read-only over virtio-9p (so the project's own guppy
binary, candump and cansend run unchanged) and writes its results to a second, writable 9p
share. The VM has no network device. This script then checks candump's record against what was
commanded. Then the node runs in the VM on vcan0 with its own latency probe as the odometry
source over DDS on the guest's loopback, and the time from each odometry flip to the first CAN
frame reflecting it is reported (not asserted). Last, a netem qdisc in front of vcan0 makes the
kernel's queue full (sends fail with ENOBUFS): `guppy t200` must share what gets through among
all motors and say what its shutdown zeros confirmed.

Usage: can_kernel_test.py --guppy PATH [--cache DIR] [--work DIR] [--keep] [--tx-hz HZ]
                          [--odom-samples N]
       can_kernel_test.py --prepare [--cache DIR]   (download the kernel only)

Prints SKIPPED (exit 0) only when QEMU is not installed or cannot start at all. Needs, on the
host: qemu-system-x86 (qemu-system-x86_64), busybox-static (/bin/busybox), can-utils, and
apt-get for the first download of the kernel (cached in ~/.cache/guppy-can-kernel, or
$GUPPY_KERNEL_CACHE). The run itself uses no network: the VM has no network device.
"""

from __future__ import annotations

import argparse
import bisect
import lzma
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
# The params the node runs with in the VM (its CAN settings are the shipped defaults).
NODE_PARAMS = HERE.parent.parent / "config" / "guppy.yaml"
# Modules to load, in any order (dependencies are resolved from each module's .modinfo).
WANTED_MODULES = ["can", "can-raw", "vcan", "virtio_pci", "9pnet_virtio", "9p"]
# Loaded too when the kernel package has them: netem, the qdisc that holds frames for the
# full-queue phase (without it that phase is SKIPPED, with the reason).
OPTIONAL_MODULES = ["sch_netem"]
# Kept in the cache for the PCA9685 test (tests/kernel/pwm_kernel_test.py) but not loaded by
# this test's init (i2c-stub refuses to load without a chip address): the I2C device
# interface and the kernel's fake SMBus chip. Their load order is in modules.extra.
EXTRA_MODULES = ["i2c-dev", "i2c-stub"]
BITS_PER_FRAME = 95  # classic frame, standard id, DLC 4, worst-case bit stuffing
BITRATE = 500_000
MOTOR_IDS = [0x411 + i for i in range(8)]
THROTTLES_A = [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8]
THROTTLES_A_TEXT = "0.1 -0.2 0.3 -0.4 0.5 -0.6 0.7 -0.8"
THROTTLES_B = [1.0, -1.0, 0.25, float("nan"), -0.125, 0.05, -0.75, 0.0]
THROTTLES_B_TEXT = "1, -1, 0.25, nan, -0.125, 0.05, -0.75, 0"
ZERO_ROUNDS = 3
# The full-queue phase: netem holds at most this many frames...
QUEUE_FRAMES = 4
# ... and sends them at this rate: 64 kbit/s of 16-byte CAN skbs, one frame per 2 ms, 500
# frames/s of the 800 that 8 motors at 100 Hz want.
QUEUE_RATE = "64kbit"
QUEUE_FRAMES_PER_S = 500
# The shutdown zeros' bound at guppy t200's defaults: (3 - 1) x 10 ms gaps + 100 ms of retries
# (T200Config::zero_bound); the slack is for the emulator's late wake-ups.
ZERO_BOUND_S = 0.12
ZERO_BOUND_SLACK_S = 0.5
# Settling time after an event before frames must show its effect (the loop reads the bus every
# 10 ms; emulation adds jitter).
SETTLE_S = 0.25
# guppy's --heartbeat-timeout in the test (longer than the 2 s default so that the link-down
# phase, during which the board's heartbeat cannot arrive either, stays well inside it).
HEARTBEAT_TIMEOUT_S = 3
# A gap between two frames of one id longer than this many periods is a stall of the guest.
STALL_PERIODS = 5


def statistics_mean(values: list[float]) -> float:
    return sum(values) / len(values) if values else 0.0


def log(message: str) -> None:
    print(f"[kernel-test] {message}", flush=True)


# ---------------------------------------------------------------------------------------------
# Kernel: download once, keep vmlinux and the few modules we need.


def cache_root(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    if os.environ.get("GUPPY_KERNEL_CACHE"):
        return Path(os.environ["GUPPY_KERNEL_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "guppy-can-kernel"


def resolve_kernel_package() -> str | None:
    """linux-image-amd64's current dependency, e.g. linux-image-6.1.0-58-amd64."""
    try:
        out = subprocess.run(
            ["apt-cache", "depends", "linux-image-amd64"],
            capture_output=True,
            text=True,
            check=False,
        ).stdout
    except FileNotFoundError:
        return None
    match = re.search(r"Depends:\s*(linux-image-\S+-amd64)", out)
    return match.group(1) if match else None


def modinfo_depends(ko: Path) -> list[str]:
    """The `depends=` list from a module's .modinfo ELF section."""
    data = ko.read_bytes()
    if data[:4] != b"\x7fELF" or data[4] != 2:
        raise RuntimeError(f"{ko} is not an ELF64 module")
    (shoff,) = struct.unpack_from("<Q", data, 0x28)
    shentsize, shnum, shstrndx = struct.unpack_from("<HHH", data, 0x3A)

    def section(i: int) -> tuple[int, int, int]:
        name, _type, _flags, _addr, offset, size = struct.unpack_from("<IIQQQQ", data, shoff + i * shentsize)
        return name, offset, size

    _, str_off, _ = section(shstrndx)
    for i in range(shnum):
        name, offset, size = section(i)
        end = data.index(b"\0", str_off + name)
        if data[str_off + name : end] == b".modinfo":
            for entry in data[offset : offset + size].split(b"\0"):
                if entry.startswith(b"depends="):
                    deps = entry[len(b"depends=") :].decode()
                    return [d for d in deps.split(",") if d]
            return []
    return []


def extract_vmlinux(bzimage: Path, out: Path) -> bool:
    """Unpacks the ELF vmlinux from a bzImage (xz): booting it directly via QEMU's PVH entry
    skips the BIOS and the in-guest decompression."""
    data = bzimage.read_bytes()
    start = 0
    while True:
        pos = data.find(b"\xfd7zXZ\x00", start)
        if pos < 0:
            return False
        try:
            elf = lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[pos:])
        except lzma.LZMAError:
            elf = b""
        if elf[:4] == b"\x7fELF":
            out.write_bytes(elf)
            return True
        start = pos + 1


def prepare_kernel(cache: Path) -> Path:
    """Returns a directory holding vmlinuz, maybe vmlinux, modules/*.ko and modules.order."""
    package = resolve_kernel_package()
    if package is None:
        cached = sorted(p for p in cache.glob("linux-image-*") if (p / "ready").exists())
        if not cached:
            raise RuntimeError("cannot resolve linux-image-amd64 (apt-cache) and nothing is cached")
        return cached[-1]
    kdir = cache / package
    wanted = " ".join(WANTED_MODULES + OPTIONAL_MODULES + EXTRA_MODULES) + "\n"
    wanted_file = kdir / "modules.wanted"
    if (kdir / "ready").exists() and wanted_file.exists() and wanted_file.read_text() == wanted:
        return kdir
    try:
        download_kernel(cache, package, kdir, wanted)
    except (OSError, RuntimeError, StopIteration, subprocess.CalledProcessError) as error:
        if not (kdir / "ready").exists():
            raise
        # A cache made before a module was wanted still runs every phase but that module's.
        log(f"could not refresh {package} for the modules {wanted.strip()} ({error}); using the cached one")
    return kdir


def download_kernel(cache: Path, package: str, kdir: Path, wanted: str) -> None:
    """Downloads and unpacks `package` into `kdir`: vmlinuz, vmlinux, the wanted modules."""
    log(f"downloading {package} into {cache} (once)")
    cache.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=cache) as tmp:
        tmpdir = Path(tmp)
        os.chmod(tmpdir, 0o755)  # apt's sandbox user must be able to write here
        cmd = ["apt-get", "download", package]
        if subprocess.run(cmd, cwd=tmpdir, check=False).returncode != 0:
            subprocess.run(["apt-get", "update", "-qq"], check=False)
            subprocess.run(cmd, cwd=tmpdir, check=True)
        deb = next(tmpdir.glob("*.deb"))
        root = tmpdir / "root"
        subprocess.run(["dpkg-deb", "-x", str(deb), str(root)], check=True)
        vmlinuz = next((root / "boot").glob("vmlinuz-*"))
        version = vmlinuz.name[len("vmlinuz-") :]
        moddir = next(p for p in [root / "lib/modules" / version, root / "usr/lib/modules" / version] if p.exists())
        by_name = {}
        for ko in moddir.rglob("*.ko"):
            by_name[ko.stem.replace("-", "_")] = ko
        order: list[str] = []

        def visit(name: str) -> None:
            key = name.replace("-", "_")
            if key in order:
                return
            ko = by_name.get(key)
            if ko is None:
                raise RuntimeError(f"module {name} not in {package}")
            for dep in modinfo_depends(ko):
                visit(dep)
            order.append(key)

        for name in WANTED_MODULES:
            visit(name)
        for name in OPTIONAL_MODULES:
            if name.replace("-", "_") in by_name:
                visit(name)
            else:
                log(f"module {name} not in {package}: its phase will be skipped")
        base = len(order)
        for name in EXTRA_MODULES:
            if name.replace("-", "_") in by_name:
                visit(name)
        extra = order[base:]
        del order[base:]
        staging = cache / (package + ".staging")
        shutil.rmtree(staging, ignore_errors=True)
        (staging / "modules").mkdir(parents=True)
        for key in order + extra:
            shutil.copy2(by_name[key], staging / "modules" / (key + ".ko"))
        (staging / "modules.order").write_text("\n".join(order) + "\n")
        (staging / "modules.extra").write_text("".join(key + "\n" for key in extra))
        shutil.copy2(vmlinuz, staging / "vmlinuz")
        if not extract_vmlinux(vmlinuz, staging / "vmlinux"):
            log("could not unpack vmlinux from the bzImage; will boot the bzImage")
        (staging / "version").write_text(version + "\n")
        (staging / "modules.wanted").write_text(wanted)
        (staging / "ready").write_text("")
        shutil.rmtree(kdir, ignore_errors=True)
        staging.rename(kdir)


# ---------------------------------------------------------------------------------------------
# Initramfs: static busybox, the modules, an init script. Written as a newc cpio by hand.


class Cpio:
    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.ino = 1

    def _entry(self, name: str, mode: int, data: bytes = b"", rdev: tuple[int, int] = (0, 0)) -> None:
        encoded = name.encode() + b"\0"
        fields = [self.ino, mode, 0, 0, 1, 0, len(data), 0, 0, rdev[0], rdev[1], len(encoded), 0]
        header = b"070701" + b"".join(b"%08X" % f for f in fields)
        self.ino += 1
        blob = header + encoded
        blob += b"\0" * (-len(blob) % 4)
        blob += data + b"\0" * (-len(data) % 4)
        self.parts.append(blob)

    def directory(self, name: str) -> None:
        self._entry(name, 0o040755)

    def file(self, name: str, data: bytes, mode: int = 0o100644) -> None:
        self._entry(name, mode, data)

    def char_device(self, name: str, major: int, minor: int) -> None:
        self._entry(name, 0o020600, rdev=(major, minor))

    def bytes(self) -> bytes:
        self._entry("TRAILER!!!", 0)
        return b"".join(self.parts)


INIT_TEMPLATE = r"""#!/bin/busybox sh
/bin/busybox mkdir -p /proc /sys /dev /newroot
/bin/busybox mount -t proc proc /proc
/bin/busybox mount -t sysfs sys /sys
/bin/busybox mount -t devtmpfs dev /dev
/bin/busybox --install -s /bin
echo "GUPPY-INIT kernel $(uname -r)"
for m in $(cat /modules.order); do
    insmod /modules/$m.ko || echo "GUPPY-FAIL insmod $m"
done
ip link add dev vcan0 type vcan || echo "GUPPY-FAIL ip link add vcan0"
ip link set vcan0 up || echo "GUPPY-FAIL ip link set vcan0 up"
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
    /bin/sh @RESULTS@/guest_scenario.sh > /newroot@RESULTS@/guest.log 2>&1
echo "GUPPY-GUEST-EXIT $?"
sync
umount /newroot@RESULTS@
reboot -f
"""


def build_initramfs(kdir: Path, results: Path, out: Path) -> None:
    cpio = Cpio()
    for d in ["bin", "dev", "proc", "sys", "newroot", "modules"]:
        cpio.directory(d)
    cpio.char_device("dev/console", 5, 1)
    cpio.file("bin/busybox", Path("/bin/busybox").read_bytes(), 0o100755)
    order = (kdir / "modules.order").read_text().split()
    for key in order:
        cpio.file(f"modules/{key}.ko", (kdir / "modules" / f"{key}.ko").read_bytes())
    cpio.file("modules.order", ("\n".join(order) + "\n").encode())
    cpio.file("init", INIT_TEMPLATE.replace("@RESULTS@", str(results)).encode(), 0o100755)
    out.write_bytes(cpio.bytes())


# ---------------------------------------------------------------------------------------------
# QEMU


def kvm_really_works() -> bool:
    """/dev/kvm exists on these machines but is a paravirtual KVM on which a guest hangs at
    boot; use it only where a real KVM module is loaded."""
    loaded = Path("/sys/module/kvm_intel").exists() or Path("/sys/module/kvm_amd").exists()
    return loaded and os.access("/dev/kvm", os.R_OK | os.W_OK)


def qemu_command(qemu: str, kernel: Path, initrd: Path, results: Path, accel: str) -> list[str]:
    return [
        qemu,
        "-machine", "q35",
        "-accel", accel,
        "-cpu", "max" if accel == "tcg" else "host",
        "-smp", "2",
        "-m", "768",
        "-display", "none",
        "-monitor", "none",
        "-serial", "stdio",
        "-nic", "none",
        "-no-reboot",
        "-kernel", str(kernel),
        "-initrd", str(initrd),
        "-append", "console=ttyS0 panic=-1 loglevel=4 rdinit=/init",
        "-fsdev", "local,id=hostroot,path=/,security_model=none,readonly=on,multidevs=remap",
        "-device", "virtio-9p-pci,fsdev=hostroot,mount_tag=hostroot",
        "-fsdev", f"local,id=results,path={results},security_model=none,multidevs=remap",
        "-device", "virtio-9p-pci,fsdev=results,mount_tag=results",
    ]  # fmt: skip


def run_vm(cmd: list[str], console: Path, boot_watchdog_s: float | None, timeout_s: float) -> tuple[int | None, bool]:
    """Runs QEMU to the end. Returns (exit code or None on timeout, whether init started)."""
    with console.open("wb") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        started = time.monotonic()
        init_seen = False
        while proc.poll() is None:
            time.sleep(0.2)
            elapsed = time.monotonic() - started
            if not init_seen:
                init_seen = b"GUPPY-INIT" in console.read_bytes()
            if boot_watchdog_s is not None and not init_seen and elapsed > boot_watchdog_s:
                proc.kill()
                proc.wait()
                return None, False
            if elapsed > timeout_s:
                proc.kill()
                proc.wait()
                return None, init_seen
        init_seen = init_seen or b"GUPPY-INIT" in console.read_bytes()
        return proc.returncode, init_seen


# ---------------------------------------------------------------------------------------------
# Analysis


def f32_hex(value: float) -> str:
    if value != value:  # NaN is sent as 0
        value = 0.0
    return struct.pack("<f", value).hex().upper()


def parse_candump(path: Path) -> tuple[list[tuple[float, int, str]], list[str]]:
    frames = []
    other = []
    pattern = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]+)#([0-9A-Fa-f]*)$")
    for line in path.read_text(errors="replace").splitlines():
        m = pattern.match(line.strip())
        if m:
            frames.append((float(m.group(1)), int(m.group(3), 16), m.group(4).upper()))
        elif line.strip():
            other.append(line.strip())
    return frames, other


def parse_events(path: Path) -> dict[str, tuple[float, float]]:
    """name -> (time just before the action, time just after it)."""
    events = {}
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) >= 3:
            events.setdefault(parts[2], (float(parts[0]), float(parts[1])))
    return events


class Checks:
    def __init__(self) -> None:
        self.passed = 0
        self.failed = 0
        self.failed_timing_only = True

    def check(self, ok: bool, name: str, detail: str = "", timing: bool = False) -> bool:
        """`timing`: a check of the send rate, which an overloaded emulator can spoil."""
        if ok:
            self.passed += 1
            log(f"PASS {name}" + (f": {detail}" if detail else ""))
        else:
            self.failed += 1
            self.failed_timing_only &= timing
            log(f"FAIL {name}" + (f": {detail}" if detail else ""))
        return ok


def frames_between(frames, start: float, end: float):
    return [f for f in frames if start <= f[0] < end]


def check_payloads(checks: Checks, frames, start: float, end: float, expected: list[float], name: str) -> None:
    window = frames_between(frames, start, end)
    want = {mid: f32_hex(v) for mid, v in zip(MOTOR_IDS, expected)}
    bad = [(t, hex(i), d) for t, i, d in window if d != want[i]]
    ids = {i for _, i, _ in window}
    checks.check(
        bool(window) and not bad and ids == set(MOTOR_IDS),
        name,
        f"{len(window)} frames in {end - start:.2f} s, {len(bad)} wrong" + (f", first wrong {bad[0]}" if bad else ""),
    )


def analyse(results: Path, tx_hz: float, checks: Checks) -> dict:
    events = parse_events(results / "events.log")
    all_frames, other_lines = parse_candump(results / "candump.log")
    throttle = [f for f in all_frames if f[1] in MOTOR_IDS]
    measured: dict = {}
    for needed in ["candump-ready", "guppy-started", "throttles-a", "throttles-b", "estop-engaged",
                   "estop-released", "link-down", "link-up", "heartbeat-paused",
                   "heartbeat-resumed", "sigterm", "guppy-exited"]:  # fmt: skip
        if needed not in events:
            checks.check(False, f"scenario reached {needed}")
            return measured
    checks.check(not other_lines, "candump reported no drops or errors", "; ".join(other_lines[:3]))
    checks.check(
        all(len(d) == 8 for _, _, d in throttle),
        "every throttle frame has DLC 4",
        f"{len(throttle)} throttle frames",
    )
    # b(x): just before action x; e(x): just after it. A state is checked from e(x) + settle
    # until b(next action).
    def b(name: str) -> float:
        return events[name][0]

    def e(name: str) -> float:
        return events[name][1]

    zero = "00000000"
    # Zeros at start: the first ZERO_ROUNDS frames of every id are 0.0, before any command.
    firsts = {mid: [d for _, i, d in throttle if i == mid][:ZERO_ROUNDS] for mid in MOTOR_IDS}
    checks.check(
        all(len(v) == ZERO_ROUNDS and all(d == zero for d in v) for v in firsts.values()),
        "zeros at start",
        f"first {ZERO_ROUNDS} frames of each of {len(MOTOR_IDS)} ids",
    )
    before_a = frames_between(throttle, 0, b("throttles-a"))
    checks.check(
        len(before_a) >= 8 * ZERO_ROUNDS and all(d == zero for _, _, d in before_a),
        "zeros until the first command",
        f"{len(before_a)} frames",
    )
    check_payloads(checks, throttle, e("throttles-a") + SETTLE_S, b("throttles-b"), THROTTLES_A,
                   "payloads match command A (f32 LE per id)")  # fmt: skip
    check_payloads(checks, throttle, e("throttles-b") + SETTLE_S, b("estop-engaged"), THROTTLES_B,
                   "payloads match command B (NaN sent as 0)")  # fmt: skip
    check_payloads(checks, throttle, e("estop-engaged") + SETTLE_S, b("estop-released"), [0.0] * 8,
                   "e-stop engaged (cansend 01B#01) gives zeros")  # fmt: skip
    check_payloads(checks, throttle, e("estop-released") + SETTLE_S, b("link-down"), THROTTLES_B,
                   "output resumes after the e-stop is released")  # fmt: skip
    down = frames_between(throttle, e("link-down"), b("link-up"))
    checks.check(not down, "no frames while vcan0 is down", f"{len(down)} frames")
    after_up = frames_between(throttle, b("link-up"), b("heartbeat-paused"))
    first_after_up = after_up[0][0] - e("link-up") if after_up else None
    checks.check(
        first_after_up is not None and first_after_up < 0.25,
        "frames resume after vcan0 is up again",
        f"first frame {first_after_up:+.3f} s from the end of `ip link set vcan0 up`"
        if first_after_up is not None
        else "none",
    )
    check_payloads(checks, throttle, e("link-up") + SETTLE_S, b("heartbeat-paused"), THROTTLES_B,
                   "payloads correct after the link came back")  # fmt: skip
    # The stand-in board beats every 0.2 s; the last beat is at most 0.2 s before the pause.
    check_payloads(checks, throttle, e("heartbeat-paused") + 0.05, b("heartbeat-paused") + HEARTBEAT_TIMEOUT_S - 0.4,
                   THROTTLES_B, "output continues within the heartbeat timeout")  # fmt: skip
    check_payloads(checks, throttle, e("heartbeat-paused") + HEARTBEAT_TIMEOUT_S + SETTLE_S,
                   b("heartbeat-resumed"), [0.0] * 8, "heartbeat lost for longer than the timeout gives zeros")  # fmt: skip
    check_payloads(checks, throttle, e("heartbeat-resumed") + 0.1 + SETTLE_S, b("sigterm"), THROTTLES_B,
                   "output resumes with the heartbeat")  # fmt: skip
    nonzero_after = [f for f in frames_between(throttle, e("sigterm"), float("inf")) if f[2] != zero]
    lasts = {mid: [d for _, i, d in throttle if i == mid][-ZERO_ROUNDS:] for mid in MOTOR_IDS}
    last_t = throttle[-1][0] if throttle else 0.0
    checks.check(
        not nonzero_after
        and last_t >= b("sigterm")
        and all(len(v) == ZERO_ROUNDS and all(d == zero for d in v) for v in lasts.values()),
        "zeros at shutdown (SIGTERM)",
        f"last {ZERO_ROUNDS} frames of each id zero, {len(nonzero_after)} non-zero after SIGTERM, "
        f"last frame {last_t - b('sigterm'):+.3f} s from the signal",
    )

    # Command -> CAN frame latency (reported, not asserted): from just before each line is
    # written into guppy's stdin (the scenario's `date` ahead of it; the one after it ends tens
    # of ms late under emulation, so this is an upper bound) to the first frame of id 0x411
    # carrying the new value, by candump's receive timestamps on the same guest clock.
    latencies = {}
    for name, values in (("throttles-a", THROTTLES_A), ("throttles-b", THROTTLES_B)):
        want = f32_hex(values[0])
        first = next((t for t, i, d in throttle if i == MOTOR_IDS[0] and d == want and t >= b(name)), None)
        latencies[name] = 1000 * (first - b(name)) if first is not None else float("nan")
    measured["command_to_frame_ms"] = latencies

    # Send rate. Under TCG on a shared 2-core machine the whole guest now and then stops for tens
    # to hundreds of ms (the host did not run it). The sender catches up to 4 missed periods and
    # drops older slots (see guppy_can's Schedule), so gaps longer than STALL_PERIODS periods are
    # counted as stalls: the rate is judged over the time the guest was running, and the stall
    # time is reported. Measured over the two long stretches with the link up.
    period = 1.0 / tx_hz
    stall_limit = STALL_PERIODS * period
    stretches = [(e("throttles-a"), b("link-down")), (e("link-up") + 0.3, b("sigterm"))]
    window_rates = []
    raw_counts = []
    total_frames = 0
    total_time = 0.0
    total_stalled = 0.0
    gaps: list[float] = []

    def stalled_in(ts: list[float], lo: float, hi: float) -> float:
        inside = [lo] + [t for t in ts if lo <= t < hi] + [hi]
        return sum(max(0.0, (q - p) - period) for p, q in zip(inside, inside[1:]) if q - p > stall_limit)

    for lo, hi in stretches:
        per_id = {mid: [f[0] for f in throttle if f[1] == mid and lo <= f[0] < hi] for mid in MOTOR_IDS}
        for ts in per_id.values():
            total_frames += len(ts)
            gaps += [q - p for p, q in zip(ts, ts[1:])]
        total_time += hi - lo
        total_stalled += statistics_mean([stalled_in(ts, lo, hi) for ts in per_id.values()])
        t = lo
        while t + 1.0 <= hi:
            for ts in per_id.values():
                n = sum(1 for x in ts if t <= x < t + 1.0)
                raw_counts.append(n)
                running = 1.0 - stalled_in(ts, t, t + 1.0)
                window_rates.append(n / running if running > 0.5 else float("nan"))
            t += 1.0
    judged = [r for r in window_rates if r == r]
    checks.check(
        bool(judged) and all(abs(r - tx_hz) <= 0.1 * tx_hz for r in judged),
        f"send rate {tx_hz:g} Hz per id over 1 s windows while the guest runs (within 10 %)",
        f"{len(raw_counts) // len(MOTOR_IDS)} windows x {len(MOTOR_IDS)} ids: frames per window "
        f"{min(raw_counts) if raw_counts else 0}..{max(raw_counts) if raw_counts else 0}, running-time rate "
        f"{min(judged) if judged else 0:.1f}..{max(judged) if judged else 0:.1f} Hz",
        timing=True,
    )
    raw_hz = total_frames / len(MOTOR_IDS) / total_time if total_time else 0.0
    running_hz = total_frames / len(MOTOR_IDS) / (total_time - total_stalled) if total_time else 0.0
    checks.check(
        abs(running_hz - tx_hz) <= 0.03 * tx_hz and total_stalled <= 0.2 * total_time,
        f"average rate {tx_hz:g} Hz per id (within 3 %)",
        f"{running_hz:.2f} Hz over {total_time - total_stalled:.2f} s of running time "
        f"({raw_hz:.2f} Hz over all {total_time:.2f} s; guest stalled {1000 * total_stalled:.0f} ms)",
        timing=True,
    )
    gaps.sort()
    fps = total_frames / total_time if total_time else 0.0
    measured.update(
        frames_per_s=fps,
        frames_per_s_running=running_hz * len(MOTOR_IDS),
        per_id_hz=raw_hz,
        per_id_hz_running=running_hz,
        window_s=total_time,
        stalled_s=total_stalled,
        bus_load_percent=100.0 * fps * BITS_PER_FRAME / BITRATE,
        gap_min_ms=1000 * gaps[0] if gaps else float("nan"),
        gap_median_ms=1000 * gaps[len(gaps) // 2] if gaps else float("nan"),
        gap_p99_ms=1000 * gaps[int(len(gaps) * 0.99)] if gaps else float("nan"),
        gap_max_ms=1000 * gaps[-1] if gaps else float("nan"),
    )

    # The process's own report.
    rc = (results / "guppy.rc").read_text().strip()
    err = (results / "guppy.err").read_text(errors="replace")
    checks.check(rc == "0", "guppy t200 exits 0 after SIGTERM", f"exit status {rc}")
    summary = re.search(r"t200 summary: (.*)", err)
    fields = dict(kv.split("=", 1) for kv in summary.group(1).split()) if summary else {}
    send_errors = fields.get("send_errors", "")
    nd = re.search(r"network-down=(\d+)", send_errors)
    checks.check(
        fields.get("stop") == "signal" and nd is not None and int(nd.group(1)) > 0,
        "link down counted as network-down send errors",
        f"stop={fields.get('stop')} send_errors={send_errors}",
    )
    checks.check(
        fields.get("estop_engagements") == "1" and fields.get("heartbeat_losses") == "1",
        "e-stop and heartbeat loss counted once each",
        f"estop_engagements={fields.get('estop_engagements')} heartbeat_losses={fields.get('heartbeat_losses')}",
    )
    checks.check(
        int(fields.get("nan_clamped", "0")) > 0,
        "NaN throttles counted",
        f"nan_clamped={fields.get('nan_clamped')}",
    )
    measured["guppy_rate_hz"] = float(fields.get("rate_hz", "nan"))
    measured["guppy_bus_load_percent"] = float(fields.get("bus_load_percent", "nan"))

    missing_rc = (results / "missing.rc").read_text().strip()
    missing_err = (results / "missing.err").read_text(errors="replace")
    checks.check(
        missing_rc == "1" and "`vcan9`" in missing_err and "not found" in missing_err,
        "a missing interface is a start-up error naming it",
        f"exit {missing_rc}: {missing_err.strip()}",
    )
    bad_rc = (results / "badinput.rc").read_text().strip()
    checks.check(bad_rc == "2", "bad stdin input exits 2", f"exit {bad_rc}")
    return measured


# ---------------------------------------------------------------------------------------------
# The node: odometry over DDS (the guest's loopback) -> CAN frame on vcan0


def node_tx_hz() -> float:
    """can_tx_hz of the params the node runs with: the grid of its CAN rounds."""
    m = re.search(r"^\s*can_tx_hz:\s*([0-9.eE+-]+)", NODE_PARAMS.read_text(), re.MULTILINE)
    return float(m.group(1)) if m else float("nan")


def parse_flips(path: Path) -> list[tuple[float, float]]:
    """The probe's odometry flips: (CLOCK_REALTIME s just before publishing, sign of motor 0's
    force after it)."""
    flips = []
    for line in path.read_text().splitlines():
        parts = line.split()
        if len(parts) == 2:
            flips.append((float(parts[0]), float(parts[1])))
    return flips


def pair_flips(flips, motor0) -> tuple[list[float], int]:
    """For each flip, the seconds from its publication to candump's timestamp of the first frame
    of motor 0 whose throttle has the flip's new sign, looked for until the next flip (at most
    1 s); and the frames in between that still had the old sign (or zero)."""
    times = [t for t, _ in motor0]
    latencies = []
    stale = 0
    for k, (t, sign) in enumerate(flips):
        end = min(flips[k + 1][0] if k + 1 < len(flips) else float("inf"), t + 1.0)
        j = bisect.bisect_left(times, t)
        while j < len(motor0) and motor0[j][0] < end:
            if motor0[j][1] * sign > 0:
                latencies.append(motor0[j][0] - t)
                break
            stale += 1
            j += 1
    return latencies, stale


def percentile(values: list[float], q: float) -> float:
    """Nearest rank of sorted `values`."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    return ordered[max(0, min(len(ordered) - 1, math.ceil(q * len(ordered)) - 1))]


def analyse_node(results: Path, samples: int, checks: Checks) -> dict:
    """The node run: it exits 0, its frames arrive on every motor id, and every odometry flip has
    a frame of motor 0 with the new sign after it (counts only; the times are reported)."""
    rc_path = results / "node.rc"
    rc = rc_path.read_text().strip() if rc_path.exists() else "missing"
    err = (results / "node.err").read_text(errors="replace") if (results / "node.err").exists() else ""
    last_err = err.strip().splitlines()[-1] if err.strip() else ""
    checks.check(rc == "0", "guppy bench latency (CAN on vcan0, DDS on the guest's loopback) exits 0",
                 f"exit status {rc}" + ("" if rc == "0" else f": {last_err}"))  # fmt: skip
    dump = results / "candump-node.log"
    flips_path = results / "flips.log"
    if not dump.exists() or not flips_path.exists():
        checks.check(False, "the node run wrote candump-node.log and flips.log")
        return {}
    frames, other = parse_candump(dump)
    throttle = [f for f in frames if f[1] in MOTOR_IDS]
    ids = {i for _, i, _ in throttle}
    checks.check(
        ids == set(MOTOR_IDS) and not other,
        "the node's CAN frames arrive on every motor id, candump reported nothing else",
        f"{len(throttle)} throttle frames on {len(ids)} ids" + (f"; {other[0]}" if other else ""),
    )
    flips = parse_flips(flips_path)
    motor0 = [(t, struct.unpack("<f", bytes.fromhex(d))[0]) for t, i, d in throttle if i == MOTOR_IDS[0]]
    latencies, stale = pair_flips(flips, motor0)
    checks.check(
        len(flips) == samples and len(latencies) == len(flips),
        "every odometry flip is followed by a frame of id 0x411 with the new sign",
        f"{len(latencies)} of {len(flips)} flips paired ({samples} asked for)",
    )
    # The rounds while the probe flipped: the grid's rate, and no two closer than half a period.
    period = 1.0 / node_tx_hz()
    during = [t for t, _ in motor0 if flips and flips[0][0] <= t < flips[-1][0] + 0.1]
    gaps = [q - p for p, q in zip(during, during[1:])]
    out = (results / "node.out").read_text(errors="replace") if (results / "node.out").exists() else ""
    probe_line = next((ln for ln in out.splitlines() if ln.startswith("odometry -> m_0")), "")
    return {
        "latencies_ms": [1000 * x for x in latencies],
        "flips": len(flips),
        "stale": stale,
        "tx_hz": 1.0 / period,
        "rounds_hz": (len(during) - 1) / (during[-1] - during[0]) if len(during) > 1 else float("nan"),
        "gap_min_ms": 1000 * min(gaps) if gaps else float("nan"),
        "gap_median_ms": 1000 * percentile(gaps, 0.5),
        "gaps_under_half": sum(1 for g in gaps if g < period / 2),
        # Clearly under (by a tenth; a round at the earliest moment lands within tens of us of
        # half a period), and of those, the ones right after a round sent late (the tick read
        # its clock long before the frame left, e.g. the emulated CPU was descheduled).
        "gaps_clearly_under": sum(1 for g in gaps if g < 0.45 * period),
        "clearly_under_after_late": sum(1 for p, g in zip(gaps, gaps[1:]) if g < 0.45 * period and p > period),
        "gaps": len(gaps),
        "probe_line": " ".join(probe_line.split()),
    }


def log_node(m: dict) -> None:
    lat = m["latencies_ms"]
    log(
        f"odometry -> first CAN frame of id 0x411 with the new sign (node on vcan0, default CAN "
        f"schedule {m['tx_hz']:g} Hz; from just before the probe publishes to candump's timestamp; "
        f"reported, not asserted): {len(lat)} of {m['flips']} flips, median {percentile(lat, 0.5):.2f} ms, "
        f"p90 {percentile(lat, 0.9):.2f} ms, p99 {percentile(lat, 0.99):.2f} ms, max {max(lat, default=float('nan')):.2f} ms, "
        f"min {min(lat, default=float('nan')):.2f} ms; {m['stale']} frames of the old sign in between"
    )
    log(
        f"the node's rounds on id 0x411 while the probe flipped: {m['rounds_hz']:.2f} per s, spacing median "
        f"{m['gap_median_ms']:.2f} ms, min {m['gap_min_ms']:.2f} ms; {m['gaps_under_half']} of {m['gaps']} "
        f"gaps under half a period ({500 / m['tx_hz']:.1f} ms), {m['gaps_clearly_under']} under "
        f"{450 / m['tx_hz']:.1f} ms, {m['clearly_under_after_late']} of those right after a gap longer than a period"
    )
    log(f"the probe's own DDS figures in the VM (us; samples timeouts median p90 p99 max first_p50 stale): "
        f"{m['probe_line']}")  # fmt: skip


# ---------------------------------------------------------------------------------------------
# The kernel's queue full: netem in front of vcan0 (issue 24)


def summary_fields(path: Path) -> dict[str, str]:
    """The `t200 summary: key=value ...` line of a guppy t200 stderr file, as a dict."""
    err = path.read_text(errors="replace") if path.exists() else ""
    summary = re.search(r"t200 summary: (.*)", err)
    return dict(kv.split("=", 1) for kv in summary.group(1).split() if "=" in kv) if summary else {}


def analyse_queue(results: Path, checks: Checks) -> dict:
    """The full-queue phase. Draining (netem holds QUEUE_FRAMES frames and sends one per 2 ms):
    the kernel refuses with ENOBUFS, every motor gets its share of what gets through (the same
    queue on the in-memory bus gave m4..m7 none before the fix), the failures are counted per motor, and the
    shutdown zeros are confirmed on every motor. Stuck (netem holds every frame for 60 s, a bus
    on which nothing leaves): the shutdown ends within its bound with no motor confirmed."""
    skipped = results / "queue.skipped"
    if skipped.exists():
        reason = skipped.read_text().strip()
        log(f"SKIPPED the full-queue phase: {reason}")
        return {"skipped": reason}
    dump = results / "candump-queue.log"
    events_path = results / "events.log"
    events = parse_events(events_path) if events_path.exists() else {}
    if not dump.exists() or "queue-draining-done" not in events or "queue-stuck-done" not in events:
        checks.check(False, "the full-queue phase ran (candump-queue.log, its events)")
        return {}
    frames, other = parse_candump(dump)
    lo, hi = events["queue-draining-start"][1], events["queue-draining-done"][0]
    commanded = {mid: f32_hex(v) for mid, v in zip(MOTOR_IDS, THROTTLES_A)}
    per_id = {mid: sum(1 for t, i, d in frames if i == mid and d == commanded[mid] and lo <= t < hi) for mid in MOTOR_IDS}
    counts = list(per_id.values())
    draining = summary_fields(results / "queue-draining.err")
    nobufs = re.search(r"no-buffer-space=(\d+)", draining.get("send_errors", ""))
    checks.check(
        (results / "queue-draining.rc").read_text().strip() == "0" and nobufs is not None and int(nobufs.group(1)) > 0,
        f"a full queue (netem: {QUEUE_FRAMES} frames, {QUEUE_FRAMES_PER_S} frames/s) refuses with ENOBUFS, "
        "counted as no-buffer-space",
        f"send_errors={draining.get('send_errors')}",
    )
    checks.check(
        min(counts) > 0 and min(counts) >= 0.8 * max(counts) and not other,
        "every motor gets its share of a full queue (per id within 20 % of the most served)",
        f"frames of the commanded value per id m0..m7: {counts}" + (f"; candump: {other[0]}" if other else ""),
    )
    failed = [int(n) for n in draining.get("motor_frames_failed", "").split(",") if n.isdigit()]
    checks.check(
        len(failed) == len(MOTOR_IDS) and min(failed) > 0,
        "guppy counts the refused frames per motor",
        f"motor_frames_failed={draining.get('motor_frames_failed')} motor_frames_sent={draining.get('motor_frames_sent')} "
        f"late_frames_sent={draining.get('late_frames_sent')}",
    )
    last = {mid: next((d for t, i, d in reversed(frames) if i == mid and t < events["queue-draining-done"][1]), None) for mid in MOTOR_IDS}
    zero_s = float(draining.get("zero_s", "nan"))
    checks.check(
        draining.get("zero_confirmed") == f"{len(MOTOR_IDS)}/{len(MOTOR_IDS)}"
        and all(d == "00000000" for d in last.values())
        and zero_s < ZERO_BOUND_S + ZERO_BOUND_SLACK_S,
        "on a queue that drains, the shutdown zeros are confirmed on every motor (and reach candump last)",
        f"zero_confirmed={draining.get('zero_confirmed')} zero_s={draining.get('zero_s')}",
    )
    stuck = summary_fields(results / "queue-stuck.err")
    stuck_s = float(stuck.get("zero_s", "nan"))
    everyone = ",".join(f"m{i}" for i in range(len(MOTOR_IDS)))
    checks.check(
        (results / "queue-stuck.rc").read_text().strip() == "0"
        and stuck.get("zero_confirmed") == f"0/{len(MOTOR_IDS)}"
        and stuck.get("zero_unconfirmed") == everyone
        and ZERO_BOUND_S <= stuck_s < ZERO_BOUND_S + ZERO_BOUND_SLACK_S,
        f"on a queue that never drains, the shutdown ends within its bound ({1000 * ZERO_BOUND_S:.0f} ms) "
        "reporting every motor unconfirmed",
        f"zero_confirmed={stuck.get('zero_confirmed')} zero_unconfirmed={stuck.get('zero_unconfirmed')} zero_s={stuck.get('zero_s')}",
    )
    return {
        "per_id": counts,
        "frames_per_s": sum(counts) / (hi - lo) if hi > lo else float("nan"),
        "window_s": hi - lo,
        "failed": draining.get("motor_frames_failed"),
        "sent": draining.get("motor_frames_sent"),
        "late": draining.get("late_frames_sent"),
        "send_errors": draining.get("send_errors"),
        "zero_s": zero_s,
        "stuck_zero_s": stuck_s,
        "stuck": f"{stuck.get('zero_confirmed')} confirmed, unconfirmed {stuck.get('zero_unconfirmed')}",
    }


def log_queue(m: dict) -> None:
    if "skipped" in m:
        return
    log(
        f"full queue (netem {QUEUE_FRAMES} frames, {QUEUE_RATE}): frames of the commanded value per id m0..m7 "
        f"{m['per_id']} ({m['frames_per_s']:.0f} frames/s over the {m['window_s']:.2f} s from start to exit); guppy: sent {m['sent']}, "
        f"failed {m['failed']}, {m['late']} late in their slot, send_errors {m['send_errors']}; shutdown zeros "
        f"confirmed on every motor in {1000 * m['zero_s']:.1f} ms; on a queue that never drains: {m['stuck']} "
        f"in {1000 * m['stuck_zero_s']:.1f} ms"
    )


def tx_hz_frames(tx_hz: float) -> float:
    return tx_hz * len(MOTOR_IDS)


def host_checks(guppy: str, checks: Checks) -> None:
    """What needs no CAN: the bus budget refusal happens before the interface is opened."""
    proc = subprocess.run([guppy, "t200", "--can", "vcan0", "--tx-hz", "1000"], capture_output=True,
                          text=True, stdin=subprocess.DEVNULL, check=False)  # fmt: skip
    checks.check(
        proc.returncode == 2 and "152.0 %" in proc.stderr,
        "bus budget above 90 % is refused with the numbers (exit 2)",
        proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else "",
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--guppy", help="the guppy binary to test (required unless --prepare)")
    parser.add_argument("--cache", help="kernel cache directory (default ~/.cache/guppy-can-kernel)")
    parser.add_argument("--work", help="where to put the run's files (default: a new temp dir)")
    parser.add_argument("--keep", action="store_true", help="keep the run's files")
    parser.add_argument("--tx-hz", type=float, default=100.0)
    parser.add_argument("--odom-samples", type=int, default=100,
                        help="odometry flips of the node's latency probe in the VM")  # fmt: skip
    parser.add_argument("--prepare", action="store_true", help="only download and unpack the kernel (needs apt)")
    args = parser.parse_args()
    if args.prepare:
        kdir = prepare_kernel(cache_root(args.cache))
        log(f"kernel ready in {kdir}")
        return 0
    t_start = time.monotonic()
    if not args.guppy:
        parser.error("--guppy is required")
    guppy = str(Path(args.guppy).resolve())
    if not os.access(guppy, os.X_OK):
        log(f"FAIL: {guppy} is not an executable")
        return 1

    qemu = shutil.which("qemu-system-x86_64")
    if qemu is None:
        print("SKIPPED: kernel CAN test: qemu-system-x86_64 is not installed (apt-get install qemu-system-x86)")
        return 0
    version = subprocess.run([qemu, "--version"], capture_output=True, text=True, check=False)
    if version.returncode != 0:
        print(f"SKIPPED: kernel CAN test: QEMU cannot run: {version.stderr.strip() or version.returncode}")
        return 0
    for tool in ["candump", "cansend", "stdbuf"]:
        if shutil.which(tool) is None:
            log(f"FAIL: {tool} not found (apt-get install can-utils coreutils)")
            return 1
    if not Path("/bin/busybox").exists():
        log("FAIL: /bin/busybox not found (apt-get install busybox-static)")
        return 1

    host = Checks()
    host_checks(guppy, host)
    kdir = prepare_kernel(cache_root(args.cache))
    # The send-rate checks judge an emulated machine that shares its 2 host cores with whatever
    # else runs; when they alone fail, the VM run is repeated once (and says so).
    for attempt in (1, 2):
        checks = Checks()
        ok = vm_attempt(args, qemu, guppy, kdir, checks, t_start)
        if ok is None:
            return 0  # SKIPPED
        if checks.failed and checks.failed_timing_only and attempt == 1:
            log("only the send-rate checks failed (emulation jitter?): running the VM once more")
            continue
        break
    passed = host.passed + checks.passed
    failed = host.failed + checks.failed
    print(f"kernel-can: {passed} passed, {failed} failed", flush=True)
    return 1 if failed else 0


def vm_attempt(args, qemu: str, guppy: str, kdir: Path, checks: Checks, t_start: float) -> bool | None:
    """One VM run and its checks; None when QEMU could not start at all (SKIPPED printed)."""
    kversion = (kdir / "version").read_text().strip()
    work = Path(args.work) if args.work else Path(tempfile.mkdtemp(prefix="guppy-can-vm-"))
    work.mkdir(parents=True, exist_ok=True)
    results = work / "results"
    shutil.rmtree(results, ignore_errors=True)
    results.mkdir()
    shutil.copy2(HERE / "guest_scenario.sh", results / "guest_scenario.sh")
    (results / "params.env").write_text(
        f"GUPPY='{guppy}'\nTX_HZ='{args.tx_hz:g}'\nHB_TIMEOUT='{HEARTBEAT_TIMEOUT_S}'\n"
        f"THROTTLES_A='{THROTTLES_A_TEXT}'\nTHROTTLES_B='{THROTTLES_B_TEXT}'\n"
        f"PARAMS='{NODE_PARAMS}'\nODOM_SAMPLES='{args.odom_samples}'\n"
        f"TC='{shutil.which('tc') or ''}'\nQUEUE_FRAMES='{QUEUE_FRAMES}'\nQUEUE_RATE='{QUEUE_RATE}'\n"
    )
    initrd = work / "initramfs.cpio"
    build_initramfs(kdir, results, initrd)
    kernels = [kdir / "vmlinux"] if (kdir / "vmlinux").exists() else []
    kernels.append(kdir / "vmlinuz")

    accels = (["kvm"] if kvm_really_works() else []) + ["tcg"]
    console = work / "console.log"
    t_boot = time.monotonic()
    outcome = None
    for accel in accels:
        for kernel in kernels:
            cmd = qemu_command(qemu, kernel, initrd, results, accel)
            log(f"booting {kversion} ({kernel.name}) under QEMU {accel.upper()}")
            watchdog = 30.0 if (accel == "kvm" or kernel.name == "vmlinux") else None
            rc, init_seen = run_vm(cmd, console, watchdog, timeout_s=240.0)
            if init_seen:
                outcome = (accel, kernel, rc)
                break
            log(f"{kernel.name} under {accel} did not reach init (exit {rc}); trying the next way")
        if outcome:
            break
    vm_s = time.monotonic() - t_boot
    console_text = console.read_text(errors="replace")
    if outcome is None:
        log("console tail:\n" + "\n".join(console_text.splitlines()[-30:]))
        if not console_text.strip():
            print("SKIPPED: kernel CAN test: QEMU started but produced no output at all")
            return None
        checks.check(False, "the kernel boots to init")
        return False
    accel, kernel, rc = outcome
    for line in console_text.splitlines():
        if "GUPPY-FAIL" in line or "Kernel panic" in line:
            log(f"console: {line.strip()}")
    checks.check("GUPPY-GUEST-EXIT" in console_text, "the guest scenario ran to its end", f"QEMU exit {rc}")
    if (results / "events.log").exists() and (results / "candump.log").exists():
        measured = analyse(results, args.tx_hz, checks)
        node_measured = analyse_node(results, args.odom_samples, checks)
        queue_measured = analyse_queue(results, checks)
    else:
        node_measured = {}
        queue_measured = {}
        checks.check(False, "the guest wrote its results")
        measured = {}
        log("guest log:\n" + (results / "guest.log").read_text(errors="replace")[-3000:]
            if (results / "guest.log").exists() else "no guest log")  # fmt: skip
        log("console tail:\n" + "\n".join(console_text.splitlines()[-30:]))

    total_s = time.monotonic() - t_start
    if measured:
        log(
            f"measured in the VM ({kversion}, {accel.upper()}, {kernel.name}), tx-hz {args.tx_hz:g}, "
            f"{len(MOTOR_IDS)} ids: {measured['frames_per_s']:.1f} frames/s on vcan0 over "
            f"{measured['window_s']:.2f} s ({measured['per_id_hz']:.2f} Hz per id; "
            f"{measured['per_id_hz_running']:.2f} Hz per id over the time the guest ran, it stalled "
            f"{1000 * measured['stalled_s']:.0f} ms); bus load at {BITRATE} bit/s with worst-case stuffing "
            f"({BITS_PER_FRAME} bits/frame): {measured['bus_load_percent']:.1f} % measured, "
            f"{100.0 * tx_hz_frames(args.tx_hz) * BITS_PER_FRAME / BITRATE:.1f} % nominal; "
            f"frame spacing per id min {measured['gap_min_ms']:.2f} ms, median {measured['gap_median_ms']:.2f} ms, p99 {measured['gap_p99_ms']:.2f} ms, "
            f"max {measured['gap_max_ms']:.2f} ms; guppy counted {measured['guppy_rate_hz']:.2f} rounds/s, "
            f"budget {measured['guppy_bus_load_percent']:.1f} %"
        )
    if measured.get("command_to_frame_ms"):
        log(
            "command -> first CAN frame of id 0x411 with the new value (at most; from before the "
            "stdin line is written to candump's timestamp; reported, not asserted): "
            + ", ".join(f"{k} {v:.2f} ms" for k, v in measured["command_to_frame_ms"].items())
        )
    if node_measured:
        log_node(node_measured)
    if queue_measured:
        log_queue(queue_measured)
    log(f"VM run {vm_s:.1f} s, whole test {total_s:.1f} s; files in {work}")
    if checks.failed:
        log("guest log tail:\n" + (results / "guest.log").read_text(errors="replace")[-2000:]
            if (results / "guest.log").exists() else "")  # fmt: skip
        log("guppy stderr tail:\n" + (results / "guppy.err").read_text(errors="replace")[-2000:]
            if (results / "guppy.err").exists() else "")  # fmt: skip
        log("guppy node (latency probe) stderr tail:\n"
            + (results / "node.err").read_text(errors="replace")[-2000:]
            if (results / "node.err").exists() else "")  # fmt: skip
    elif not args.keep and not args.work:
        shutil.rmtree(work, ignore_errors=True)
    return not checks.failed


if __name__ == "__main__":
    sys.exit(main())
