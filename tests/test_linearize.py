"""`quadfmu linearize` on the Quadrotor (Model Exchange) at hover: the translational and
attitude modes are chains of integrators, the motor lags sit at −1/τ, and the entries of
A and B are the hover's own (2·g for a tilt, 2·kb·ω/m for a rotor, 1/τ for a command)."""

import json

import numpy as np
import pytest

from conftest import packaged
from master_helpers import run

M, G, KB, L, JY = 1.2, 9.81, 1.5e-5, 0.25, None
W = (M * G / (4 * KB)) ** 0.5


@pytest.fixture(scope="module")
def hover(quadfmu_bin, tmp_path_factory):
    out = tmp_path_factory.mktemp("lin") / "lin.json"
    done = run(quadfmu_bin, "linearize", packaged("Quadrotor"), "--at", "hover", "--set", "motor_time_constant=0.05",
               "--out", out)
    assert done.returncode == 0, done.stderr
    return json.loads(out.read_text()), done.stdout


def test_motor_lags_at_minus_one_over_tau_and_integrators_elsewhere(hover):
    lin, printed = hover
    eig = np.array(lin["eigenvalues"])
    assert np.sum(np.all(np.abs(eig - [-20.0, 0.0]) < 1e-6, axis=1)) == 4  # tau = 0.05 s
    assert np.sum(np.all(np.abs(eig) < 1e-9, axis=1)) == 15
    assert "eigenvalues of A: -20.000000 (x4), 0.000000 (x15)" in printed
    assert max(abs(v) for v in lin["dx0"]) == 0.0  # an equilibrium
    # Every direction but the quaternion's norm is reachable from the commands.
    assert lin["controllable_rank"] == 16


def entry(lin, matrix, row, column):
    rows = lin["outputs"] if matrix in ("c", "d") else lin["states"]
    columns = lin["inputs"] if matrix in ("b", "d") else lin["states"]
    return lin[matrix][rows.index(row)][columns.index(column)]


def test_the_chains_are_the_hover_s(hover):
    lin, _ = hover
    a = lambda r, c: entry(lin, "a", r, c)
    close = lambda x, y: abs(x - y) <= 1e-6 * max(1.0, abs(y))
    # Position ← velocity ← tilt (quaternion vector part) ← body rate ← rotor speed ← command.
    for p, v in (("body.x", "body.vx"), ("body.y", "body.vy"), ("body.z", "body.vz")):
        assert close(a(p, v), 1.0)
    assert close(a("body.vx", "body.q_y"), 2 * G) and close(a("body.vy", "body.q_x"), -2 * G)
    for q, rate in (("body.q_x", "body.p"), ("body.q_y", "body.q"), ("body.q_z", "body.r")):
        assert close(a(q, rate), 0.5)
    for i in range(1, 5):
        assert close(a("body.vz", f"rotor.omega[{i}]"), 2 * KB * W / M)
        assert close(entry(lin, "b", f"rotor.omega[{i}]", f"omega_cmd[{i}]"), 1 / 0.05)
        assert close(a(f"rotor.omega[{i}]", f"rotor.omega[{i}]"), -1 / 0.05)
    # The pitch rate feels rotors 1 and 3 against 2 and 4 (hubs at -x against +x).
    dq = [a("body.q", f"rotor.omega[{i}]") for i in range(1, 5)]
    assert dq[0] == pytest.approx(dq[2]) and dq[1] == pytest.approx(dq[3]) and dq[0] == pytest.approx(-dq[1])
    # C: the position outputs are the position states.
    assert close(entry(lin, "c", "z", "body.z"), 1.0) and close(entry(lin, "c", "x", "body.z"), 0.0)


def test_the_jacobians_are_the_fmu_s_exact_derivatives(hover, quadfmu_bin, tmp_path):
    """The Quadrotor provides directional derivatives: linearize takes them (the hover's
    entries to the last bit), and the same FMU with the attribute off goes by central
    differences, which agree to 1e-6."""
    import re

    from master_helpers import rewrite_member

    lin, printed = hover
    assert lin["method"] == "directional derivatives" and "Jacobians by directional derivatives" in printed
    assert entry(lin, "a", "body.vx", "body.q_y") == 2 * G and entry(lin, "a", "body.q_x", "body.p") == 0.5
    plain = rewrite_member(packaged("Quadrotor"), tmp_path / "Quadrotor.fmu", "modelDescription.xml",
                           lambda text: re.sub(r'providesDirectionalDerivative="true"',
                                               'providesDirectionalDerivative="false"', text))
    out = tmp_path / "fd.json"
    done = run(quadfmu_bin, "linearize", plain, "--at", "hover", "--set", "motor_time_constant=0.05", "--out", out)
    assert done.returncode == 0, done.stderr
    fd = json.loads(out.read_text())
    assert fd["method"] == "central differences"
    for k in "abcd":
        x, y = np.array(lin[k]), np.array(fd[k])
        assert np.all(np.abs(x - y) <= 1e-6 * np.maximum(1.0, np.abs(x))), k


def test_a_model_without_continuous_states_is_refused(quadfmu_bin, tmp_path):
    done = run(quadfmu_bin, "linearize", packaged("Lqr"), "--out", tmp_path / "x.json")
    assert done.returncode == 1
    assert "no continuous states to linearize" in done.stderr


def test_an_fmi3_fmu_is_refused_with_the_way_out(quadfmu_bin, tmp_path):
    from conftest import ROOT

    done = run(quadfmu_bin, "linearize", ROOT / "target" / "fmu3" / "Quadrotor.fmu", "--out", tmp_path / "x.json")
    assert done.returncode == 1
    assert "linearize takes FMI 2.0 Model Exchange FMUs" in done.stderr, done.stderr


def test_the_fmus_own_start_values_and_an_ideal_motor_hover(quadfmu_bin, tmp_path):
    """With its defaults (ideal motors: the rotor speeds are the commands) the Quadrotor
    linearizes at once; at hover every mode is an integrator, and the commands reach
    twelve directions: the body's, less the quaternion's norm (the four rotor-speed states
    are not used)."""
    done = run(quadfmu_bin, "linearize", packaged("Quadrotor"), "--out", tmp_path / "own.json")
    assert done.returncode == 0, done.stderr
    out = tmp_path / "hover.json"
    done = run(quadfmu_bin, "linearize", packaged("Quadrotor"), "--at", "hover", "--out", out)
    assert done.returncode == 0, done.stderr
    assert "eigenvalues of A: 0.000000 (x19)" in done.stdout
    assert "controllability: rank 12 of 19" in done.stdout
    lin = json.loads(out.read_text())
    # A rotor's command moves the climb at once: 2·kb·ω/m.
    assert entry(lin, "b", "body.vz", "omega_cmd[1]") == pytest.approx(2 * KB * W / M, rel=1e-12)


def test_a_refusal_quotes_the_fmu(quadfmu_bin, tmp_path):
    done = run(quadfmu_bin, "linearize", packaged("Quadrotor"), "--set", "dynamics=1", "--out", tmp_path / "x.json")
    assert done.returncode == 1
    assert "dynamics = seed integrates Euler angles and is Co-Simulation only; Model Exchange " \
           "integrates the rigid body (dynamics = rigid_body)" in done.stderr, done.stderr


def test_set_takes_run_s_names_and_values(quadfmu_bin, tmp_path):
    """`--set` is checked as `quadfmu run` checks it before the FMU is loaded (exit 2, the
    name meant); an Enumeration takes its item's name, a Boolean true/false/1/0 only."""
    fmu = packaged("Quadrotor")
    done = run(quadfmu_bin, "linearize", fmu, "--set", "dynamics=rigid_body", "--out", tmp_path / "e.json")
    assert done.returncode == 0, done.stderr
    assert "linearized at dynamics = rigid_body" in done.stdout
    for bad, words in [
        ("mm=1", "mm: Quadrotor has no variable mm (did you mean `m` (Mass)?)"),
        ("m=abc", '"abc" is not a number (Quadrotor.m is a Real)'),
        ("ground_contact=yes", '"yes" is not true or false (Quadrotor.ground_contact is a Boolean)'),
        ("dynamics=fast", '"fast" is not one of seed, rigid_body'),
    ]:
        done = run(quadfmu_bin, "linearize", fmu, "--set", bad, "--out", tmp_path / "x.json")
        assert done.returncode == 2 and words in done.stderr, (bad, done.stderr)
        assert not (tmp_path / "x.json").exists()
