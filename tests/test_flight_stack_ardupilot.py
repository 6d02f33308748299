"""FlightStack's ArduPilot bridge against ArduPilot's JSON backend as its documentation
(libraries/SITL/SIM_JSON, examples/JSON) lays it out, with this test playing ArduPilot
SITL: binary servo packets to UDP 9002, one JSON state per answer, lockstep. No ArduPilot
binary can be had here."""

import json
import math
import socket
import struct
import threading

import pytest

from conftest import packaged
from fmi_helpers import Fmu, expect_error, in_initialization

ARDUPILOT = 3
STEP = 1e-3
OMEGA_MAX = 1000.0
MAGIC_16, MAGIC_32 = 18458, 29569


def servo_packet(frame_count, pwm, frame_rate=1000, magic=MAGIC_16):
    channels = 16 if magic == MAGIC_16 else 32
    pwm = list(pwm) + [0] * (channels - len(pwm))
    return struct.pack(f"<HHI{channels}H", magic, frame_rate, frame_count, *pwm)


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FakeArduPilot(threading.Thread):
    """ArduPilot's side: sends servo packet n, waits for the JSON answer, n + 1, …;
    `counts` may replay or rewind frame counts."""

    def __init__(self, port, frames, pwm, counts=None, magic=MAGIC_16):
        super().__init__(daemon=True)
        self.port, self.frames, self.pwm = port, frames, pwm
        self.counts = counts or list(range(frames))
        self.magic = magic
        self.answers = []
        self.error = None
        self.stop = threading.Event()

    def seen(self, n, deadline=60.0):
        """Waits until this side has read `n` answers (or the deadline passes)."""
        import time
        end = time.monotonic() + deadline
        while time.monotonic() < end and self.error is None and len(self.answers) < n:
            time.sleep(0.01)

    def run(self):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.5)
        try:
            for n, count in enumerate(self.counts):
                s.sendto(servo_packet(count, self.pwm(n), magic=self.magic), ("127.0.0.1", self.port))
                while not self.stop.is_set():
                    try:
                        data, _ = s.recvfrom(65536)
                        break
                    except socket.timeout:
                        # ArduPilot re-sends the last servo packet after silence: needed
                        # before the bridge has bound its port. After its first answer the
                        # fake does not, so that a slow machine cannot add answers (the
                        # re-send is its own test, the count repeated on purpose).
                        if not self.answers:
                            s.sendto(servo_packet(count, self.pwm(n), magic=self.magic), ("127.0.0.1", self.port))
                else:
                    return
                self.answers.append(data.decode())
        except Exception as e:
            self.error = e
        finally:
            s.close()


@pytest.fixture(scope="module")
def fmu():
    f = Fmu(packaged("FlightStack"))
    yield f
    f.close()


STATE = {
    "x": 3.0, "y": -2.0, "z": 5.0,
    "vx": 1.0, "vy": 0.5, "vz": -0.25,
    "p": 0.1, "q": -0.2, "r": 0.3,
    "specific_force_x": 0.5, "specific_force_y": -0.4, "specific_force_z": 9.7,
    "q_w": math.cos(0.15), "q_x": 0.0, "q_y": 0.0, "q_z": math.sin(0.15),
}


def start(fmu, port, **extra):
    s, log = in_initialization(fmu)
    fmu.set(s, {"stack": ARDUPILOT, "address": f"udp:127.0.0.1:{port}", "timeout": 10.0,
                "omega_max": OMEGA_MAX, **STATE, **extra})
    s.exitInitializationMode()
    return s, log


def pwm(n):
    return [1100 + n, 1200, 1300, 1400]


def test_servo_packets_in_json_state_out_lockstep(fmu):
    port = free_udp_port()
    ap = FakeArduPilot(port, 50, pwm)
    ap.start()
    s, log = start(fmu, port)
    outs = []
    try:
        for k in range(50):
            s.doStep(k * STEP, STEP)
            outs.append(s.getReal([fmu.vr[f"motor[{i}]"] for i in range(1, 5)]
                                  + [fmu.vr[f"omega_cmd[{i}]"] for i in range(1, 5)]))
        ap.seen(49)
    finally:
        ap.stop.set()
        # The last servo packet's answer comes with the next step; free the fake.
        ap.join(5)
        s.terminate()
        s.freeInstance()
    assert ap.error is None, ap.error
    # Answers to servo packets 0..48 (the 49th is answered by a step not taken).
    assert len(ap.answers) == 49
    for n, text in enumerate(ap.answers):
        # One compact JSON object between newlines, as ArduPilot's parser takes it.
        assert text.startswith("\n") and text.endswith("\n") and "\n" not in text.strip()
        state = json.loads(text)
        # The answer to packet n is the state at the start of step n + 1.
        assert state["timestamp"] == pytest.approx((n + 1) * STEP, abs=1e-12)
    state = json.loads(ap.answers[10])
    # NED and FRD: y and z of the plant's frames flipped.
    assert state["position"] == pytest.approx([3.0, 2.0, -5.0])
    assert state["velocity"] == pytest.approx([1.0, -0.5, 0.25])
    assert state["imu"]["gyro"] == pytest.approx([0.1, 0.2, -0.3])
    assert state["imu"]["accel_body"] == pytest.approx([0.5, 0.4, -9.7])
    w, x, y, z = state["quaternion"]
    assert (w, x, y, z) == pytest.approx((math.cos(0.15), 0.0, 0.0, -math.sin(0.15)))
    # Round trip: the NED yaw is the plant's yaw (0.3 rad, counter-clockwise) negated.
    assert math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) == pytest.approx(-0.3)
    # The motor map and order (FRAME_TYPE 18, BetaFlightX reversed): servo 1..4 are rear
    # right, front right, rear left, front left = the plant's rotors 1, 4, 3, 2; the
    # output after step k is what servo packet k commands.
    for k, o in enumerate(outs):
        motor, omega = o[:4], o[4:]
        p = pwm(k)
        u = [(v - 1000) / 1000 for v in p]
        assert motor == pytest.approx([u[0], u[3], u[2], u[1]]), k
        assert omega == pytest.approx([OMEGA_MAX * u[0], OMEGA_MAX * u[3], OMEGA_MAX * u[2], OMEGA_MAX * u[1]])


def test_thirty_two_channel_packets(fmu):
    port = free_udp_port()
    ap = FakeArduPilot(port, 3, pwm, magic=MAGIC_32)
    ap.start()
    s, log = start(fmu, port)
    try:
        for k in range(3):
            s.doStep(k * STEP, STEP)
        motor1 = s.getReal([fmu.vr["motor[1]"]])[0]
    finally:
        ap.stop.set()
        ap.join(5)
        s.terminate()
        s.freeInstance()
    assert motor1 == pytest.approx(0.102)


def test_a_restarted_ardupilot_is_named(fmu):
    port = free_udp_port()
    ap = FakeArduPilot(port, 4, pwm, counts=[0, 1, 2, 0])
    ap.start()
    s, log = start(fmu, port)
    try:
        for k in range(3):
            s.doStep(k * STEP, STEP)
        expect_error(lambda: s.doStep(3 * STEP, STEP), log, "ArduPilot restarted: its frame count went from 2 back to 0")
    finally:
        ap.stop.set()
        ap.join(5)
        s.freeInstance()


def test_a_resent_servo_packet_is_answered_again(fmu):
    port = free_udp_port()
    # Packet 1 twice: as ArduPilot re-sends when an answer is lost.
    ap = FakeArduPilot(port, 4, pwm, counts=[0, 1, 1, 2])
    ap.start()
    s, log = start(fmu, port)
    try:
        for k in range(3):
            s.doStep(k * STEP, STEP)
        ap.seen(3)
    finally:
        ap.stop.set()
        ap.join(5)
        s.terminate()
        s.freeInstance()
    assert ap.error is None
    stamps = [json.loads(a)["timestamp"] for a in ap.answers]
    assert stamps[:3] == pytest.approx([STEP, 2 * STEP, 2 * STEP])


def test_ardupilot_that_never_sends_is_an_error_within_the_timeout(fmu):
    port = free_udp_port()
    s, log = start(fmu, port, timeout=0.3)
    try:
        expect_error(lambda: s.doStep(0.0, STEP), log, f"ArduPilot's servo packet on UDP 127.0.0.1:{port} did not come within the timeout (0.300 s)")
    finally:
        s.freeInstance()
