"""The interface-Jacobian coupling through the pantograph–catenary FMUs (tests/data/
small_en50318.toml, first 0.15 s, 0.4 ms with the catenary sub-stepped at 0.25 ms).

Independent facts: the linearly implicit step (finite-difference Jacobians with rollback) and
the converged fixed-point iteration solve the same implicit coupling equation — the contact
force of the two agrees far below the coupling error itself; the Newton update converges to the
same trajectory; an FMU declaring the step Jacobian (org.pcosim marker) gives the trajectory of
the finite differences to ~1e-6.
"""
from pathlib import Path

import numpy as np
import pytest

from cosim.scenario import load_scenario
from cosim.slaves import declares_step_jacobian, fmu_slave
from tests.conftest import run_recorded

SMALL = Path(__file__).resolve().parents[1] / "data" / "small_en50318.toml"
BASE = {"simulation.stop_time": 0.15, "simulation.dt": 4e-4,
        "components.catenary.parameters.dt_internal": 2.5e-4}
LI_FD = {"algorithm.jacobian.enabled": True, "algorithm.jacobian.source": "fd"}
CONVERGED = {"algorithm.iteration.enabled": True, "algorithm.iteration.max_iterations": 30,
             "algorithm.iteration.rtol": 1e-12, "algorithm.iteration.atol": 1e-12}


def run(overrides):
    r, stats = run_recorded(load_scenario(SMALL, {**BASE, **overrides}))
    return r["catenary.F_contact"], r["pantograph.z_head"], stats


@pytest.fixture(scope="module")
def fd_run():
    return run(LI_FD)


@pytest.mark.slow
def test_linearly_implicit_step_is_the_converged_iteration_through_fmus(fd_run):
    F, z, stats = fd_run
    F_it, z_it, st_it = run(CONVERGED)
    F_gs, _, _ = run({})
    assert st_it.iterations > stats.steps               # the iteration needed its passes
    coupling_effect = np.max(np.abs(F_gs - F_it))       # explicit vs implicit: > 0.1 N
    assert coupling_effect > 0.1
    assert np.max(np.abs(F - F_it)) < 1e-4 * coupling_effect
    assert np.max(np.abs(z - z_it)) < 1e-9              # [m]
    j = stats.jacobian
    assert j["sources"]["catenary"] == "fd" and j["fd_steps"] > 0
    assert j["redo_steps"] == 2 * stats.steps           # pantograph and catenary redo


@pytest.mark.slow
def test_newton_update_through_fmus(fd_run):
    F, _, _ = fd_run
    F_n, _, st = run({**CONVERGED, "algorithm.iteration.update": "newton",
                      "algorithm.jacobian.source": "fd"})
    assert np.max(np.abs(F_n - F)) < 1e-3   # [N]: one Newton update is (nearly) converged
    assert st.jacobian["newton_iterations"] <= 2 * st.steps


@pytest.mark.slow
def test_fmu_step_jacobian_gives_the_fd_trajectory(fd_run):
    """Needs the native FMUs to declare the step Jacobian (the interface-Jacobian contract)."""
    from fmus.build import DEFAULT_OUT
    cat = fmu_slave("catenary", DEFAULT_OUT / "catenary.fmu")
    if not declares_step_jacobian(cat.unzip_dir, cat.md):
        pytest.skip("the catenary FMU does not declare the step Jacobian (org.pcosim marker)")
    F, z, _ = fd_run
    F_j, z_j, st = run({**LI_FD, "algorithm.jacobian.source": "auto"})
    assert st.jacobian["sources"]["catenary"] == "fmu"
    assert np.max(np.abs(F_j - F)) < 1e-6 * np.max(np.abs(F))
    assert np.max(np.abs(z_j - z)) < 1e-9


@pytest.mark.slow
def test_in_process_cores_step_jacobian_gives_the_fd_trajectory():
    """The cores' interface_jacobian (the same C cores in-process) against FD with rollback."""
    from dataclasses import replace
    base = load_scenario(SMALL, {**BASE, "simulation.stop_time": 0.1, **LI_FD})
    cores = replace(base, components=tuple(
        replace(c, fmu=None, core=Path(c.fmu).stem) if c.name in ("catenary", "pantograph")
        else c for c in base.components))
    r_fd, _ = run_recorded(cores)
    auto = replace(cores, algorithm=replace(cores.algorithm, jacobian=replace(
        cores.algorithm.jacobian, source="auto")))
    r_core, st = run_recorded(auto)
    assert st.jacobian["sources"] == {"pantograph": "core", "catenary": "core"}
    F = r_fd["catenary.F_contact"]
    assert np.max(np.abs(r_core["catenary.F_contact"] - F)) < 1e-6 * np.max(np.abs(F))


@pytest.mark.slow
def test_a_multi_rate_component_outside_the_loop_changes_nothing(fd_run):
    """The vehicle (perfect track: x = x0 + v t, z_base constant) feeds the loop from outside
    it; stepped every 10th step with its outputs interpolated, the loop sees the same inputs to
    round-off, so the coupled run is the single-rate one."""
    F, z, _ = fd_run
    F_m, z_m, stats = run({**LI_FD, "components.vehicle.step_multiple": 10})
    assert stats.steps == len(F) - 1
    assert np.max(np.abs(F_m - F)) < 1e-6 * np.max(np.abs(F))
    assert np.max(np.abs(z_m - z)) < 1e-9   # [m]
