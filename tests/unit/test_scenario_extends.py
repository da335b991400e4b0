"""Scenario variants: `extends` lays a file over its base, `remove_components` drops a component
with everything that names it."""
from dataclasses import asdict

import pytest

from cosim.errors import ScenarioError
from cosim.scenario import load_scenario
from tests.conftest import ROOT

SCEN = ROOT / "scenarios"


def _without(d, *keys):
    return {k: v for k, v in d.items() if k not in keys}


def test_no_aero_variant_is_the_base_without_the_aero_component():
    base, var = load_scenario(SCEN / "seed_160kmh.toml"), load_scenario(SCEN / "seed_160kmh_no_aero.toml")
    assert var.name == "seed_160kmh_no_aero"
    assert [c.name for c in var.components] == [c.name for c in base.components if c.name != "aero"]
    kept = [c for c in base.connections if "aero" not in (c.src, c.dst)]
    assert list(var.connections) == kept and len(kept) == len(base.connections) - 2   # v_train, forces
    assert var.algorithm.order == tuple(o for o in base.algorithm.order if o != "aero")
    assert var.record == tuple(r for r in base.record if not r.startswith("aero."))
    assert var.simulation == base.simulation
    assert _without(var.extras["report"], "title", "characteristics") == \
        _without(base.extras["report"], "title", "characteristics")
    assert not var.extras["report"]["characteristics"]


def test_parameters_merge_key_by_key():
    base = load_scenario(SCEN / "seed_160kmh.toml").component("vehicle")
    var = load_scenario(SCEN / "seed_160kmh_no_track.toml").component("vehicle")
    assert var.parameters == {**base.parameters, "track_quality": "custom", "A_custom": 0.0}
    assert asdict(var) | {"parameters": None} == asdict(base) | {"parameters": None}


def _write(path, text):
    path.write_text(text)
    return path


def test_extends_errors_name_the_file(tmp_path):
    _write(tmp_path / "a.toml", 'extends = "b.toml"\n')
    _write(tmp_path / "b.toml", 'extends = "a.toml"\n')
    with pytest.raises(ScenarioError, match=r"a\.toml: 'extends' = 'b\.toml'|b\.toml: 'extends' = 'a\.toml'.*cycle"):
        load_scenario(tmp_path / "a.toml")
    _write(tmp_path / "c.toml", f'extends = "{SCEN / "seed_160kmh.toml"}"\nremove_components = ["aer"]\n')
    with pytest.raises(ScenarioError, match=r"c\.toml: 'remove_components': seed_160kmh\.toml has no "
                                            r"component 'aer' \(did you mean 'aero'"):
        load_scenario(tmp_path / "c.toml")
    _write(tmp_path / "d.toml", 'remove_components = ["aero"]\n')
    with pytest.raises(ScenarioError, match=r"d\.toml: 'remove_components' needs 'extends'"):
        load_scenario(tmp_path / "d.toml")
    _write(tmp_path / "e.toml", 'extends = "missing.toml"\n')
    with pytest.raises(ScenarioError, match=r"scenario file not found: .*missing\.toml"):
        load_scenario(tmp_path / "e.toml")
    _write(tmp_path / "f.toml", f'extends = "{SCEN / "seed_160kmh.toml"}"\n[simulaton]\ndt = 1e-3\n')
    with pytest.raises(ScenarioError, match=r"f\.toml: unknown key 'simulaton'"):
        load_scenario(tmp_path / "f.toml")


def test_fmu_paths_of_the_base_stay_relative_to_the_base(tmp_path):
    (tmp_path / "base").mkdir()
    (tmp_path / "variant").mkdir()
    _write(tmp_path / "base" / "base.toml",
           '[components.a]\nfmu = "fmus/a.fmu"\n[components.b]\ncore = "oscillator_mass"\n')
    _write(tmp_path / "variant" / "v.toml", 'extends = "../base/base.toml"\n'
           '[components.b]\nparameters = { k1 = 2.0 }\n')
    system = load_scenario(tmp_path / "variant" / "v.toml")
    assert system.component("a").fmu == (tmp_path / "base" / "fmus" / "a.fmu").resolve()
    assert system.component("b").parameters == {"k1": 2.0} and system.name == "v"


def test_a_study_run_identity_covers_the_base_file(tmp_path):
    from pcosim.study import run_id, run_identity
    base = _write(tmp_path / "base.toml", '[components.a]\ncore = "oscillator_mass"\n')
    var = _write(tmp_path / "v.toml", 'extends = "base.toml"\n')
    system = load_scenario(var)
    before = run_id(run_identity(var, {}, system))
    base.write_text(base.read_text() + 'parameters = { k1 = 2.0 }\n')
    assert run_id(run_identity(var, {}, load_scenario(var))) != before


def test_removing_a_component_drops_the_power_bonds_that_name_it(tmp_path):
    base = _write(tmp_path / "base.toml", (SCEN / "seed_160kmh.toml").read_text().replace(
        "[algorithm]", "[algorithm]\npower_bonds = [{force = \"catenary.F_contact\", "
        "velocity = \"pantograph.v_head\"}, {force = \"aero.F_aero_z\", "
        "velocity = \"pantograph.v_head\"}]", 1).replace('"../', f'"{SCEN.parent}/'))
    kept = load_scenario(_write(tmp_path / "var.toml", 'extends = "base.toml"\n'))
    assert len(kept.algorithm.power_bonds) == 2
    var = load_scenario(_write(tmp_path / "var2.toml", 'extends = "base.toml"\n'
                               'remove_components = ["aero"]\n'))
    assert [(b.force, b.velocity) for b in var.algorithm.power_bonds] == \
        [("catenary.F_contact", "pantograph.v_head")]
