"""The native FMU `vehicle_rigid` (C, no Python inside; fmus/native_fmu/vehicle_rigid_fmu.c).

- the archive: fmpy's validation and the FMI 2.0 XSD find no problem, no .py inside, every
  FMI 2.0 co-simulation function exported;
- the variable table: the outputs are vehicle_track's (names, order, units: a scenario swaps one
  for the other) and the table equals the in-process wrapper fmus/vehicle_rigid.py;
- numbers: the FMU through fmpy equals the same C core in-process bit for bit;
- state: get/set and serialize/deserialize into a fresh instance repeat a step bit for bit;
- bad parameters: fmi2Error at the end of initialization with a message naming the parameter.
"""
from __future__ import annotations

import math
import zipfile

import pytest

from fmus.native_build import FMI2_CS_FUNCTIONS, elf_needed_and_versions, read_table
from tests.compliance.test_native_fmus import Fmu, fmi_error

OUTPUTS = ("x_pantograph", "v_train", "z_base", "phi_base", "y_base", "z_irr_left",
           "z_irr_right")
RAMP = {"speed": 20.0, "acceleration": 0.5, "speed_target": 30.0, "accel_start": 0.3,
        "x0": 11.0}


@pytest.fixture(scope="module")
def fmu_path():
    from tests.native_fmus import native_fmu
    return native_fmu("vehicle_rigid")


def _start(fmu: Fmu, t0: float = 0.0, **params) -> None:
    fmu.set(**params)
    fmu.slave.setupExperiment(startTime=t0)
    fmu.slave.enterInitializationMode()
    fmu.slave.exitInitializationMode()


def test_archive_is_valid_and_native(fmu_path, tmp_path):
    from fmpy.validation import validate_fmu
    from cosim.validate import schema_problems
    assert validate_fmu(str(fmu_path)) == []
    assert schema_problems(fmu_path) == []
    with zipfile.ZipFile(fmu_path) as zf:
        names = zf.namelist()
        assert not [n for n in names if n.endswith((".py", ".pyc"))]
        zf.extract("binaries/linux64/vehicle_rigid.so", tmp_path)
    needed, _, exported = elf_needed_and_versions(tmp_path / "binaries/linux64/vehicle_rigid.so")
    assert needed <= {"libc.so.6", "libm.so.6"}
    assert set(FMI2_CS_FUNCTIONS) <= exported


def test_outputs_are_vehicle_track_and_the_table_is_the_wrapper():
    from fmus import ports
    from fmus import vehicle_rigid as wrapper
    from fmus.native_build import host_library
    table = read_table(host_library("vehicle_rigid")).variables
    outs = [v for v in table if v.causality == "output"]
    assert [(v.name, v.unit) for v in outs] == [(p.name, p.unit) for p in ports.VEHICLE_TRACK]
    assert not [v for v in table if v.causality == "input"]
    assert [(p.name, p.causality, p.unit, p.description) for p in wrapper.SPEC.ports] == \
        [(v.name, v.causality, v.unit, v.description) for v in outs]
    params = [v for v in table if v.causality == "parameter"]
    assert [(p.name, p.unit, p.default, p.description) for p in wrapper.SPEC.parameters] == \
        [(v.name, v.unit, v.start, v.description) for v in params]


def test_fmu_equals_in_process_core_bit_for_bit(fmu_path):
    from fmus import vehicle_rigid as wrapper
    from fmus.slave_base import default_parameters, sibling_loader
    core = wrapper.make_core(sibling_loader("fmus"), {**default_parameters(wrapper.SPEC), **RAMP},
                             None)
    fmu = Fmu(fmu_path)
    _start(fmu, 1.0, **RAMP)
    ref = core.initialize(1.0, {})
    assert fmu.get(*OUTPUTS) == [ref[k] for k in OUTPUTS]
    t, dt = 1.0, 2.0e-3
    for _ in range(15000):                   # through the ramp (0.3 s to 20.3 s) and past it
        fmu.slave.doStep(t, dt)
        ref = core.step(t, dt, {})
        t += dt
    assert fmu.get(*OUTPUTS) == [ref[k] for k in OUTPUTS]
    assert ref["v_train"] == 30.0
    fmu.free()


def test_rollback_and_serialized_state_repeat_a_step_bit_for_bit(fmu_path):
    fmu = Fmu(fmu_path)
    _start(fmu, **RAMP)
    dt = 0.01
    for i in range(100):
        fmu.slave.doStep(i * dt, dt)
    s = fmu.slave
    state = s.getFMUstate()
    s.doStep(1.0, dt)
    first = fmu.get(*OUTPUTS)
    s.setFMUstate(state)
    s.doStep(1.0, dt)
    assert fmu.get(*OUTPUTS) == first
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    other = Fmu(fmu_path, name="other")
    _start(other, **RAMP)
    other.slave.setFMUstate(other.slave.deSerializeFMUstate(blob))
    other.slave.doStep(1.0, dt)
    assert other.get(*OUTPUTS) == first
    fmu.free()
    other.free()


@pytest.mark.parametrize("setting, needles", [
    ({"speed": -1.0}, ("speed", "negative")),
    ({"h_roof": 0.0}, ("h_roof", "> 0")),
    ({"speed": 30.0, "acceleration": 1.0, "speed_target": 20.0}, ("acceleration",
                                                                  "does not lead")),
    ({"acceleration": 1.0, "speed_target": -3.0}, ("speed_target", "negative")),
])
def test_bad_parameters_fail_initialization_naming_them(setting, needles, fmu_path):
    fmu = Fmu(fmu_path)
    fmu.set(**setting)
    fmu.slave.setupExperiment(startTime=0.0)
    fmu.slave.enterInitializationMode()
    fmi_error(fmu, lambda: fmu.slave.exitInitializationMode(), "vehicle_rigid", *needles)
    fmi_error(fmu, lambda: fmu.slave.doStep(0.0, 1e-3), "fmi2DoStep")
    fmu.free()


def test_non_finite_parameter_is_refused_naming_it(fmu_path):
    fmu = Fmu(fmu_path)
    fmi_error(fmu, lambda: fmu.set(x0=math.nan), "x0")
    fmu.free()
