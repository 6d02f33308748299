"""Betaflight 4.6 SITL with quadfmu's lockstep patch (tools/betaflight.sh builds it).

The wire contract the Rust bridge relies on (all UDP on 127.0.0.1, little-endian, every port
plus QUADFMU_SITL_PORT_OFFSET): per simulation step send the RC packet (40 bytes: double t,
16 x u16 channels in us, AETR then AUX1..) to 9004, then the FDM packet (18 doubles) to 9003,
and read exactly one motor packet (4 x f32, order FR, RL, FL, RR, (PWM - 1000) / 1000) from
9002; a raw PWM packet goes to 9001 just before it. In lockstep the firmware's clock is the
FDM timestamp (plus the constant offset its initialisation took) so the outputs depend only
on the packets.

Fails when target/betaflight/betaflight_SITL (or its eeprom.bin) has not been built
(`make betaflight`; `make test` builds it first).
"""

import functools
import math
import os
import pathlib
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
BF_DIR = ROOT / "target" / "betaflight"
BINARY = BF_DIR / "betaflight_SITL"
EEPROM = BF_DIR / "eeprom.bin"

G = 9.80665
PACKET_TIMEOUT = 10.0  # s to wait for one motor packet
DT = 0.001  # s per step
STEPS = 3000

@pytest.fixture(autouse=True)
def built():
    """`make test` builds the SITL before the Python tests: a missing one is a failure."""
    if not (BINARY.exists() and EEPROM.exists()):
        pytest.fail(f"{BINARY} or {EEPROM} is missing: build them with `make betaflight` (tools/betaflight.sh)")


def free_offset():
    """A port offset (unique enough for `pytest -n auto`) whose SITL ports are all free now."""
    from conftest import sitl_port_offset

    return sitl_port_offset()


def fdm_packet(t, gyro=(0.0, 0.0, 0.0), accel=(0.0, 0.0, -G), quat=(1.0, 0.0, 0.0, 0.0),
               vel=(0.0, 0.0, 0.0), pos=(0.0, 0.0, 0.0), pressure=101325.0):
    return struct.pack("<18d", t, *gyro, *accel, *quat, *vel, *pos, pressure)


def rc_packet(t, channels):
    channels = list(channels) + [1500] * (16 - len(channels))
    return struct.pack("<d16H", t, *channels)


class Sitl:
    """One SITL process in its own temporary directory with a copy of eeprom.bin."""

    def __init__(self, lockstep=True):
        self.lockstep = lockstep
        self.closed = False
        self.offset = free_offset()
        self.dir = tempfile.mkdtemp(prefix="quadfmu-bf-sitl-")
        shutil.copyfile(EEPROM, os.path.join(self.dir, "eeprom.bin"))
        # our receiving sockets first, so no motor packet is lost
        self.motor = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.motor.bind(("127.0.0.1", 9002 + self.offset))
        self.raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.raw.bind(("127.0.0.1", 9001 + self.offset))
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        env = dict(os.environ, QUADFMU_SITL_PORT_OFFSET=str(self.offset))
        env.pop("QUADFMU_LOCKSTEP", None)
        if lockstep:
            env["QUADFMU_LOCKSTEP"] = "1"
        self.log = open(os.path.join(self.dir, "sitl.log"), "wb")
        self.proc = subprocess.Popen([str(BINARY)], cwd=self.dir, env=env, stdin=subprocess.DEVNULL,
                                     stdout=self.log, stderr=subprocess.STDOUT)
        try:
            self.wait_bound()
        except BaseException:
            self.close()
            raise

    def wait_bound(self, timeout=30.0):
        """Until the SITL has bound its FDM port (packets sent earlier would be lost)."""
        deadline = time.monotonic() + timeout
        port = 9003 + self.offset
        while time.monotonic() < deadline:
            self.check_alive()
            with open("/proc/net/udp") as f:
                if any(f":{port:04X} " in line.split()[1] + " " for line in f.readlines()[1:]):
                    return
            time.sleep(0.05)
        raise AssertionError(f"the SITL did not bind UDP {port} within {timeout} s\n{self.log_tail()}")

    def check_alive(self):
        if self.proc.poll() is not None:
            raise AssertionError(f"the SITL exited with code {self.proc.returncode}\n{self.log_tail()}")

    def log_tail(self):
        self.log.flush()
        try:
            with open(os.path.join(self.dir, "sitl.log"), "rb") as f:
                return f.read()[-3000:].decode(errors="replace")
        except OSError:
            return ""

    def send(self, rc, fdm):
        if rc is not None:
            self.out.sendto(rc, ("127.0.0.1", 9004 + self.offset))
        self.out.sendto(fdm, ("127.0.0.1", 9003 + self.offset))

    def recv_motor(self, timeout=PACKET_TIMEOUT, what="a motor packet"):
        self.motor.settimeout(timeout)
        try:
            data = self.motor.recv(1024)
        except socket.timeout:
            self.check_alive()
            raise AssertionError(f"no motor packet on UDP {9002 + self.offset} within {timeout} s "
                                 f"({what})\n{self.log_tail()}") from None
        assert len(data) == 16, f"motor packet of {len(data)} bytes, want 16"
        return data

    def drain(self, sock, wait=0.3):
        """The packets still queued on sock after waiting `wait` s for stragglers."""
        time.sleep(wait)
        sock.setblocking(False)
        out = []
        while True:
            try:
                out.append(sock.recv(1024))
            except BlockingIOError:
                break
        sock.setblocking(True)
        return out

    def close(self):
        if self.closed:
            return
        self.closed = True
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for s in (self.motor, self.raw, self.out):
            s.close()
        self.log.close()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def sitl_factory():
    started = []

    def start(**kwargs):
        s = Sitl(**kwargs)
        started.append(s)
        return s

    yield start
    for s in started:
        s.close()


def rc_at(t):
    """The scripted RC: disarmed until 1.5 s, armed at idle, 1300 us throttle from 2.0 s, disarmed at 2.5 s."""
    arm = 2000 if 1.5 <= t < 2.5 else 1000
    throttle = 1300 if 2.0 <= t < 2.5 else 1000
    return [1500, 1500, throttle, 1500, arm, 1000]


def excitation(t):
    """Body rates [rad/s] that make the PID loop work, from 1.6 s (after gyro calibration)."""
    if t < 1.6:
        return (0.0, 0.0, 0.0)
    return (0.3 * math.sin(2 * math.pi * 3 * t), 0.2 * math.sin(2 * math.pi * 5 * t + 1),
            0.1 * math.sin(2 * math.pi * 7 * t))


def fly(sitl, steps=STEPS, excite=False):
    """Runs the scripted sequence; returns (motor packets, raw packet count, wall seconds)."""
    packets = []
    raw = 0
    start = time.monotonic()
    for k in range(1, steps + 1):
        t = k * DT
        gyro = excitation(t) if excite else (0.0, 0.0, 0.0)
        sitl.send(rc_packet(t, rc_at(t)), fdm_packet(t, gyro=gyro))
        packets.append(sitl.recv_motor(what=f"step {k}, t = {t:.3f} s"))
        # the raw PWM packet is sent just before the motor packet: already queued
        raw += len(sitl.drain(sitl.raw, wait=0.0))
    wall = time.monotonic() - start
    extra = sitl.drain(sitl.motor)
    assert not extra, f"{len(extra)} motor packets more than the {steps} FDM packets"
    raw += len(sitl.drain(sitl.raw, wait=0.0))
    return packets, raw, wall


def motors(packet):
    return struct.unpack("<4f", packet)


@functools.lru_cache(maxsize=None)
def reference_run():
    s = Sitl(lockstep=True)
    try:
        packets, raw, wall = fly(s)
    finally:
        s.close()
    print(f"\nlockstep: {STEPS * DT:.1f} s simulated in {wall:.2f} s wall = {STEPS * DT / wall:.1f}x real time")
    return packets, raw


def window(packets, t0, t1):
    return [motors(p) for k, p in enumerate(packets, start=1) if t0 <= k * DT < t1]


def test_one_motor_packet_per_fdm_packet():
    packets, raw = reference_run()
    assert len(packets) == STEPS
    assert raw == STEPS, f"{raw} raw PWM packets for {STEPS} FDM packets"


def test_arm_throttle_disarm():
    packets, _ = reference_run()
    disarmed = window(packets, 0.0, 1.5)
    assert all(m == (0.0, 0.0, 0.0, 0.0) for m in disarmed), "outputs before arming are not all 0"
    idle = window(packets, 1.7, 2.0)
    assert all(0.03 <= v <= 0.08 for m in idle for v in m), f"armed idle outputs {idle[-1]} not in 0.03..0.08"
    thrust = window(packets, 2.3, 2.5)
    mean = sum(sum(m) for m in thrust) / (4 * len(thrust))
    assert 0.25 <= mean <= 0.35, f"throttle 1300 us gives mean output {mean:.3f}, want about 0.3"
    after = window(packets, 2.7, 3.0)
    assert all(m == (0.0, 0.0, 0.0, 0.0) for m in after), f"outputs after disarming {after[-1]}, want 0"
    print(f"\nidle {idle[-1]}, throttle 1300 us: mean {mean:.4f} {thrust[-1]}")


def test_stale_timestamps_are_answered_without_advancing(sitl_factory):
    s = sitl_factory(lockstep=True)
    for k in range(1, 201):
        t = k * DT
        s.send(rc_packet(t, rc_at(t)), fdm_packet(t))
        last = s.recv_motor(what=f"step {k}")
    for t in (0.2, 0.1, -1.0, float("nan")):  # the same time, older ones, garbage
        s.send(rc_packet(t, rc_at(t)), fdm_packet(t))
        assert s.recv_motor(what=f"the stale t = {t}") == last
    s.send(rc_packet(0.201, rc_at(0.201)), fdm_packet(0.201))
    s.recv_motor(what="the step after the stale ones")
    assert not s.drain(s.motor), "more than one motor packet per FDM packet"


@functools.lru_cache(maxsize=None)
def excited_run():
    s = Sitl(lockstep=True)
    try:
        return fly(s, excite=True)[0]
    finally:
        s.close()


def test_bit_reproducible_under_load():
    """Two runs at the same time (loading each other and a busy process) match a run alone,
    byte for byte, with body rates that keep the PID loop busy."""
    reference = excited_run()
    varying = {p for k, p in enumerate(reference, start=1) if 1.7 <= k * DT < 2.5}
    assert len(varying) > 100, "the excitation does not change the motor outputs: a vacuous check"
    results = [None, None]
    errors = []

    def run(i):
        s = None
        try:
            s = Sitl(lockstep=True)
            results[i] = fly(s, excite=True)[0]
        except BaseException as e:  # reported below
            errors.append(e)
        finally:
            if s is not None:
                s.close()

    # a busy process competes for the CPU with both SITLs and their drivers
    burner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    try:
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        burner.kill()
        burner.wait()
    if errors:
        raise errors[0]
    for i, packets in enumerate(results):
        diff = next((k for k, (a, b) in enumerate(zip(reference, packets)) if a != b), None)
        assert diff is None and len(packets) == len(reference), \
            f"run {i + 2} differs from the first at step {diff + 1 if diff is not None else len(packets)}"


def test_stock_mode_answers(sitl_factory):
    """Without QUADFMU_LOCKSTEP the stock (wall clock, threaded) SITL still answers FDM packets.

    Stock mode initialises on the wall clock and ignores the first packet after a pause, so
    packets are sent at about 1 kHz until 200 answers have come back. The stock SITL itself is
    racy: now and then (about one start in 50 under load) its motor output never starts, with
    the main loop running; so a start that gives no answers to 3000 packets is retried twice."""
    want, limit = 200, 3000
    tries = []
    for attempt in range(3):
        s = sitl_factory(lockstep=False)
        answered = 0
        t = 0.0
        for k in range(limit):
            t += DT
            s.send(rc_packet(t, [1500, 1500, 1000, 1500, 1000]), fdm_packet(t))
            time.sleep(DT)
            for p in s.drain(s.motor, wait=0.0):
                assert len(p) == 16, f"motor packet of {len(p)} bytes, want 16"
                assert struct.unpack("<4f", p) == (0.0, 0.0, 0.0, 0.0), "disarmed stock outputs are not 0"
                answered += 1
            if answered >= want:
                break
            s.check_alive()
        tries.append(f"{answered} answers to {k + 1} packets")
        s.close()
        if answered >= want:
            break
    assert answered >= want, f"the stock SITL did not answer FDM packets: {'; '.join(tries)}"
    print(f"\nstock mode: {'; then '.join(tries)}")
