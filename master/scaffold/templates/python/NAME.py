"""{{NAME}}: a drop-in controller for quadfmu (`quadfmu new controller {{NAME}} --python`).

The ports are quadfmu's drop-in controller ports: the reference (Trajectory's outputs) and
the measured state (Quadrotor's outputs) in, the rotor speed commands omega_cmd[1..4] out
(rad/s; with the diagnostics u1..u4, phi_des, theta_des), the vehicle constants the law
assumes as parameters. The law is `compute`; it starts as a cascaded PD (position ->
desired tilt and thrust -> attitude -> moments -> the exact inverse mixer) that flies the
seed circle. Build: `python -m pythonfmu build -f {{NAME}}.py` writes {{NAME}}.fmu.
"""

import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

# (name, unit, description) of each input, in quadfmu's order.
REFERENCE = [
    ("x_ref", "m", "Reference position x"), ("y_ref", "m", "Reference position y"),
    ("z_ref", "m", "Reference altitude z"), ("vx_ref", "m/s", "Reference velocity x"),
    ("vy_ref", "m/s", "Reference velocity y"), ("vz_ref", "m/s", "Reference velocity z"),
    ("ax_ref", "m/s2", "Reference acceleration x"), ("ay_ref", "m/s2", "Reference acceleration y"),
    ("az_ref", "m/s2", "Reference acceleration z"), ("psi_ref", "rad", "Reference yaw angle"),
]
MEASURED = [
    ("x", "m", "Measured position x"), ("y", "m", "Measured position y"), ("z", "m", "Measured altitude z"),
    ("phi", "rad", "Measured roll angle"), ("theta", "rad", "Measured pitch angle"),
    ("psi", "rad", "Measured yaw angle"), ("vx", "m/s", "Measured velocity x (inertial)"),
    ("vy", "m/s", "Measured velocity y (inertial)"), ("vz", "m/s", "Measured velocity z (inertial)"),
    ("p", "rad/s", "Measured roll rate"), ("q", "rad/s", "Measured pitch rate"), ("r", "rad/s", "Measured yaw rate"),
]
# The vehicle constants the law assumes (the seed's Table 1) and the law's gains.
VEHICLE = {"m": 1.2, "g": 9.81, "Jx": 0.023, "Jy": 0.023, "Jz": 0.046, "kb": 1.5e-5, "kd": 2.5e-7,
           "l": 0.25, "omega_max": 1000.0}
GAINS = {"kp_xy": 9.0, "kd_xy": 6.0, "kp_z": 9.0, "kd_z": 6.0, "kp_attitude": 400.0, "kd_attitude": 40.0,
         "kp_yaw": 16.0, "kd_yaw": 8.0, "max_tilt": 0.6}


class {{NAME}}(Fmi2Slave):
    author = "quadfmu new controller"
    description = "{{NAME}}: a drop-in controller for quadfmu"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, _, _ in REFERENCE + MEASURED:
            setattr(self, name, 0.0)
        for name, value in {**VEHICLE, **GAINS}.items():
            setattr(self, name, value)
        self.omega_cmd = [0.0] * 4
        self.u = [0.0] * 4
        self.phi_des = 0.0
        self.theta_des = 0.0
        for name, _, description in REFERENCE + MEASURED:
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=description))
        for name in {**VEHICLE, **GAINS}:
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        for i in range(4):
            self.register_variable(Real(f"omega_cmd[{i + 1}]", causality=Fmi2Causality.output,
                                        description=f"Rotor {i + 1} speed command [rad/s]",
                                        getter=lambda i=i: self.omega_cmd[i]))
        for i, what in enumerate(["Total thrust command u1 [N]", "Roll moment command u2 [N.m]",
                                  "Pitch moment command u3 [N.m]", "Yaw moment command u4 [N.m]"]):
            self.register_variable(Real(f"u{i + 1}", causality=Fmi2Causality.output, description=what,
                                        getter=lambda i=i: self.u[i]))
        self.register_variable(Real("phi_des", causality=Fmi2Causality.output, description="Desired roll angle [rad]"))
        self.register_variable(Real("theta_des", causality=Fmi2Causality.output,
                                    description="Desired pitch angle [rad]"))

    def compute(self):
        """THE LAW: from the inputs (self.x_ref, ..., self.r) and the parameters to
        self.omega_cmd (rad/s), self.u, self.phi_des, self.theta_des. Replace the body
        with your own."""
        # Position: the acceleration to command (feed-forward plus PD on the error).
        ax = self.ax_ref + self.kp_xy * (self.x_ref - self.x) + self.kd_xy * (self.vx_ref - self.vx)
        ay = self.ay_ref + self.kp_xy * (self.y_ref - self.y) + self.kd_xy * (self.vy_ref - self.vy)
        az = self.az_ref + self.kp_z * (self.z_ref - self.z) + self.kd_z * (self.vz_ref - self.vz)
        # The tilt that points the thrust there (linearised about hover), limited.
        s, c = math.sin(self.psi_ref), math.cos(self.psi_ref)
        limit = lambda a: max(-self.max_tilt, min(self.max_tilt, a))  # noqa: E731
        phi_d = limit((ax * s - ay * c) / self.g)
        theta_d = limit((ax * c + ay * s) / self.g)
        u1 = self.m * (self.g + az) / max(math.cos(self.phi) * math.cos(self.theta), 0.1)
        # Attitude: PD on the angles (the yaw error wrapped), through the Euler equations.
        yaw_error = math.atan2(math.sin(self.psi_ref - self.psi), math.cos(self.psi_ref - self.psi))
        a_phi = self.kp_attitude * (phi_d - self.phi) - self.kd_attitude * self.p
        a_theta = self.kp_attitude * (theta_d - self.theta) - self.kd_attitude * self.q
        a_psi = self.kp_yaw * yaw_error - self.kd_yaw * self.r
        u2 = self.Jx * a_phi + (self.Jz - self.Jy) * self.q * self.r
        u3 = self.Jy * a_theta + (self.Jx - self.Jz) * self.p * self.r
        u4 = self.Jz * a_psi + (self.Jy - self.Jx) * self.p * self.q
        # Rotor speeds: the exact inverse of the rotor map, clamped to [0, omega_max].
        t, roll, pitch, yaw = u1 / self.kb, u2 / (self.l * self.kb), u3 / (self.l * self.kb), u4 / self.kd
        squares = [(t - roll + pitch - yaw) / 4, (t + roll - pitch - yaw) / 4,
                   (t + roll + pitch + yaw) / 4, (t - roll - pitch + yaw) / 4]
        self.omega_cmd = [math.sqrt(min(max(w2, 0.0), self.omega_max ** 2)) for w2 in squares]
        self.u = [u1, u2, u3, u4]
        self.phi_des, self.theta_des = phi_d, theta_d

    def exit_initialization_mode(self):
        # The first commands answer the initial inputs.
        self.compute()

    def do_step(self, current_time, step_size):
        # Computed in the step: the commands read after it answer the inputs at
        # current_time (one step late; a getter that computes would feed through).
        self.compute()
        return True
