"""Run an SSP system of FMI 2.0 Co-Simulation FMUs in several independent masters.

- `feedthrough_loop`: a plain fmpy FMU2Slave loop, Jacobi stepping with the direct
  feed-through resolved at each communication point: components without feed-through
  give their outputs first, so the controller sees this step's plant outputs and the
  plant gets this step's command (no one-step delay). What `quadfmu run` calls
  jacobi-feedthrough.
- `gauss_seidel`: a plain fmpy loop that steps the components one after another, each
  with the newest outputs (true Gauss-Seidel), in the order quadfmu uses for the seed
  system: trajectory, controller, plant.
- `fmpy_ssp`: `fmpy.ssp.simulate_ssp`, a Jacobi scheme: every input is the output the
  connected component had at the end of the previous step.
- `libcosim`: libcosimpy's `CosimExecution.from_ssp_file`, libcosim's fixed-step
  algorithm, also Jacobi.

Each runner returns a dict of numpy arrays: `time` and `<component>.<variable>` for every
connector, plus the short names the metrics use (`x_ref`, `x`, ...).

`start_values` maps `component.variable` to a value, applied before initialization, over
the values the SSD's inline parameter bindings state (libcosim applies those itself;
fmpy.ssp does not, so they are passed to it).
"""

import os
import shutil
import time

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.ssp.ssd import read_ssd

# Short names for the metrics: which component's variable plays which role.
ROLES = {
    "x_ref": "trajectory.x_ref", "y_ref": "trajectory.y_ref", "z_ref": "trajectory.z_ref",
    "psi_ref": "trajectory.psi_ref",
    "x": "plant.x", "y": "plant.y", "z": "plant.z", "phi": "plant.phi", "theta": "plant.theta",
    "psi": "plant.psi",
}

MASTERS = ("feedthrough_loop", "fmpy_ssp", "libcosim")


def with_roles(run):
    for short, full in ROLES.items():
        if full in run:
            run[short] = run[full]
    return run


class _Fmi3Slave:
    """An fmpy FMU3Slave behind the FMU2Slave calls the loop makes: Float64 for Real,
    Int32 for Integer, Int64 for Enumeration; initialization takes the start time."""

    def __init__(self, md, **kw):
        self.slave = FMU3Slave(**kw)
        self.enums = {v.valueReference for v in md.modelVariables if v.type == "Enumeration"}
        self.start = 0.0

    def instantiate(self):
        self.slave.instantiate()

    def setupExperiment(self, startTime=0.0):
        self.start = startTime

    def enterInitializationMode(self):
        self.slave.enterInitializationMode(startTime=self.start)

    def exitInitializationMode(self):
        self.slave.exitInitializationMode()

    def setReal(self, vrs, values):
        self.slave.setFloat64(vrs, values)

    def getReal(self, vrs):
        return self.slave.getFloat64(vrs)

    def setInteger(self, vrs, values):
        for vr, x in zip(vrs, values):
            (self.slave.setInt64 if vr in self.enums else self.slave.setInt32)([vr], [x])

    def getInteger(self, vrs):
        return [(self.slave.getInt64 if vr in self.enums else self.slave.getInt32)([vr])[0] for vr in vrs]

    def setBoolean(self, vrs, values):
        self.slave.setBoolean(vrs, values)

    def getBoolean(self, vrs):
        return self.slave.getBoolean(vrs)

    def setString(self, vrs, values):
        self.slave.setString(vrs, values)

    def doStep(self, currentCommunicationPoint, communicationStepSize):
        self.slave.doStep(currentCommunicationPoint, communicationStepSize)

    def terminate(self):
        self.slave.terminate()

    def freeInstance(self):
        self.slave.freeInstance()


class _Component:
    """One FMU of the system, instantiated with fmpy (FMI 2.0 or 3.0 Co-Simulation)."""

    def __init__(self, name, fmu_path):
        self.name = name
        self.md = read_model_description(fmu_path)
        self.dir = extract(fmu_path)
        kw = dict(guid=self.md.guid, unzipDirectory=self.dir,
                  modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        if self.md.fmiVersion.startswith("3."):
            self.slave = _Fmi3Slave(self.md, **kw)
            # The loop speaks FMI 2.0 type names; value references are unchanged.
            for v in self.md.modelVariables:
                v.type = {"Float64": "Real", "Int32": "Integer"}.get(v.type, v.type)
        else:
            self.slave = FMU2Slave(**kw)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        # Direct feed-through: an output declares a dependency on an input.
        input_indices = {self.md.modelVariables.index(v) + 1 for v in self.inputs}
        self.feedthrough = any(
            u.dependencies is None or any(self.md.modelVariables.index(d) + 1 in input_indices for d in u.dependencies)
            for u in self.md.outputs
        ) and bool(self.inputs)

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Real":
            self.slave.setReal([v.valueReference], [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.slave.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.slave.setBoolean([v.valueReference], [bool(value)])
        else:
            self.slave.setString([v.valueReference], [str(value)])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _ssd_connections(ssd):
    """(start component, start connector, end component, end connector) for each connection."""
    return [(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections]


def _loop(ssp, start_values, stop, step, sequential, phases=None):
    """A plain fmpy loop over the SSP's FMUs. Connected inputs are exchanged during
    initialization too (feed-through components' first). `sequential`: Gauss-Seidel
    stepping; otherwise Jacobi stepping with the feed-through resolved. `phases`, a
    dict, receives the seconds spent loading (unpacking and instantiating) and running
    (initializing and stepping), as `quadfmu bench` times its own phases."""
    started = time.perf_counter()
    # The values the SSD's bindings state, as the native master and libcosim apply them.
    start_values = {**stated_values(ssp), **(start_values or {})}
    ssd = read_ssd(ssp)
    unpacked = extract(ssp)
    try:
        comps = {e.name: _Component(e.name, os.path.join(unpacked, e.source)) for e in ssd.system.elements}
        connections = _ssd_connections(ssd)
        # Per end component: (source component, source vr, sink vr, type).
        feeds = {}
        for a, ac, b, bc in connections:
            ty = comps[b].vars[bc].type
            feeds.setdefault(b, []).append((comps[a], comps[a].vars[ac].valueReference,
                                            comps[b].vars[bc].valueReference, ty))

        def set_inputs(c):
            groups = {}
            for source, svr, dvr, ty in feeds.get(c.name, []):
                groups.setdefault((source.name, ty), (source, ty, [], []))
                groups[(source.name, ty)][2].append(svr)
                groups[(source.name, ty)][3].append(dvr)
            for source, ty, svrs, dvrs in groups.values():
                if ty == "Real":
                    c.slave.setReal(dvrs, source.slave.getReal(svrs))
                elif ty in ("Integer", "Enumeration"):
                    c.slave.setInteger(dvrs, source.slave.getInteger(svrs))
                else:
                    c.slave.setBoolean(dvrs, source.slave.getBoolean(svrs))

        # Jacobi with feed-through: components without feed-through give their outputs
        # first, the feed-through ones take theirs, then the others take theirs.
        # Gauss-Seidel: components without inputs, then feed-through ones, then the rest.
        has_inputs = lambda c: bool(feeds.get(c.name))
        order = ([c for c in comps.values() if not has_inputs(c)]
                 + [c for c in comps.values() if has_inputs(c) and c.feedthrough]
                 + [c for c in comps.values() if has_inputs(c) and not c.feedthrough])

        # Feed-through components may feed each other (plant -> sensors -> estimator ->
        # controller): as many passes as there are of them settle any acyclic chain.
        through = [c for c in order if c.feedthrough]

        def exchange():
            for _ in range(max(1, len(through))):
                for c in through:
                    set_inputs(c)
            for c in order:
                if not c.feedthrough:
                    set_inputs(c)

        for c in comps.values():
            c.slave.instantiate()
        loaded = time.perf_counter()
        for c in comps.values():
            c.slave.setupExperiment(startTime=0.0)
            c.slave.enterInitializationMode()
            for key, value in start_values.items():
                name, var = key.split(".", 1)
                if name == c.name:
                    c.set(var, value)
        exchange()
        for c in comps.values():
            c.slave.exitInitializationMode()
        record = [(c, v) for c in comps.values() for v in c.inputs + c.outputs if v.type == "Real"]
        record_vrs = {c.name: [v.valueReference for cc, v in record if cc is c] for c in comps.values()}
        names = ["time"] + [f"{c.name}.{v.name}" for c, v in record]
        n = round(stop / step)
        rows = np.empty((n + 1, len(names)))

        def sample(k, t):
            rows[k, 0] = t
            col = 1
            for c in comps.values():
                vals = c.slave.getReal(record_vrs[c.name])
                rows[k, col:col + len(vals)] = vals
                col += len(vals)

        if not sequential:
            exchange()
        sample(0, 0.0)
        for k in range(n):
            t = k * step
            if sequential:
                for c in order:
                    set_inputs(c)
                    c.slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
            else:
                for c in order:
                    c.slave.doStep(currentCommunicationPoint=t, communicationStepSize=step)
                exchange()
            sample(k + 1, (k + 1) * step)
        if phases is not None:
            phases["load"] = loaded - started
            phases["run"] = time.perf_counter() - loaded
        for c in comps.values():
            c.close()
    finally:
        shutil.rmtree(unpacked, ignore_errors=True)
    return with_roles({name: rows[:, i] for i, name in enumerate(names)})


def feedthrough_loop(ssp, start_values=None, stop=10.0, step=1e-3, phases=None):
    """Jacobi stepping with the feed-through resolved at each communication point."""
    return _loop(ssp, start_values, stop, step, sequential=False, phases=phases)


def gauss_seidel(ssp, start_values=None, stop=10.0, step=1e-3):
    """Gauss-Seidel: the components step one after another on the newest outputs."""
    return _loop(ssp, start_values, stop, step, sequential=True)


def fmpy_ssp(ssp, start_values=None, stop=10.0, step=1e-3):
    """`fmpy.ssp.simulate_ssp`; start values go in as an SSP parameter set."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    # fmpy.ssp applies only the parameter set it is given, not the SSD's own parameter
    # bindings: pass the values the system states (inline bindings on components) too.
    parameters = ParameterSet(name="start_values")
    for key, value in {**stated_values(ssp), **(start_values or {})}.items():
        parameters.parameters.append(Parameter(name=key, value=value))
    _strings_in_fmpy_ssp()
    r = simulate_ssp(ssp, stop_time=stop, step_size=step, parameter_set=parameters)
    run = {name: np.asarray(r[name], dtype=float) for name in r.dtype.names}
    # fmpy labels each row with the time at the start of the step, but the values are
    # those read after it: shift the labels to the time the values belong to.
    run["time"] = run["time"] + step
    return with_roles(run)


def _strings_in_fmpy_ssp():
    """fmpy.ssp (0.3) sets Real, Integer and Boolean parameters only, and raises on a
    String one (a World's world_file): teach its `set_value` fmi2SetString, nothing else."""
    from fmpy.ssp import simulation

    if getattr(simulation.set_value, "takes_strings", False):
        return
    original = simulation.set_value

    def set_value(component, name, value):
        variable = component.variables[name]
        if variable.type == "String":
            component.fmu.setString([variable.valueReference], [str(value)])
        else:
            original(component, name, value)

    set_value.takes_strings = True
    simulation.set_value = set_value


def stated_values(ssp):
    """`component.name -> value` of the inline parameter bindings on the SSD's components."""
    values = {}
    for e in read_ssd(str(ssp)).system.elements:
        for binding in getattr(e, "parameterBindings", []):
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    values[f"{e.name}.{p.name}"] = p.value
    return values


def libcosim(ssp, start_values=None, stop=10.0, step=1e-3):
    """libcosim's fixed-step algorithm on the SSP as it is: its step from the annotation
    (every quadfmu system's is 1 ms), unless `step` is another one, which libcosim then
    takes.

    libcosim ignores Enumeration variables, so an enumeration start value is applied
    through its Integer twin `<name>_override`, which quadfmu's FMUs provide."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp), None if step == 1e-3 else round(step * 1e9))
    slaves = {s.name.decode(): s.index for s in ex.slave_infos()}
    variables = {
        (name, v.name.decode()): v for name, index in slaves.items() for v in ex.slave_variables(index)
    }
    for key, value in (start_values or {}).items():
        name, var = key.split(".", 1)
        if (name, var) not in variables and (name, var + "_override") in variables:
            var += "_override"
        v = variables[(name, var)]
        index = slaves[name]
        setter = {
            CosimVariableType.REAL.value: ex.real_initial_value,
            CosimVariableType.INTEGER.value: ex.integer_initial_value,
            CosimVariableType.BOOLEAN.value: ex.boolean_initial_value,
        }[v.type]
        if not setter(index, v.reference, value):
            raise RuntimeError(f"libcosim refused the start value {key} = {value}")
    n = round(stop / step)
    observer = CosimObserver.create_time_series(buffer_size=n + 10)
    ex.add_observer(observer)
    real = CosimVariableType.REAL.value
    ports = [(name, v) for (name, _), v in variables.items()
             if v.type == real and v.causality in (0, 2)]  # input, output
    for name, v in ports:
        observer.start_time_series(slaves[name], v.reference, CosimVariableType.REAL)
    if not ex.simulate_until(int(round(stop * 1e9))):
        raise RuntimeError("libcosim simulation failed")
    run = {}
    for name, v in ports:
        times, _, values = observer.time_series_real_samples(slaves[name], v.reference, 1, n)
        run[f"{name}.{v.name.decode()}"] = np.asarray(values)
        run["time"] = np.asarray(times) / 1e9
    return with_roles(run)


RUNNERS = {"feedthrough_loop": feedthrough_loop, "fmpy_ssp": fmpy_ssp, "libcosim": libcosim}
