"""The `catenary` FMU: fmpy validation, same numbers as the core, state round trip, errors."""
import math

import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import extract, read_model_description                      # noqa: E402
from fmpy.fmi2 import FMU2Slave                                       # noqa: E402
from fmpy.validation import validate_fmu                              # noqa: E402

from fmus import catenary as wrapper                                  # noqa: E402
from tests.native_fmus import native_fmu                              # noqa: E402
from models.catenary_fe.model import OUTPUTS, CatenaryModel           # noqa: E402


@pytest.fixture(scope="module")
def fmu_path():
    return native_fmu("catenary")


_UNZIPPED = {}


def _instantiate(path):
    """A new instance; all instances share one extraction (a pythonfmu shim cannot be loaded
    twice in one interpreter, see cosim/slaves.py)."""
    md = read_model_description(str(path))
    unzip = _UNZIPPED.setdefault(str(path), extract(str(path)))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
    fmu.instantiate()
    return fmu, vr, unzip


def _close(fmu, unzip):
    fmu.terminate()
    fmu.freeInstance()


def test_fmu_validates_and_documents_ports(fmu_path):
    assert validate_fmu(str(fmu_path)) == []
    md = read_model_description(str(fmu_path))
    names = {v.name: v for v in md.modelVariables}
    for port in ("x_pantograph", "z_head", "v_head", "y_head", "F_static"):
        assert names[port].causality == "input"
    for port in OUTPUTS:
        assert names[port].causality == "output"
    assert all(v.description for v in md.modelVariables)


def _head(t):
    return 0.005 * math.sin(2 * math.pi * 5 * t)


def test_fmu_matches_core_and_round_trips(fmu_path):
    fmu, vr, unzip = _instantiate(fmu_path)
    try:
        fmu.setInteger([vr["n_spans"]], [4])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["x_pantograph"], vr["F_static"]], [60.0, 120.0])
        zeq = fmu.getReal([vr["z_head_eq"]])[0]          # first pass of the initialization loop
        fmu.setReal([vr["z_head"]], [zeq])
        assert fmu.getReal([vr["F_contact"]])[0] == pytest.approx(120.0, rel=1e-9)
        fmu.exitInitializationMode()
        core = CatenaryModel.from_file(None, {"n_spans": 4})
        o = core.initialize(0.0, {"x_pantograph": 60.0, "F_static": 120.0})
        assert o["z_head_eq"] == zeq
        core.initialize(0.0, {"x_pantograph": 60.0, "F_static": 120.0, "z_head": zeq})
        out = [vr[n] for n in OUTPUTS]
        ins = [vr["x_pantograph"], vr["z_head"]]
        dt = 2e-4

        def step(i, via_fmu=True):
            t = i * dt
            vals = [60.0 + 70.0 * (t + dt), zeq + _head(t + dt)]
            if via_fmu:
                fmu.setReal(ins, vals)
                fmu.doStep(t, dt)
                return fmu.getReal(out)
            o = core.step(t, dt, dict(zip(("x_pantograph", "z_head"), vals)))
            return [o[n] for n in OUTPUTS]

        for i in range(200):
            got = step(i)
            expect = step(i, via_fmu=False)
        assert got == expect                               # same bits as the in-process core
        state = fmu.getFMUstate()
        after = [step(i) for i in range(200, 230)]
        fmu.setFMUstate(state)
        assert [step(i) for i in range(200, 230)] == after   # bit-identical repeat
        blob = fmu.serializeFMUstate(state)
        fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
        assert [step(i) for i in range(200, 230)] == after
        fmu.freeFMUstate(state)
    finally:
        _close(fmu, unzip)


def test_fmu_reports_pantograph_off_the_line(fmu_path):
    """The error reaches fmpy as a status; the FMU's log carries the core's message."""
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
    from fmpy import calloc, free
    log = []

    def logger(env, instance, status, category, message):
        log.append(message.decode("utf-8", "replace") if message else "")

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    md = read_model_description(str(fmu_path))
    fmu, vr, unzip = _instantiate(fmu_path)
    fmu.freeInstance()
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c2")
    fmu.instantiate(callbacks=cb, loggingOn=True)
    try:
        fmu.setInteger([vr["n_spans"]], [2])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["x_pantograph"], vr["F_static"]], [10.0, 100.0])
        fmu.exitInitializationMode()
        fmu.setReal([vr["x_pantograph"]], [130.0])
        with pytest.raises(Exception, match=r"fmi2DoStep failed with status [34]"):
            fmu.doStep(0.0, 1e-3)
    finally:
        fmu.freeInstance()
    text = "\n".join(log)
    assert "'x_pantograph' = 130 m at t = 0.001 s is outside the modelled line [0, 120] m" in text


def test_make_core_maps_parameters(tmp_path):
    from fmus.slave_base import default_parameters, sibling_loader
    params = {**default_parameters(wrapper.SPEC), "n_spans": 3, "k_contact": 6.0e4,
              "formulation": "linear", "element_length": 0.5}
    core = wrapper.make_core(sibling_loader("fmus"), params, tmp_path)
    assert core.params.n_spans == 3
    assert core.params.contact_stiffness == 6.0e4
    assert core.params.numerics.element_length == 0.5
    with pytest.raises(Exception, match="contact_stiffness_N_per_m.*> 0"):
        wrapper.make_core(sibling_loader("fmus"), {**params, "k_contact": -1.0}, tmp_path)
