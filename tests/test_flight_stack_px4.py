"""FlightStack's PX4 bridge against pymavlink (an independent MAVLink implementation)
playing PX4's side of simulator_mavlink as PX4's source documents it: PX4 connects over
TCP (or a serial port: HIL), sends HEARTBEAT, and answers each HIL_SENSOR with one
HIL_ACTUATOR_CONTROLS (lockstep). No PX4 binary can be had here: the wire format, the
lockstep sequence, the frames and the motor map are what is checked."""

import math
import os
import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import packaged
from fmi_helpers import Fmu, expect_error, in_initialization

PX4 = 2
STEP = 1e-3
OMEGA_MAX = 1000.0
# A moving, tilted vehicle: the plant's outputs (NWU inertial, FLU body).
PHI, THETA, PSI = 0.1, -0.2, 0.3
STATE = {
    "x": 3.0, "y": -2.0, "z": 5.0,
    "vx": 1.0, "vy": 0.5, "vz": -0.25,
    "p": 0.1, "q": -0.2, "r": 0.3,
    "specific_force_x": 0.5, "specific_force_y": -0.4, "specific_force_z": 9.7,
    "phi": PHI, "theta": THETA, "psi": PSI,
}


def quaternion(phi, theta, psi):
    """ZYX Euler angles as the plant's quaternion (w, x, y, z), body to inertial."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


Q = quaternion(PHI, THETA, PSI)
STATE.update({"q_w": Q[0], "q_x": Q[1], "q_y": Q[2], "q_z": Q[3]})


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class FakePx4(threading.Thread):
    """PX4's side: connects (retrying, as PX4 does), sends HEARTBEAT, then answers each
    HIL_SENSOR with HIL_ACTUATOR_CONTROLS carrying `controls(k)` and, before answering,
    checks that the bridge sent nothing more (it must wait for the answer)."""

    def __init__(self, connect, controls, answer_after=0, delay=0.0, stop_after=None):
        super().__init__(daemon=True)
        self.connect, self.controls = connect, controls
        self.answer_after, self.delay, self.stop_after = answer_after, delay, stop_after
        self.messages = []
        self.early = []
        self.error = None
        self.done = threading.Event()

    def seen(self, n, deadline=60.0):
        """Waits until this side has read `n` HIL_SENSOR messages (it reads behind the
        bridge when the bridge does not wait), or the deadline passes."""
        end = time.monotonic() + deadline
        while time.monotonic() < end and self.error is None:
            if sum(m.get_type() == "HIL_SENSOR" for m in list(self.messages)) >= n:
                return
            time.sleep(0.01)

    def run(self):
        try:
            self._run()
        except Exception as e:  # reported by the test
            self.error = e
        finally:
            self.done.set()

    def _run(self):
        link = self.connect()
        mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        link.send(mavlink2.MAVLink_heartbeat_message(
            mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_PX4, 0, 0, mavlink2.MAV_STATE_STANDBY, 3).pack(mav))
        # As PX4 does next: ask for HIL_STATE_QUATERNION (the bridge sends it every step).
        link.send(mavlink2.MAVLink_command_long_message(
            0, 0, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
            mavlink2.MAVLINK_MSG_ID_HIL_STATE_QUATERNION, 5000, 0, 0, 0, 0, 0).pack(mav))
        pending = []
        sensors = 0
        while not self.done.is_set():
            data = link.recv()
            if data is None:
                continue
            if not data:
                return
            for m in mav.parse_buffer(data) or []:
                self.messages.append(m)
                if m.get_type() != "HIL_SENSOR":
                    continue
                if pending:
                    # A second HIL_SENSOR before the first was answered (after the first answer).
                    self.early.append(m.time_usec)
                pending.append(m)
            while pending:
                m = pending.pop(0)
                k = sensors
                sensors += 1
                if self.stop_after is not None and k >= self.stop_after:
                    link.close()
                    return
                if k < self.answer_after:
                    continue
                if self.delay:
                    time.sleep(self.delay)
                    more = link.recv(wait=False)
                    for extra in mav.parse_buffer(more or b"") or []:
                        self.messages.append(extra)
                        if extra.get_type() == "HIL_SENSOR":
                            self.early.append(extra.time_usec)
                            pending.append(extra)
                armed = k >= 5
                mode = mavlink2.MAV_MODE_FLAG_SAFETY_ARMED | mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED if armed else 0
                msg = mavlink2.MAVLink_hil_actuator_controls_message(
                    m.time_usec, list(self.controls(k)) + [0.0] * 12, mode, 1)
                link.send(msg.pack(mav))


class TcpLink:
    def __init__(self, port, deadline=30.0):
        end = time.monotonic() + deadline
        while True:
            try:
                self.s = socket.create_connection(("127.0.0.1", port), timeout=1.0)
                break
            except OSError:
                if time.monotonic() > end:
                    raise
                time.sleep(0.01)
        self.s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.s.settimeout(0.2)

    def send(self, data):
        self.s.sendall(data)

    def recv(self, wait=True):
        self.s.settimeout(0.2 if wait else 0.0)
        try:
            return self.s.recv(65536)
        except (socket.timeout, BlockingIOError):
            return None

    def close(self):
        self.s.close()


@pytest.fixture(scope="module")
def fmu():
    f = Fmu(packaged("FlightStack"))
    yield f
    f.close()


def controls(k):
    return [0.1 + 0.001 * k, 0.2, 0.3, 0.4]


def start(fmu, address, **extra):
    s, log = in_initialization(fmu)
    fmu.set(s, {"stack": PX4, "address": address, "timeout": 10.0, "omega_max": OMEGA_MAX, **STATE, **extra})
    s.exitInitializationMode()
    return s, log


def read(fmu, s, names):
    return dict(zip(names, s.getReal([fmu.vr[n] for n in names])))


def test_the_wire_format_frames_and_lockstep_against_pymavlink(fmu):
    port = free_port()
    px4 = FakePx4(lambda: TcpLink(port), controls, delay=0.002)
    px4.start()
    s, log = start(fmu, f"tcp:127.0.0.1:{port}")
    outs = []
    try:
        # Until PX4's first answer reaches the bridge it does not wait (how many steps that
        # takes is up to the scheduler), then 200 steps of lockstep.
        first = None
        k = 0
        while first is None or k < first + 200:
            assert k < 20_000, "PX4's first answer never reached the bridge"
            s.doStep(k * STEP, STEP)
            outs.append(read(fmu, s, [f"omega_cmd[{i}]" for i in range(1, 5)]
                             + [f"motor[{i}]" for i in range(1, 5)]))
            outs[-1]["armed"] = s.getBoolean([fmu.vr["armed"]])[0]
            if first is None and outs[-1]["motor[4]"] > 0:
                first = k
            k += 1
        steps = k
        px4.seen(steps)
    finally:
        px4.done.set()
        px4.join(5)
        s.terminate()
        s.freeInstance()
    assert px4.error is None, px4.error
    kinds = [m.get_type() for m in px4.messages]
    sensors = [m for m in px4.messages if m.get_type() == "HIL_SENSOR"]
    gps = [m for m in px4.messages if m.get_type() == "HIL_GPS"]
    truth = [m for m in px4.messages if m.get_type() == "HIL_STATE_QUATERNION"]
    assert kinds[0] == "HEARTBEAT"
    assert len(sensors) == steps and len(truth) == steps
    # time_usec is the sample's time, one step apart.
    assert [m.time_usec for m in sensors] == [round(k * STEP * 1e6) for k in range(steps)]
    # GPS at 10 Hz from the first step.
    assert [m.time_usec for m in gps] == [100_000 * j for j in range((steps - 1) // 100 + 1)]

    m = sensors[10]
    # FRD body: y and z of the plant's FLU body flipped; specific force level reads -g.
    assert (m.xacc, m.yacc, m.zacc) == pytest.approx((0.5, 0.4, -9.7), abs=1e-5)
    assert (m.xgyro, m.ygyro, m.zgyro) == pytest.approx((0.1, 0.2, -0.3), abs=1e-6)
    assert m.fields_updated == 0x3F | 0x1C0 | 0x1A00
    # The field (20, 0, -45) uT north/west/up in the body frame, in gauss, FRD.
    import numpy as np
    w, x, y, z = Q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    b = R.T @ np.array([20.0, 0.0, -45.0]) / 100.0
    assert (m.xmag, m.ymag, m.zmag) == pytest.approx((b[0], -b[1], -b[2]), abs=1e-6)
    # ISA pressure 5 m above 101325 Pa, in hPa; the pressure altitude is the GPS altitude.
    assert m.abs_pressure == pytest.approx(101325 * (1 - 2.25577e-5 * 5) ** 5.25588 / 100, rel=1e-6)
    assert m.pressure_alt == pytest.approx(488.0 + 5.0, abs=1e-3)

    g = gps[1]
    # NED: north = x, east = -y, down = -z about the home point.
    assert g.lat == round((47.397742 + math.degrees(3.0 / 6378137.0)) * 1e7)
    assert g.lon == round((8.545594 + math.degrees(2.0 / (6378137.0 * math.cos(math.radians(47.397742))))) * 1e7)
    assert g.alt == round((488.0 + 5.0) * 1000)
    assert (g.vn, g.ve, g.vd) == (100, -50, 25)
    assert g.fix_type == 3 and g.vel == round(math.hypot(1.0, -0.5) * 100)
    assert g.cog == round((math.degrees(math.atan2(-0.5, 1.0)) % 360) * 100)

    t = truth[10]
    # The quaternion FRD to NED: (w, x, -y, -z) of the plant's.
    assert t.attitude_quaternion == pytest.approx([Q[0], Q[1], -Q[2], -Q[3]], abs=1e-6)
    # Round trip: the NED/FRD Euler angles of that quaternion are (phi, -theta, -psi).
    qw, qx, qy, qz = t.attitude_quaternion
    roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = math.asin(2 * (qw * qy - qz * qx))
    yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    assert (roll, pitch, yaw) == pytest.approx((PHI, -THETA, -PSI), abs=1e-6)
    assert (t.vx, t.vy, t.vz) == (100, -50, 25)

    # Lockstep: until PX4's first answer reaches it (step `first`) the bridge sends without
    # waiting, as PX4's simulators do; from then on it sends nothing until the next answer.
    assert all(t <= (first + 1) * 1000 for t in px4.early), f"HIL_SENSOR sent before the previous answer: {px4.early}"
    # The motor map and order: controls 0..3 are PX4's front right, rear left, front left,
    # rear right = the plant's rotors 4, 3, 2, 1; omega = omega_max * u. The output after
    # step k is PX4's answer to the HIL_SENSOR of step k.
    for k in range(first + 1, steps):
        c = controls(k)
        o = outs[k]
        assert [o["motor[4]"], o["motor[3]"], o["motor[2]"], o["motor[1]"]] == pytest.approx(c, abs=1e-6), k
        assert o["omega_cmd[4]"] == pytest.approx(OMEGA_MAX * c[0], abs=1e-3)
        assert o["omega_cmd[1]"] == pytest.approx(OMEGA_MAX * c[3], abs=1e-3)
    # Armed from PX4's mode flag (its answers from the fifth on).
    assert not outs[0]["armed"] and outs[-1]["armed"]


def test_px4_that_never_connects_is_an_error_within_the_timeout(fmu):
    port = free_port()
    s, log = start(fmu, f"tcp:127.0.0.1:{port}", timeout=0.3)
    try:
        expect_error(lambda: s.doStep(0.0, STEP), log, "PX4's connection to TCP 127.0.0.1")
        assert "did not come within the timeout (0.300 s)" in log.text()
    finally:
        s.freeInstance()


def test_px4_that_stops_answering_ends_the_run_with_why(fmu):
    port = free_port()
    px4 = FakePx4(lambda: TcpLink(port), controls, stop_after=50)
    px4.start()
    s, log = start(fmu, f"tcp:127.0.0.1:{port}", timeout=2.0)
    try:
        steps = 0
        with pytest.raises(Exception):
            for k in range(1_000_000):
                s.doStep(k * STEP, STEP)
                steps += 1
        # (before PX4's first answer the bridge runs ahead: how far is up to the scheduler)
        assert steps >= 50, steps
        assert "connection closed (PX4 stopped?)" in log.text() or "did not come within the timeout" in log.text(), log.text()
    finally:
        px4.done.set()
        px4.join(5)
        s.freeInstance()


class PtyLink:
    """The flight controller's end of a serial line: the master side of a pseudo-terminal."""

    def __init__(self, fd):
        self.fd = fd

    def send(self, data):
        os.write(self.fd, data)

    def recv(self, wait=True):
        import select
        ready, _, _ = select.select([self.fd], [], [], 0.2 if wait else 0.0)
        if not ready:
            return None
        try:
            return os.read(self.fd, 65536)
        except OSError:
            return b""

    def close(self):
        os.close(self.fd)


def test_hil_over_a_serial_port(fmu):
    """The same messages over a serial line (a pseudo-terminal standing in for a Pixhawk's
    USB port): serial:PATH:BAUD."""
    import tty
    master, slave = os.openpty()
    tty.setraw(slave)
    path = os.ttyname(slave)
    px4 = FakePx4(lambda: PtyLink(master), controls)
    px4.start()
    s, log = start(fmu, f"serial:{path}:921600")
    try:
        for k in range(100):
            s.doStep(k * STEP, STEP)
        o = read(fmu, s, ["motor[4]", "motor[1]"])
        px4.seen(100)
    finally:
        px4.done.set()
        px4.join(5)
        s.terminate()
        s.freeInstance()
        os.close(slave)
    assert px4.error is None, px4.error
    sensors = [m for m in px4.messages if m.get_type() == "HIL_SENSOR"]
    assert len(sensors) == 100
    assert o["motor[4]"] == pytest.approx(controls(99)[0], abs=1e-6)
    assert o["motor[1]"] == pytest.approx(0.4, abs=1e-6)


def test_the_sensors_fmus_readings_with_use_sensors(fmu):
    """With use_sensors the IMU, magnetometer, barometer and GPS are the Sensors FMU's
    readings, each sent when its count changes."""
    port = free_port()
    px4 = FakePx4(lambda: TcpLink(port), controls)
    px4.start()
    readings = {"accel_x": 0.1, "accel_y": 0.2, "accel_z": 9.9, "gyro_x": 0.01, "gyro_y": 0.02, "gyro_z": 0.03,
                "mag_x": 21.0, "mag_y": 1.0, "mag_z": -44.0, "baro_pressure": 100_000.0,
                "gps_x": 10.0, "gps_y": 20.0, "gps_z": 30.0, "gps_vx": 1.0, "gps_vy": 2.0, "gps_vz": 3.0}
    s, log = start(fmu, f"tcp:127.0.0.1:{port}", use_sensors=True, **readings)
    counts = [fmu.vr[n] for n in ("gps_count", "baro_count", "mag_count")]
    try:
        for k in range(60):
            # A fix every 20 steps, a barometer sample every 5, a magnetometer one every 2.
            s.setInteger(counts, [k // 20, k // 5, k // 2])
            s.doStep(k * STEP, STEP)
        px4.seen(60)
    finally:
        px4.done.set()
        px4.join(5)
        s.terminate()
        s.freeInstance()
    assert px4.error is None, px4.error
    sensors = [m for m in px4.messages if m.get_type() == "HIL_SENSOR"]
    gps = [m for m in px4.messages if m.get_type() == "HIL_GPS"]
    m = sensors[7]
    assert (m.xacc, m.yacc, m.zacc) == pytest.approx((0.1, -0.2, -9.9), abs=1e-5)
    assert (m.xgyro, m.ygyro, m.zgyro) == pytest.approx((0.01, -0.02, -0.03), abs=1e-7)
    assert (m.xmag, m.ymag, m.zmag) == pytest.approx((0.21, -0.01, 0.44), abs=1e-6)
    assert m.abs_pressure == pytest.approx(1000.0)
    # Which samples are new: IMU always; the magnetometer on odd steps (its count moves at
    # every second step), the barometer every fifth.
    mag = [k for k, m in enumerate(sensors) if m.fields_updated & 0x1C0]
    baro = [k for k, m in enumerate(sensors) if m.fields_updated & 0x1A00]
    assert mag == list(range(2, 60, 2)) and baro == list(range(5, 60, 5))
    assert all(m.fields_updated & 0x3F == 0x3F for m in sensors)
    assert [g.time_usec for g in gps] == [20_000, 40_000]
    g = gps[0]
    assert (g.vn, g.ve, g.vd) == (100, -200, -300)
    assert g.alt == round((488.0 + 30.0) * 1000)
