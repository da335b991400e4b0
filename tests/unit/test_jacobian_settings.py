"""The interface-Jacobian coupling's settings (cosim/system.py Jacobian, iteration.update): the
scenario keys, their checks, the SSP round trip; the loop the connection graph defines; what
the step controller refuses before the run."""
from pathlib import Path

import pytest

from cosim.errors import ScenarioError
from cosim.execution import Execution
from cosim.interface_jacobian import coupling_cycles
from cosim.plan import build_plan
from cosim.scenario import load_scenario
from cosim.system import Jacobian
from tests.unit.scripted_slaves import Script, system_of

DEMO = Path(__file__).resolve().parents[2] / "scenarios" / "demo_oscillator.toml"
ON = {"algorithm.jacobian.enabled": True}


def test_defaults_are_off_and_the_keys_load():
    assert load_scenario(DEMO).algorithm.jacobian == Jacobian()
    alg = load_scenario(DEMO, {**ON, "algorithm.jacobian.source": "fd",
                               "algorithm.jacobian.refresh_every": 5,
                               "algorithm.jacobian.fd_step": 1e-7}).algorithm
    assert alg.jacobian == Jacobian(True, "fd", 5, 1e-7)
    newton = load_scenario(DEMO, {"algorithm.iteration.enabled": True,
                                  "algorithm.iteration.update": "newton"}).algorithm
    assert newton.iteration.update == "newton" and not newton.jacobian.enabled


@pytest.mark.parametrize("overrides,message", [
    ({**ON, "algorithm.jacobian.sourc": "fd"}, "unknown key 'algorithm.jacobian.sourc'.*source"),
    ({**ON, "algorithm.jacobian.source": "fmus"}, "'algorithm.jacobian.source' = 'fmus'.*fmu"),
    ({**ON, "algorithm.jacobian.corrector": "linear"}, "unknown key 'algorithm.jacobian.corr"),
    ({**ON, "algorithm.jacobian.refresh_every": 0}, "jacobian.refresh_every' must be >= 1"),
    ({**ON, "algorithm.jacobian.fd_step": 0.0}, "jacobian.fd_step' must be > 0"),
    ({"algorithm.iteration.update": "newtonian"}, "'algorithm.iteration.update'.*newton"),
    ({**ON, "algorithm.iteration.enabled": True},
     "iteration is then a Newton one.*update' = \"newton\""),
])
def test_bad_settings_are_named(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(DEMO, overrides)


def test_settings_survive_ssp_export_and_import(tmp_path):
    from cosim.ssp import export_ssp, load_ssp
    system = load_scenario(DEMO, {**ON, "algorithm.jacobian.source": "fd",
                                  "algorithm.jacobian.refresh_every": 3,
                                  "algorithm.jacobian.fd_step": 2e-7,
                                  "algorithm.jacobian.end_value": ["mass", "coupling"]})
    back = load_ssp(export_ssp(system, tmp_path / "j.ssp"))
    assert back.algorithm.jacobian == system.algorithm.jacobian
    newton = load_scenario(DEMO, {"algorithm.iteration.enabled": True,
                                  "algorithm.iteration.update": "newton"})
    assert load_ssp(export_ssp(newton, tmp_path / "n.ssp")).algorithm.iteration.update == \
        "newton"


def test_the_loop_is_the_strongly_connected_part_of_the_connection_graph():
    """a -> b <-> c -> d: only b and c form a cycle; a and d are outside the loop."""
    scripts = {"a": Script(), "b": Script(inputs=("u", "w")), "c": Script(inputs=("u",)),
               "d": Script(inputs=("u",))}
    system, slaves = system_of(scripts, [("a.y", "b.u"), ("c.y", "b.w"), ("b.y", "c.u"),
                                         ("c.y", "d.u")])
    plan = build_plan(system, slaves)
    assert coupling_cycles(plan) == [[1, 2]]
    assert Execution(system, [], slaves=slaves, build_missing=False).controller.ij is None
    system2, slaves2 = system_of(scripts, [("a.y", "b.u"), ("c.y", "b.w"), ("b.y", "c.u"),
                                           ("c.y", "d.u")], jacobian=Jacobian(enabled=True))
    ij = Execution(system2, [], slaves=slaves2, build_missing=False).controller.ij
    assert sorted(plan.producer(j) for j in ij.loop) == ["b.y", "c.y"]
    assert ij.slaves == [1, 2]


def test_multi_rate_is_refused_in_the_loop_and_served_outside_it():
    """a -> b <-> c: a multi-rate a (outside the loop) runs; a multi-rate b is named."""
    scripts = {"a": Script(), "b": Script(inputs=("u", "w")), "c": Script(inputs=("u",))}
    links = [("a.y", "b.u"), ("c.y", "b.w"), ("b.y", "c.u")]
    system, slaves = system_of(scripts, links, multiples={"a": 2},
                               jacobian=Jacobian(enabled=True, source="fd"))
    stats = Execution(system, [], slaves=slaves, build_missing=False).run()
    assert stats.steps == 20 and stats.jacobian["redo_steps"] == 2 * 20   # b and c, not a
    system, slaves = system_of(scripts, links, multiples={"b": 2},
                               jacobian=Jacobian(enabled=True, source="fd"))
    with pytest.raises(ScenarioError, match="component 'b' is multi-rate"):
        Execution(system, [], slaves=slaves, build_missing=False)
    assert load_scenario(DEMO, {**ON, "components.mass.step_multiple": 2})   # loads; the run
    # refuses it (the loop is known once the FMUs' variables are)


def test_a_system_without_a_loop_is_refused():
    system, slaves = system_of({"a": Script(), "b": Script(inputs=("u",))}, [("a.y", "b.u")],
                               jacobian=Jacobian(enabled=True))
    with pytest.raises(ScenarioError, match="needs a coupling loop"):
        Execution(system, [], slaves=slaves, build_missing=False)


def test_a_loop_component_that_cannot_roll_back_is_named_before_the_run():
    scripts = {"a": Script(inputs=("u",)), "b": Script(inputs=("u",), can_rollback=False)}
    system, slaves = system_of(scripts, [("a.y", "b.u"), ("b.y", "a.u")],
                               jacobian=Jacobian(enabled=True, source="fd"))
    with pytest.raises(ScenarioError, match="'b' of the coupling loop cannot roll back"):
        Execution(system, [], slaves=slaves, build_missing=False)


def test_end_value_components_hold_their_loop_inputs_at_the_end_value():
    """Extrapolation 1: the trapezoid mean (w = 1/2) except for the inputs of the named
    components (w = 1); unknown names are refused."""
    scripts = {"a": Script(inputs=("u",)), "b": Script(inputs=("u",))}
    links = [("a.y", "b.u"), ("b.y", "a.u")]
    system, slaves = system_of(scripts, links, extrapolation=1,
                               jacobian=Jacobian(enabled=True, end_value=("b",)))
    ij = Execution(system, [], slaves=slaves, build_missing=False).controller.ij
    w = {ij.plan.producer(j): float(x) for j, x in zip(ij.loop, ij.w)}
    assert w == {"a.y": 1.0, "b.y": 0.5}   # a.y feeds b (end value), b.y feeds a (mean)
    with pytest.raises(ScenarioError, match="end_value' names unknown component 'pump'"):
        load_scenario(DEMO, {**ON, "algorithm.jacobian.end_value": ["pump"]})
    loaded = load_scenario(DEMO, {**ON, "algorithm.jacobian.end_value": ["mass"]})
    assert loaded.algorithm.jacobian.end_value == ("mass",)


def test_compare_rows_of_the_linearly_implicit_step_and_the_substep():
    from pcosim.compare import algorithm_runs, label, with_substep
    runs = algorithm_runs((8e-4, 4e-4), jacobian=("fd", "fmu"), jacobian_refresh=4,
                          extrapolations=(0, 1), jacobian_end_value=("catenary",))
    assert len(runs) == 8
    assert {label(r) for r in runs} == {
        f"GS ext{e} lin.-implicit {s} every 4" + (" end:catenary" if e else "")
        for s in ("fd", "fmu") for e in (0, 1)}
    assert all(r["algorithm.jacobian.enabled"] and r["algorithm.jacobian.refresh_every"] == 4
               for r in runs)
    assert all(("algorithm.jacobian.end_value" in r) == (r["algorithm.extrapolation"] == 1)
               for r in runs)
    sub = with_substep(runs, ("catenary", "dt_internal", 5e-4))
    key = "components.catenary.parameters.dt_internal"
    assert [r.get(key) for r in sub] == [5e-4 if r["simulation.dt"] > 5e-4 else None
                                         for r in runs]
