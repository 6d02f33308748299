"""The exact directional derivatives of the Quadrotor and CascadedPid (dual numbers
through their equations). The Quadrotor's, as
fmpy calls them: fmi2GetDirectionalDerivative in Model Exchange (∂ẋ/∂x, ∂ẋ/∂u, ∂y/∂x,
∂y/∂u) and in Co-Simulation (∂y/∂u), and fmi3GetDirectionalDerivative in both, against
central differences of the FMU's own derivatives and outputs to 1e-6 relative, in a
tumbling, climbing flight with lagging motors, rotor inertia and every aerodynamic effect
on; and the calls a master may get wrong are refused."""

import ctypes
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model, FMU3Slave

from conftest import ROOT, packaged

FLIGHT = {
    "motor_time_constant": 0.03, "rotor_inertia": 3e-5,
    "drag_x": 0.1, "drag_y": 0.12, "drag_z": 0.2, "rotor_drag": 3e-4, "rotor_drag_axial": 6e-4,
    "flapping": 1e-4, "rotor_radius": 0.12,
    "x0": 0.3, "y0": -0.2, "z0": 0.4, "vx0": 1.0, "vy0": -0.5, "vz0": 0.3,
    "phi0": 0.2, "theta0": -0.3, "psi0": 0.7, "p0": 0.4, "q0": -0.2, "r0": 0.3,
    "omega_cmd[1]": 430.0, "omega_cmd[2]": 455.0, "omega_cmd[3]": 441.0, "omega_cmd[4]": 447.0,
    "wind_x": 2.0, "wind_y": -1.0, "wind_z": 0.5,
}
INPUTS = [f"omega_cmd[{i}]" for i in range(1, 5)] + ["wind_x", "wind_y", "wind_z"]
LAGGING = [420.0, 460.0, 445.0, 440.0]


class Fmu:
    """An unpacked FMU (FMI 2.0 or 3.0) with name → value reference."""

    def __init__(self, path):
        self.path = path
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.three = self.md.fmiVersion.startswith("3.")
        self.states = [self.vr[d.variable.derivative.name] for d in self.md.derivatives]
        self.derivatives = [self.vr[d.variable.name] for d in self.md.derivatives]
        self.outputs = [self.vr[u.variable.name] for u in self.md.outputs
                        if u.variable.type in ("Real", "Float64")]
        self.inputs = [self.vr[n] for n in INPUTS if n in self.vr]

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def start(fmu, exchange, callbacks=None):
    """An instance in the flight: Model Exchange in Continuous-Time Mode with the rotors
    behind their commands, or Co-Simulation after 50 steps. `callbacks`: FMI 2.0 logger."""
    kw = dict(guid=fmu.md.guid, unzipDirectory=fmu.dir, instanceName="jac")
    if exchange:
        kw["modelIdentifier"] = fmu.md.modelExchange.modelIdentifier
        m = (FMU3Model if fmu.three else FMU2Model)(**kw)
    else:
        kw["modelIdentifier"] = fmu.md.coSimulation.modelIdentifier
        m = (FMU3Slave if fmu.three else FMU2Slave)(**kw)
    m.instantiate(**({"callbacks": callbacks} if callbacks else {}))
    set_ = m.setFloat64 if fmu.three else m.setReal
    if fmu.three:
        m.enterInitializationMode()
    else:
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
    set_([fmu.vr[k] for k in FLIGHT], list(FLIGHT.values()))
    m.exitInitializationMode()
    if exchange:
        if fmu.three:
            m.updateDiscreteStates()
        else:
            m.newDiscreteStates()
        m.enterContinuousTimeMode()
        n = len(fmu.states)
        x = (ctypes.c_double * n)()
        m.getContinuousStates(x, n)
        x[13:17] = LAGGING
        m.setContinuousStates(x, n)
    else:
        for k in range(50):
            m.doStep(k * 1e-3, 1e-3)
    return m


def values(fmu, m, exchange):
    """The derivatives (Model Exchange) and the Real outputs, as one vector."""
    get = m.getFloat64 if fmu.three else m.getReal
    out = list(get(fmu.outputs))
    if exchange:
        n = len(fmu.states)
        dx = (ctypes.c_double * n)()
        (m.getContinuousStateDerivatives if fmu.three else m.getDerivatives)(dx, n)
        out = list(dx) + out
    return np.array(out)


def jacobian_by_differences(fmu, m, exchange):
    """Columns over the knowns (states, then inputs; inputs only in Co-Simulation)."""
    get = m.getFloat64 if fmu.three else m.getReal
    set_ = m.setFloat64 if fmu.three else m.setReal
    columns = []
    n = len(fmu.states)
    if exchange:
        x0 = (ctypes.c_double * n)()
        m.getContinuousStates(x0, n)
        for k in range(n):
            h = 1e-6 * max(1.0, abs(x0[k]))
            rows = []
            for s in (h, -h):
                x = (ctypes.c_double * n)(*x0)
                x[k] += s
                m.setContinuousStates(x, n)
                rows.append(values(fmu, m, exchange))
            m.setContinuousStates(x0, n)
            columns.append((rows[0] - rows[1]) / (2 * h))
    for vr in fmu.inputs:
        u0 = get([vr])[0]
        h = 1e-6 * max(1.0, abs(u0))
        rows = []
        for s in (h, -h):
            set_([vr], [u0 + s])
            rows.append(values(fmu, m, exchange))
        set_([vr], [u0])
        columns.append((rows[0] - rows[1]) / (2 * h))
    return np.array(columns).T


def exact_jacobian(fmu, m, exchange):
    unknowns = (fmu.derivatives if exchange else []) + fmu.outputs
    knowns = (fmu.states if exchange else []) + fmu.inputs
    return np.array([m.getDirectionalDerivative(unknowns, [k], [1.0]) for k in knowns]).T


def agree(exact, fd):
    """Each entry to 1e-6 of its column's scale (rows span m to 1e3 rad/s²)."""
    scale = np.maximum(np.abs(fd).max(axis=0), 1e-3)
    return np.abs(exact - fd) <= 1e-6 * np.maximum(np.abs(fd), scale)


@pytest.fixture(params=["fmi2", "fmi3"])
def quadrotor(request):
    path = packaged("Quadrotor") if request.param == "fmi2" else ROOT / "target" / "fmu3" / "Quadrotor.fmu"
    fmu = Fmu(path)
    yield fmu
    fmu.close()


@pytest.mark.parametrize("exchange", [True, False], ids=["ModelExchange", "CoSimulation"])
def test_directional_derivatives_match_central_differences(quadrotor, exchange):
    import zipfile

    # fmpy 0.3 reads FMI 2.0's attribute name in FMI 3.0 too: look at the text.
    attribute = "providesDirectionalDerivatives" if quadrotor.three else "providesDirectionalDerivative"
    xml = zipfile.ZipFile(quadrotor.path).read("modelDescription.xml").decode()
    assert xml.count(f'{attribute}="true"') == 2
    m = start(quadrotor, exchange)
    try:
        exact = exact_jacobian(quadrotor, m, exchange)
        fd = jacobian_by_differences(quadrotor, m, exchange)
        ok = agree(exact, fd)
        bad = [(i, j, exact[i, j], fd[i, j]) for i, j in zip(*np.nonzero(~ok))]
        assert not bad, bad[:10]
        # The Jacobian is not trivially zero: it has the rigid body's couplings.
        assert np.count_nonzero(exact) > (150 if exchange else 6)
        # A seed on several knowns at once is the sum of the columns.
        knowns = (quadrotor.states if exchange else []) + quadrotor.inputs
        unknowns = (quadrotor.derivatives if exchange else []) + quadrotor.outputs
        seed = np.linspace(-1.0, 1.0, len(knowns))
        combined = m.getDirectionalDerivative(unknowns, knowns, list(seed))
        assert np.allclose(combined, exact @ seed, rtol=1e-12, atol=1e-9)
    finally:
        m.freeInstance()


def test_fmi2_and_fmi3_give_the_same_derivatives():
    two, three = Fmu(packaged("Quadrotor")), Fmu(ROOT / "target" / "fmu3" / "Quadrotor.fmu")
    try:
        results = []
        for fmu in (two, three):
            m = start(fmu, True)
            results.append(exact_jacobian(fmu, m, True))
            m.freeInstance()
        assert np.array_equal(*results)
    finally:
        two.close()
        three.close()


def test_co_simulation_outputs_depend_on_the_wind_only(quadrotor):
    """In Co-Simulation the rotor speeds follow a command only over a step: ∂y/∂ω_cmd = 0;
    the acceleration and specific force feel the wind at once (the declared feed-through)."""
    m = start(quadrotor, False)
    try:
        exact = exact_jacobian(quadrotor, m, False)
        assert np.all(exact[:, :4] == 0.0)
        names = {v.valueReference: v.name for v in quadrotor.md.modelVariables}
        moved = {names[quadrotor.outputs[i]] for i in np.nonzero(np.any(exact[:, 4:] != 0.0, axis=1))[0]}
        assert moved == {"ax", "ay", "az", "specific_force_x", "specific_force_y", "specific_force_z"}
    finally:
        m.freeInstance()


def test_wrong_knowns_and_unknowns_are_refused():
    from fmi_helpers import LogCapture

    fmu = Fmu(packaged("Quadrotor"))
    try:
        cases = (
            (True, [fmu.vr["z0"]], [fmu.vr["wind_x"]], "unknown z0 is a parameter"),
            (True, [fmu.vr["z"]], [fmu.vr["m"]], "known m is a parameter"),
            # A Co-Simulation instance's knowns are its inputs: no states.
            (False, [fmu.vr["z"]], [fmu.states[2]], "the knowns of a directional derivative are inputs"),
        )
        for exchange, unknowns, knowns, why in cases:
            log = LogCapture()
            m = start(fmu, exchange, log.callbacks)
            with pytest.raises(Exception):
                m.getDirectionalDerivative(unknowns, knowns, [1.0])
            assert why in log.text(), log.text()
            m.freeInstance()
    finally:
        fmu.close()


def test_the_other_fmus_say_they_provide_none():
    for path in sorted(packaged("Quadrotor").parent.glob("*.fmu")):
        md = read_model_description(str(path))
        expected = path.stem in ("Quadrotor", "CascadedPid")
        assert md.coSimulation.providesDirectionalDerivative == expected, path.stem
        assert md.modelExchange.providesDirectionalDerivative == expected, path.stem


CONTROL = {
    "x_ref": 0.4, "y_ref": -0.3, "z_ref": 1.2, "vx_ref": 0.2, "vy_ref": 0.1, "vz_ref": -0.1,
    "ax_ref": 0.3, "ay_ref": -0.2, "az_ref": 0.1, "psi_ref": 0.3,
    "x": 0.1, "y": 0.05, "z": 0.9, "phi": 0.05, "theta": -0.04, "psi": 0.2,
    "vx": 0.1, "vy": -0.05, "vz": 0.02, "p": 0.1, "q": -0.2, "r": 0.05,
}


def test_the_controller_s_derivatives_match_central_differences():
    """CascadedPid's law on dual numbers: in Model Exchange ∂(∫e)˙/∂(u, ∫e) and ∂y/∂(u, ∫e),
    in Co-Simulation its feed-through ∂y/∂u — what a master solving an algebraic loop by
    Newton's method wants — each against central differences to 1e-6."""
    fmu = Fmu(packaged("CascadedPid"))
    fmu.inputs = [fmu.vr[n] for n in CONTROL]
    try:
        for exchange in (True, False):
            kw = dict(guid=fmu.md.guid, unzipDirectory=fmu.dir, instanceName="pid")
            if exchange:
                m = FMU2Model(modelIdentifier=fmu.md.modelExchange.modelIdentifier, **kw)
            else:
                m = FMU2Slave(modelIdentifier=fmu.md.coSimulation.modelIdentifier, **kw)
            m.instantiate()
            m.setupExperiment(startTime=0.0)
            m.enterInitializationMode()
            m.setReal([fmu.vr[k] for k in CONTROL], list(CONTROL.values()))
            m.exitInitializationMode()
            if exchange:
                m.newDiscreteStates()
                m.enterContinuousTimeMode()
                x = (ctypes.c_double * 6)(0.02, -0.01, 0.3, 0.01, -0.02, 0.005)
                m.setContinuousStates(x, 6)
            else:
                for k in range(100):
                    m.doStep(k * 1e-3, 1e-3)
            try:
                exact = exact_jacobian(fmu, m, exchange)
                fd = jacobian_by_differences(fmu, m, exchange)
                ok = agree(exact, fd)
                bad = [(i, j, exact[i, j], fd[i, j]) for i, j in zip(*np.nonzero(~ok))]
                assert not bad, (exchange, bad[:10])
                assert np.count_nonzero(exact) > 40
            finally:
                m.freeInstance()
    finally:
        fmu.close()
