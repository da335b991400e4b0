"""One parameter table for the catenary in process and as an FMU (fmus/catenary_parameters.py):
the native FMU's table (read from its library) is the in-process spec's and the co-rotational
FMU's; a system keeps its ``parameters = {...}`` when `fmu = "catenary"` becomes `core =
"catenary"`, with bit-identical results; an unknown parameter is a named error in both."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from cosim.errors import ScenarioError
from cosim.execution import Execution
from cosim.observers import MemoryRecorder
from cosim.scenario import load_scenario
from fmus import catenary, catenary_2p, catenary_corotational
from fmus import catenary_parameters as table
from fmus.native_build import host_library, read_table

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small_en50318.toml"
# non-default values: tensions, span length (dropper 9 at 55 m stays inside), contact stiffness,
# pre-sag, a dropper moved
CHANGED = {"n_spans": 4, "contact_wire_tension": 22000.0, "messenger_wire_tension": 15000.0,
           "span_length": 58.0, "k_contact": 60000.0, "presag": 0.03,
           "dropper_position_5": 29.0}


def _start(v):
    return v.start_string if v.type == "String" else int(v.start) if v.type == "Integer" \
        else v.start


@pytest.mark.parametrize("name", ["catenary", "catenary_2p"])
def test_in_process_and_fmu_parameter_tables_are_equal(name):
    """Names, order, types, units, defaults, descriptions: the native library's own table is
    the in-process spec's (and the co-rotational FMU's, whose formulation defaults to
    'corotational')."""
    lib = [v for v in read_table(host_library(name)).variables if v.causality == "parameter"]
    fmu = [(v.name, v.type, v.unit, _start(v), v.description) for v in lib]
    spec = {"catenary": catenary, "catenary_2p": catenary_2p}[name].SPEC
    assert fmu == [(p.name, p.kind, p.unit, p.default, p.description) for p in spec.parameters]
    corot = [(p.name, p.kind, p.unit, p.default, p.description)
             for p in catenary_corotational.SPEC.parameters]
    assert [r for r in corot if r[0] != "formulation"] == [r for r in fmu if r[0] != "formulation"]
    assert dict((r[0], r[3]) for r in corot)["formulation"] == "corotational"
    # the Integer ranges too
    assert {v.name: (v.min, v.max) for v in lib if v.type == "Integer"} == \
        {p.name: (p.min, p.max) for p in table.PARAMETERS if p.kind == "Integer"}


def test_every_parameter_maps_to_a_data_file_key_of_the_default_file():
    """KEY_TO_PARAM's correspondence reaches every data-file value of the built-in file (but the
    co-rotational formulation's axial stiffnesses): the overrides are the values, by key."""
    import tomllib
    from models.catenary_fe.params import DEFAULT_FILE

    def leaves(d, prefix=""):
        for k, v in d.items():
            yield from leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [(prefix + k, v)]
    data = dict(leaves(tomllib.loads(DEFAULT_FILE.read_text())["catenary"]))
    keys = {p.key for p in table.PARAMETERS if p.key}
    assert set(data) - keys == {"contact_wire.axial_stiffness_N",
                                "messenger_wire.axial_stiffness_N"}
    assert keys <= set(data)
    for p in table.PARAMETERS:
        if p.key and p.key != table.DROPPER_KEY:
            assert data[p.key] == p.default, p.name       # the defaults are the file's
    assert data[table.DROPPER_KEY] == [table.BY_NAME[f"dropper_position_{i}"].default
                                       for i in range(1, 10)]
    defaults = {p.name: p.default for p in table.PARAMETERS}
    assert table.data_file_overrides(defaults) == {}
    ov = table.data_file_overrides({**defaults, **CHANGED})
    assert ov["contact_wire.tension_N"] == 22000.0 and ov["span_length_m"] == 58.0
    assert ov["contact_stiffness_N_per_m"] == 60000.0 and ov["presag_m"] == 0.03
    assert ov["dropper_positions_m"] == [5.0, 10.5, 17.0, 23.5, 29.0, 36.5, 43.0, 49.5, 55.0]
    assert table.KEY_TO_PARAM["contact_stiffness_N_per_m"] == "k_contact"
    assert table.KEY_TO_PARAM["time_step_s"] == "dt_internal"


def test_the_c_header_is_the_tables():
    """fmus/native_fmu/catenary_fmu_params.h is written from the table (and hashed into the
    native FMUs' GUID)."""
    from fmus.native_build import NATIVE_FMUS
    assert table.HEADER.read_text() == table.c_header()
    assert table.HEADER in NATIVE_FMUS["catenary"].headers()


def _run(system):
    rec = MemoryRecorder()
    Execution(system, [rec]).run()
    return rec.result()


def _catenary_as(system, **kw):
    return replace(system, components=[replace(c, **kw) if c.name == "catenary" else c
                                       for c in system.components])


def test_same_parameters_in_process_and_through_the_native_fmu_bit_for_bit():
    """200 steps of the small EN 50318 system with non-default tensions, span length, contact
    stiffness, pre-sag and a dropper position: `fmu = "catenary"` and `core = "catenary"`, the
    same parameters, the same numbers bit for bit; and not those of the defaults."""
    from tests.native_fmus import native_fmu
    over = {"simulation.stop_time": 200 * 2.0e-4}
    over.update({f"components.catenary.parameters.{k}": v for k, v in CHANGED.items()})
    system = load_scenario(SMALL, over)
    fmu = _run(_catenary_as(system, fmu=native_fmu("catenary")))
    core = _run(_catenary_as(system, fmu=None, core="catenary"))
    assert len(fmu["time"]) == 201
    for name in fmu:
        assert np.array_equal(fmu[name], core[name]), name
    default = _run(_catenary_as(load_scenario(SMALL, {"simulation.stop_time": 200 * 2.0e-4}),
                                fmu=None, core="catenary"))
    assert not np.array_equal(default["catenary.F_contact"], core["catenary.F_contact"])
    assert np.ptp(core["catenary.F_contact"]) > 1.0


@pytest.mark.parametrize("kind", ["fmu", "core", "corotational"])
def test_unknown_parameter_is_a_named_error(kind):
    from tests.native_fmus import native_fmu
    system = load_scenario(SMALL, {"components.catenary.parameters.contact_wire_tensoin": 2e4})
    comp = {"fmu": {"fmu": native_fmu("catenary")}, "core": {"fmu": None, "core": "catenary"},
            "corotational": {"fmu": None, "core": "catenary_corotational"}}[kind]
    with pytest.raises(ScenarioError, match="'catenary' has no parameter 'contact_wire_tensoin'"
                       ".*contact_wire_tension"):
        _run(_catenary_as(system, **comp))


def test_bad_value_in_process_names_the_parameter():
    """A value the core refuses, reported with the parameter's name (KEY_TO_PARAM), as the
    native FMU reports it."""
    from fmus.slave_base import default_parameters, sibling_loader
    params = {**default_parameters(catenary.SPEC), "contact_wire_tension": -1.0}
    with pytest.raises(ValueError, match="contact_wire_tension"):
        catenary.make_core(sibling_loader("fmus"), params, Path("."))
    with pytest.raises(ValueError, match="'n_spans' = 0 is outside"):
        catenary.make_core(sibling_loader("fmus"), {**params, "n_spans": 0}, Path("."))
    assert not math.isnan(table.BY_NAME["presag"].default)


def test_corotational_fmu_declares_the_table_and_uses_it(tmp_path):
    """The pythonfmu FMU `catenary_corotational` (Python inside, no compiler needed) carries the
    table: its modelDescription declares the native FMU's parameters (formulation defaulting to
    'corotational'), and a non-default span length reaches its core."""
    from fmpy import extract, read_model_description
    from fmpy.simulation import instantiate_fmu
    from fmus.build import build_fmu
    path = build_fmu("catenary_corotational", tmp_path)
    md = read_model_description(str(path))
    declared = [(v.name, v.type, v.unit or "", v.description) for v in md.modelVariables
                if v.causality == "parameter"]
    assert declared == [(p.name, p.kind, p.unit, p.description) for p in table.PARAMETERS]
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert start["formulation"] == "corotational" and float(start["span_length"]) == 60.0
    from fmus.slave_base import default_parameters, sibling_loader
    inputs = {"x_pantograph": 100.0, "F_static": 120.0, "z_head": 0.0, "y_head": 0.0,
              "v_head": 0.0}
    given = {"n_spans": 4, "span_length": 58.0}
    core = catenary_corotational.make_core(
        sibling_loader("fmus"), {**default_parameters(catenary_corotational.SPEC), **given},
        Path("."))
    ref = core.initialize(0.0, inputs)
    assert core.calculated_parameters()["span_length_effective"] == 58.0
    fmu = instantiate_fmu(extract(str(path)), md)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.setInteger([vr["n_spans"]], [4])
        fmu.setReal([vr["span_length"]], [58.0])
        fmu.enterInitializationMode()
        fmu.setReal([vr["x_pantograph"], vr["F_static"]], [100.0, 120.0])
        got = fmu.getReal([vr["z_head_eq"], vr["z_wire"]])
        fmu.exitInitializationMode()
        assert got == [ref["z_head_eq"], ref["z_wire"]]
        # the calculated parameters, readable after initialization (they were a fatal error)
        calc = core.calculated_parameters()
        reals = ["analysis_section_start", "analysis_section_end", "span_length_effective"]
        assert fmu.getReal([vr[n] for n in reals]) == [calc[n] for n in reals]
        assert fmu.getInteger([vr["n_spans_effective"]]) == [calc["n_spans_effective"]] == [4]
    finally:
        fmu.terminate()
        fmu.freeInstance()
    default = catenary_corotational.make_core(
        sibling_loader("fmus"), {**default_parameters(catenary_corotational.SPEC), "n_spans": 4},
        Path("."))
    assert default.initialize(0.0, inputs)["z_wire"] != ref["z_wire"]     # 58 m is not 60 m
