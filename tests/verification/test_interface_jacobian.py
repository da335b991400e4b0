"""Interface-Jacobian coupling (cosim/interface_jacobian.py) on the split two-mass oscillator.

Known independently:
- the halves are linear, so the linear coupling equation of one step is exact: one predictor,
  one solve and one redo give the fixed point of the iterated step (converged fixed-point
  iteration, the engine's other implementation) to round-off, whatever the ordering (Jacobi or
  Gauss–Seidel predictor) and however often the (constant) Jacobian is refreshed;
- the implicit coupling holds the inputs at the end value (extrapolation 0: first order) or at
  the trapezoid mean (otherwise: second order) — observed against the exact monolithic solution;
- with a stiff coupling spring (kc = 2e5 N/m) at 5 ms Jacobi and Gauss–Seidel diverge and so
  does the fixed-point iteration; the implicit step is stable and the Newton update converges;
- the step Jacobian the hand-written test FMU jacobian2 returns (its own tangent recurrence)
  equals a finite difference of its step map taken through fmpy, and the master's FD Jacobian;
  an FMU that lacks the org.pcosim marker is differentiated by finite differences.
"""
from dataclasses import replace

import numpy as np
import pytest

from cosim.errors import ScenarioError
from cosim.execution import Execution
from cosim.observers import MemoryRecorder
from cosim.system import (Algorithm, Component, Connection, Iteration, Jacobian, Simulation,
                          SystemDescription)
from models.oscillator.model import OscillatorParams, monolithic_solution
from tests.conftest import demo_system, run_recorded
from tests.thirdparty_fmus.fixtures import thirdparty_fmus  # noqa: F401 (fixture)

CONVERGED = Iteration(enabled=True, max_iterations=60, rtol=1e-14, atol=1e-15)
AMPLITUDE = 0.1   # m, initial x1 of the demo oscillator


def oscillator(ext=0, algorithm="jacobi", jacobian=None, iteration=None, dt=1e-3,
               stop_time=0.5, kc=None):
    s = demo_system(None, dt=dt, stop_time=stop_time, extrapolation=ext, algorithm=algorithm)
    if kc is not None:
        s = replace(s, components=tuple(replace(c, parameters={"kc": kc})
                                        if c.name == "coupling" else c for c in s.components))
    alg = s.algorithm
    if jacobian is not None:
        alg = replace(alg, jacobian=jacobian)
    if iteration is not None:
        alg = replace(alg, iteration=iteration)
    r, stats = run_recorded(replace(s, algorithm=alg))
    p = OscillatorParams.from_file(overrides={"kc_N_per_m": kc} if kc else None)
    exact = monolithic_solution(p, r["time"])
    return r, stats, float(np.max(np.abs(r["mass.x1"] - exact["x1"])))


@pytest.mark.parametrize("ext", [0, 1])
def test_linearly_implicit_step_is_the_converged_iteration(ext):
    ref, st_it, _ = oscillator(ext, iteration=CONVERGED)
    assert st_it.iterations > 1000   # (the iteration needed several passes per step)
    for alg, jac in (("jacobi", Jacobian(enabled=True, source="fd")),
                     ("gauss-seidel", Jacobian(enabled=True, source="fd")),
                     ("jacobi", Jacobian(enabled=True, source="fd", refresh_every=25))):
        r, st, _ = oscillator(ext, alg, jac)
        assert np.max(np.abs(r["mass.x1"] - ref["mass.x1"])) < 1e-10 * AMPLITUDE
        assert np.max(np.abs(r["coupling.Fc"] - ref["coupling.Fc"])) < 1e-8
        j = st.jacobian
        assert j["loop_variables"] == 3 and j["sources"] == {"mass": "fd", "coupling": "fd"}
        assert j["redo_steps"] == 2 * st.steps            # both halves redo every step
        n_eval = -(-st.steps // jac.refresh_every)
        assert j["evaluations"] == n_eval and j["fd_steps"] == 3 * n_eval   # 1 + 2 inputs


@pytest.mark.parametrize("ext,order", [(0, 1.0), (2, 2.0)])
def test_observed_order_of_the_linearly_implicit_step(ext, order):
    dts = (2e-3, 1e-3, 5e-4)
    errors = [oscillator(ext, jacobian=Jacobian(enabled=True, source="fd"), dt=dt)[2]
              for dt in dts]
    assert np.polyfit(np.log(dts), np.log(errors), 1)[0] == pytest.approx(order, abs=0.1)


def diverges(**kw) -> bool:
    """The run ends in non-finite values (a named error) or far off the exact solution."""
    from cosim.errors import SlaveError
    try:
        _, _, err = oscillator(**kw)
    except SlaveError as exc:
        assert "not finite" in str(exc)
        return True
    return err > 10 * AMPLITUDE


STIFF = dict(ext=1, kc=2.0e5, dt=5e-3, stop_time=1.0)


def test_stiff_coupling_explicit_diverges_implicit_is_stable():
    """kc = 2e5 N/m at dt = 5 ms (half the period of the coupling mode): Jacobi and
    Gauss–Seidel diverge; the implicit (trapezoidal) coupling stays bounded over 1 s (the
    coupling mode is not resolved at this step, so its phase is lost, not its amplitude)."""
    assert diverges(algorithm="jacobi", **STIFF)
    assert diverges(algorithm="gauss-seidel", **STIFF)
    r, st, err = oscillator(jacobian=Jacobian(enabled=True, source="fd"), **STIFF)
    assert np.all(np.isfinite(r["mass.x1"]))
    assert np.max(np.abs(r["mass.x1"])) <= 1.2 * AMPLITUDE
    assert err < 2 * AMPLITUDE


def test_newton_converges_where_the_fixed_point_iteration_diverges():
    assert diverges(iteration=Iteration(enabled=True, max_iterations=30), **STIFF)
    newton = Iteration(enabled=True, max_iterations=10, rtol=1e-12, atol=1e-14,
                       update="newton")
    r_n, st, _ = oscillator(iteration=newton, **STIFF)
    r_li, _, _ = oscillator(jacobian=Jacobian(enabled=True, source="fd"), **STIFF)
    # linear halves: Newton's first update is exact up to the FD Jacobian's round-off (large
    # here: kc = 2e5), so its result is the implicit step's
    assert np.max(np.abs(r_n["mass.x1"] - r_li["mass.x1"])) < 1e-6 * AMPLITUDE
    # converged in one or two updates per step (the FD round-off may ask for the second),
    # far below max_iterations
    assert st.jacobian["newton_iterations"] <= st.steps


# -- through the hand-written FMU with its own step Jacobian --------------------------------
HALVES = dict(m1=1.0, k1=100.0, c1=0.5, m2=2.0, k2=50.0, c2=0.2, kc=400.0, cc=1.0)


def fmu_system(fmu, jacobian=None, iteration=None, ext=1, dt=1e-3, stop_time=0.3):
    h = HALVES
    comps = (Component("mass", fmu=fmu, parameters={"m": h["m1"], "k": h["k1"], "c": h["c1"],
                                                    "x0": 0.1}),
             Component("coupling", fmu=fmu, parameters={"m": h["m2"], "k": h["k2"],
                                                        "c": h["c2"], "kc": h["kc"],
                                                        "cc": h["cc"]}))
    conns = (Connection("mass", "x", "coupling", "x_in"),
             Connection("mass", "v", "coupling", "v_in"),
             Connection("coupling", "F_c", "mass", "F_ext"))
    alg = Algorithm(extrapolation=ext, jacobian=jacobian or Jacobian(),
                    iteration=iteration or Iteration())
    return SystemDescription("split_oscillator_fmus", comps, conns,
                             Simulation(stop_time=stop_time, dt=dt), alg,
                             record=("mass.x", "coupling.x", "coupling.F_c"))


def run_fmus(system):
    rec = MemoryRecorder()
    stats = Execution(system, [rec]).run()
    return rec.result(), stats


def test_fmu_step_jacobian_equals_a_finite_difference_of_its_step(thirdparty_fmus):
    """Through fmpy alone: the FMU's derivative after a step vs (Y(u + δ) − Y(u − δ)) / 2δ from
    the saved state (the model is linear: agreement to round-off)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    path = str(thirdparty_fmus["jacobian2"])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="j")
    fmu.instantiate()
    fmu.setReal([vr[n] for n in ("m", "k", "c", "kc", "cc", "x0")],
                [2.0, 50.0, 0.2, 400.0, 1.0, 0.05])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    outs = [vr[n] for n in ("x", "v", "F_c")]
    ins = [vr[n] for n in ("F_ext", "x_in", "v_in")]
    u0 = np.array([3.0, 0.02, -0.1])
    # before the first step: the instantaneous derivative (only F_c feeds through)
    assert fmu.getDirectionalDerivative(outs, [vr["x_in"]], [1.0]) == \
        pytest.approx([0.0, 0.0, -400.0])
    h = 2e-3
    fmu.setReal(ins, list(u0))
    fmu.doStep(0.0, h)
    state = fmu.getFMUstate()
    fmu.setReal(ins, list(u0))
    fmu.doStep(h, h)
    jac = np.array([fmu.getDirectionalDerivative(outs, [i], [1.0]) for i in ins]).T
    fd = np.zeros((3, 3))
    for j in range(3):
        ys = []
        for sign in (1.0, -1.0):
            fmu.setFMUstate(state)
            u = u0.copy()
            u[j] += sign * 1e-4
            fmu.setReal(ins, list(u))
            fmu.doStep(h, h)
            ys.append(np.array(fmu.getReal(outs)))
        fd[:, j] = (ys[0] - ys[1]) / 2e-4
    assert np.allclose(jac, fd, rtol=1e-7, atol=1e-9 * np.abs(fd).max())
    # dF_c/dx_in = kc (dx/dx_in - 1) + cc dv/dx_in
    assert jac[2, 1] == pytest.approx(400.0 * (jac[0, 1] - 1.0) + 1.0 * jac[1, 1])
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


def test_fmu_and_fd_jacobians_give_the_same_coupling(thirdparty_fmus):
    fmu = thirdparty_fmus["jacobian2"]
    r_fmu, st_fmu = run_fmus(fmu_system(fmu, Jacobian(enabled=True, source="auto")))
    r_fd, st_fd = run_fmus(fmu_system(fmu, Jacobian(enabled=True, source="fd")))
    r_it, _ = run_fmus(fmu_system(fmu, iteration=CONVERGED))
    assert st_fmu.jacobian["sources"] == {"mass": "fmu", "coupling": "fmu"}
    assert st_fmu.jacobian["fd_steps"] == 0
    assert st_fmu.jacobian["derivative_calls"] == 3 * st_fmu.steps   # one per loop input
    assert st_fd.jacobian["derivative_calls"] == 0
    for name in ("mass.x", "coupling.F_c"):
        scale = np.abs(r_it[name]).max()
        assert np.max(np.abs(r_fmu[name] - r_fd[name])) < 1e-10 * scale
        assert np.max(np.abs(r_fmu[name] - r_it[name])) < 1e-10 * scale


def test_without_the_marker_the_derivative_is_not_taken_for_a_step_jacobian(thirdparty_fmus):
    fmu = thirdparty_fmus["nomarker2"]
    _, st = run_fmus(fmu_system(fmu, Jacobian(enabled=True, source="auto"), stop_time=0.02))
    assert st.jacobian["sources"] == {"mass": "fd", "coupling": "fd"}
    with pytest.raises(ScenarioError, match="'mass' provides no step Jacobian"):
        run_fmus(fmu_system(fmu, Jacobian(enabled=True, source="fmu"), stop_time=0.02))


def test_separate_process_forwards_the_derivative(thirdparty_fmus):
    fmu = thirdparty_fmus["jacobian2"]
    s = fmu_system(fmu, Jacobian(enabled=True, source="fmu"), stop_time=0.05)
    r_same, _ = run_fmus(s)
    s = replace(s, components=tuple(replace(c, process="separate") for c in s.components))
    r_sep, st = run_fmus(s)
    assert st.separate_process == ["mass", "coupling"]
    assert st.jacobian["derivative_calls"] > 0
    assert np.array_equal(r_same["mass.x"], r_sep["mass.x"])
