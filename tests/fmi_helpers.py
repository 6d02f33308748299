"""Small helpers for driving FMUs through fmpy's low-level FMU2Slave API."""

import math
import shutil
import tempfile
import threading
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.logging import addLoggerProxy

HOVER_SPEED = math.sqrt(1.2 * 9.81 / (4 * 1.5e-5))
G = 9.81


# fmpy's C logger proxy keeps a process-wide pointer to the last Python logger it was
# given: the callbacks must outlive every FMU that might still log through it.
_KEEP_ALIVE = []


class LogCapture:
    """FMI callbacks that collect every logged message (formatted by fmpy's C proxy)."""

    def __init__(self):
        _KEEP_ALIVE.append(self)
        self.messages = []

        def logger(env, instance_name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        addLoggerProxy(byref(self.callbacks))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


_LOADING = threading.Lock()


class Fmu:
    """An extracted FMU: its model description and variable references by name."""

    def __init__(self, path):
        self.path = str(path)
        self.md = read_model_description(self.path)
        self.dir = extract(self.path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}

    def slave(self, name="instance", guid=None, logging_on=False):
        """A freshly instantiated FMU2Slave and the log capture it reports to."""
        log = LogCapture()
        # fmpy changes the process's working directory while it loads the library, and
        # back: on several threads at once, one thread's "back" can be another's library
        # folder, deleted later. Loading is serialized; the instances run concurrently.
        with _LOADING:
            s = FMU2Slave(
                guid=guid or self.md.guid,
                unzipDirectory=self.dir,
                modelIdentifier=self.md.coSimulation.modelIdentifier,
                instanceName=name,
            )
        s.instantiate(callbacks=log.callbacks, loggingOn=logging_on)
        return s, log

    def set(self, slave, values):
        """Sets start values by name, with the right FMI type for each."""
        for name, value in values.items():
            v = self.var[name]
            if v.type == "Real":
                slave.setReal([v.valueReference], [float(value)])
            elif v.type in ("Integer", "Enumeration"):
                slave.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                slave.setBoolean([v.valueReference], [bool(value)])
            else:
                slave.setString([v.valueReference], [str(value)])

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)


def in_initialization(fmu, stop=None, logging_on=False):
    """A fresh instance of `fmu` in Initialization Mode for a start at t = 0 (and a stop
    time if given), and the log capture it reports to."""
    s, log = fmu.slave(logging_on=logging_on)
    s.setupExperiment(startTime=0.0, stopTime=stop)
    s.enterInitializationMode()
    return s, log


def initialized(fmu, start=None, stop=None, logging_on=False):
    """A fresh instance of `fmu` in StepComplete at t = 0 with the `start` values (and a
    stop time if given), and the log capture it reports to."""
    s, log = in_initialization(fmu, stop=stop, logging_on=logging_on)
    fmu.set(s, start or {})
    s.exitInitializationMode()
    return s, log


def expect_error(call, log, words):
    """`call` fails with fmi2Error and the log says `words`."""
    import pytest
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == 3, e.value
    assert words in log.text(), log.text()


def run(fmu, start_values, command, stop, step=1e-3, outputs=("x", "y", "z", "phi", "theta", "psi")):
    """Steps one instance from 0 to `stop`; `command(t)` returns the four rotor commands.
    Returns a list of (t, {output: value}) after each step."""
    s, _ = fmu.slave()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    fmu.set(s, start_values)
    s.exitInitializationMode()
    cmd_vrs = [fmu.vr[f"omega_cmd[{i}]"] for i in range(1, 5)]
    out_vrs = [fmu.vr[n] for n in outputs]
    rows = []
    n = round(stop / step)
    for k in range(n):
        t = k * step
        s.setReal(cmd_vrs, list(command(t)))
        s.doStep(t, step)
        rows.append((t + step, dict(zip(outputs, s.getReal(out_vrs)))))
    s.terminate()
    s.freeInstance()
    return rows


def tmpdir():
    return tempfile.mkdtemp(prefix="quadfmu-test-")
