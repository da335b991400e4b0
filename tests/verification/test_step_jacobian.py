"""The step Jacobian of the native FMUs (fmi2GetDirectionalDerivative, fmus/README.md "Step
Jacobian") against an independent derivative of the same step map.

The reference is the step map itself, differentiated by central differences through fmpy: save
the FMU state at t, step with the inputs u +- delta e_j, restore. Where the active set does not
switch (catenary: contact on, droppers taut; checked below) the FMU's tangent-linear derivative
must equal it to the differences' own accuracy (~1e-6 relative); the lumped pantograph's step
is linear in F_contact, z_base and the head forces, so there its derivative equals the response
to any (large) input change to rounding (~1e-10). Analytic: for one sub-step in contact and no
slack dropper, dF_contact/dz_head = k_c / (1 + k_c g) with g = N^T K_eff^-1 N, the wire's
effective compliance at the contact point (N the Hermite shape functions at x_pantograph,
K_eff^-1 through the core's own factor). Also: the derivative does not disturb the state
(rollback repeats a step bit for bit with derivatives asked in between).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.compliance.test_native_fmus import Fmu

CAT_INPUTS = ("x_pantograph", "z_head", "v_head", "y_head", "F_static")
CAT_OUTPUTS = ("F_contact", "z_wire", "y_contact", "z_head_eq", "uplift_support_1",
               "uplift_support_2", "uplift_support_3", "uplift_max_analysis")
# central-difference steps: small enough for the truncation error, large for the rounding
DELTA = {"x_pantograph": 1e-5, "z_head": 1e-6, "v_head": 1e-3, "y_head": 1e-4, "F_static": 1.0}


def _fmu(name: str) -> Fmu:
    from tests.native_fmus import native_fmu
    return Fmu(native_fmu(name))


def jacobian(fmu: Fmu, outputs, inputs) -> np.ndarray:
    """Column by column through fmi2GetDirectionalDerivative (unit seeds)."""
    unk = [fmu.vr[n] for n in outputs]
    kn = [fmu.vr[n] for n in inputs]
    cols = []
    for j in range(len(inputs)):
        seed = [0.0] * len(inputs)
        seed[j] = 1.0
        cols.append(fmu.slave.getDirectionalDerivative(unk, kn, seed))
    return np.array(cols).T


def central_differences(fmu: Fmu, state, t, dt, inputs: dict, outputs, names, delta) -> np.ndarray:
    """d outputs / d inputs of the step from ``state`` by central differences of the step map."""
    cols = []
    for name in names:
        got = []
        for sign in (1.0, -1.0):
            fmu.slave.setFMUstate(state)
            fmu.set(**{**inputs, name: inputs[name] + sign * delta[name]})
            fmu.slave.doStep(t, dt)
            got.append(np.array(fmu.get(*outputs)))
        cols.append((got[0] - got[1]) / (2.0 * delta[name]))
    fmu.slave.setFMUstate(state)
    return np.array(cols).T


def assert_agrees(J, FD, rtol):
    """|J - FD| <= rtol |FD| + a floor at rtol times the row's largest entry (entries of a row
    share units), at least 1e-12 (SI units: a support a span away from the contact moves by
    ~1e-100 m per metre within one step in J, by 0 in FD)."""
    floor = rtol * np.maximum(np.abs(FD).max(axis=1, keepdims=True), 1e-12)
    bad = np.abs(J - FD) > rtol * np.abs(FD) + floor
    assert not bad.any(), f"J:\n{J}\nFD:\n{FD}\nrelative:\n{np.abs(J - FD) / np.abs(FD)}"


def _catenary_in_contact(fmu: Fmu, steps: int, dt: float, x0: float, v: float, suffixes=("",),
                         dx=0.0):
    """Pantograph(s) at x0 (+ dx for the second) moving at v with the head a little above its
    static height: contact on throughout; returns (t, z_head_eq per contact, inputs at t + dt)."""
    s = fmu.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for k, sfx in enumerate(suffixes):
        fmu.set(**{"x_pantograph" + sfx: x0 + k * dx, "F_static" + sfx: 120.0})
    zeq = [fmu.get("z_head_eq" + sfx)[0] for sfx in suffixes]
    for sfx, z in zip(suffixes, zeq):
        fmu.set(**{"z_head" + sfx: z})
    s.exitInitializationMode()

    def inputs(t):
        out = {}
        for k, (sfx, z) in enumerate(zip(suffixes, zeq)):
            out.update({"x_pantograph" + sfx: x0 + k * dx + v * t,
                        "z_head" + sfx: z + 0.004 + 0.002 * math.sin(40.0 * t + k),
                        "v_head" + sfx: 0.0, "y_head" + sfx: 0.01, "F_static" + sfx: 120.0})
        return out
    t = 0.0
    for _ in range(steps):
        fmu.set(**inputs(t + dt))
        s.doStep(t, dt)
        t += dt
    return t, zeq, inputs(t + dt)


@pytest.mark.parametrize("dt_internal", [0.0, 5e-5])
def test_catenary_step_jacobian_equals_central_differences(dt_internal):
    """One step of 0.2 ms (dt_internal 0: one Newmark step; 5e-5: four sub-steps with x and
    z_head interpolated) near the first monitored support, in contact."""
    from models.catenary_fe.model import CatenaryModel
    fmu = _fmu("catenary")
    fmu.set(dt_internal=dt_internal)
    dt = 2e-4
    t, zeq, inp = _catenary_in_contact(fmu, 60, dt, x0=239.0, v=80.0)
    state = fmu.slave.getFMUstate()
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    F, = fmu.get("F_contact")
    J = jacobian(fmu, CAT_OUTPUTS, CAT_INPUTS)
    FD = central_differences(fmu, state, t, dt, inp, CAT_OUTPUTS, CAT_INPUTS, DELTA)
    assert F > 50.0                                      # in contact
    # the active set of this step: the same step in process (same bits as the FMU) has no
    # slack dropper, and the contact force is far from 0 in every perturbed step
    core = CatenaryModel.from_file(None, {"numerics.time_step_s": dt_internal} if dt_internal
                                   else None)
    core.initialize(0.0, {"x_pantograph": 239.0, "F_static": 120.0, "z_head": zeq[0]})
    tt = 0.0
    for _ in range(61):
        tt_next = tt + dt
        core.step(tt, dt, {"x_pantograph": 239.0 + 80.0 * tt_next,
                           "z_head": zeq[0] + 0.004 + 0.002 * math.sin(40.0 * tt_next),
                           "v_head": 0.0, "y_head": 0.01, "F_static": 120.0})
        tt = tt_next
    assert not core.dyn.slack.any()
    assert_agrees(J, FD, 1e-6)
    # the headline entries are there (nonzero) and physical in sign
    c = {n: i for i, n in enumerate(CAT_INPUTS)}
    r = {n: i for i, n in enumerate(CAT_OUTPUTS)}
    assert 0.0 < J[r["F_contact"], c["z_head"]] < 5.0e4          # < k_c: the wire gives way
    assert J[r["z_wire"], c["z_head"]] > 0.0                     # pushed up, the wire rises
    assert J[r["y_contact"], c["y_head"]] == -1.0
    assert abs(J[r["uplift_support_1"], c["z_head"]]) > 1e-6     # the support is 0.1 m away
    assert J[r["uplift_max_analysis"]].tolist() in (J[r["uplift_support_1"]].tolist(),
                                                    J[r["uplift_support_2"]].tolist(),
                                                    J[r["uplift_support_3"]].tolist())
    assert not J[:, c["v_head"]].any() and not J[:, c["F_static"]].any()
    assert not J[r["z_head_eq"]].any()
    fmu.free()


def test_two_pantograph_step_jacobian_equals_central_differences():
    """catenary_2p: both contact points' rows and columns (the second one's ports `_2`)."""
    fmu = _fmu("catenary_2p")
    dt = 2e-4
    sfx = ("", "_2")
    t, _, inp = _catenary_in_contact(fmu, 40, dt, x0=239.0, v=80.0, suffixes=sfx, dx=0.5)
    outputs = [n + s for s in sfx for n in ("F_contact", "z_wire", "y_contact")] + \
        ["uplift_support_1", "uplift_max_analysis"]
    inputs = [n + s for s in sfx for n in ("x_pantograph", "z_head", "y_head")]
    state = fmu.slave.getFMUstate()
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    J = jacobian(fmu, outputs, inputs)
    delta = {n + s: DELTA[n] for s in sfx for n in DELTA}
    FD = central_differences(fmu, state, t, dt, inp, outputs, inputs, delta)
    assert min(fmu.get("F_contact", "F_contact_2")) > 50.0          # both in contact
    assert_agrees(J, FD, 1e-6)
    assert J[3, 4] > 0.0 and J[0, 1] > 0.0         # each contact's own dF/dz_head
    fmu.free()


def test_catenary_contact_force_sensitivity_is_k_over_one_plus_k_g():
    """One Newmark step in contact, droppers taut: dF/dz_head = k_c / (1 + k_c N^T K_eff^-1 N)."""
    from models.catenary_fe.model import CatenaryModel
    core = CatenaryModel.from_file(None)
    kc, h, x0 = core.params.contact_stiffness, 2e-4, 275.3
    o = core.initialize(0.0, {"x_pantograph": x0, "F_static": 120.0})
    zeq, t, x = o["z_head_eq"], 0.0, x0
    for _ in range(20):
        x += 70.0 * h
        core.step(t, h, {"x_pantograph": x, "z_head": zeq + 0.003})
        t += h
    x += 70.0 * h
    o = core.step(t, h, {"x_pantograph": x, "z_head": zeq + 0.003})
    assert o["F_contact"] > 0.0 and not core.dyn.slack.any()
    dF_dz, = core.interface_jacobian(["F_contact"], ["z_head"])[0]
    # N: cubic Hermite shape functions of the contact-wire DOFs (w, theta) at x
    st = core.dyn.stations
    e = int(np.searchsorted(st, x, side="right") - 1)
    he = st[e + 1] - st[e]
    xi = (x - st[e]) / he
    N = np.zeros(core.dyn.n)
    N[4 * e: 4 * e + 2] = (1 - 3 * xi**2 + 2 * xi**3), he * (xi - 2 * xi**2 + xi**3)
    N[4 * e + 4: 4 * e + 6] = (3 * xi**2 - 2 * xi**3), he * (xi**3 - xi**2)
    z = N.copy()
    core.dyn.solve_effective(h, z)
    g = float(N @ z)
    assert 0.0 < g < 1.0 / 5000.0                                   # a compliant, not a soft wire
    assert dF_dz == pytest.approx(kc / (1.0 + kc * g), rel=1e-12)


def test_catenary_derivative_leaves_the_state_alone_and_needs_a_step_after_a_restore():
    """Derivatives asked between steps change nothing: a rollback repeats the step bit for bit;
    after fmi2SetFMUstate the derivative waits for the next step."""
    from fmpy.fmi1 import FMICallException
    fmu = _fmu("catenary")
    dt = 2e-4
    t, _, inp = _catenary_in_contact(fmu, 20, dt, x0=100.0, v=70.0)
    state = fmu.slave.getFMUstate()
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    ref = fmu.get(*CAT_OUTPUTS)
    J1 = jacobian(fmu, CAT_OUTPUTS, CAT_INPUTS)
    jacobian(fmu, CAT_OUTPUTS, CAT_INPUTS)               # cached: asked twice
    fmu.slave.setFMUstate(state)
    with pytest.raises(FMICallException):
        jacobian(fmu, ["F_contact"], ["z_head"])
    assert "no step since the state was set" in fmu.log_text()
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    assert fmu.get(*CAT_OUTPUTS) == ref
    assert np.array_equal(jacobian(fmu, CAT_OUTPUTS, CAT_INPUTS), J1)
    fmu.free()


def test_catenary_derivative_before_the_first_step_is_the_instantaneous_one():
    """After initialization, before any step: the dt -> 0 limit (the penalty spring alone)."""
    fmu = _fmu("catenary")
    s = fmu.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    fmu.set(x_pantograph=250.0, F_static=120.0)
    zeq, = fmu.get("z_head_eq")
    fmu.set(z_head=zeq)
    s.exitInitializationMode()
    J = jacobian(fmu, ["F_contact", "z_wire", "y_contact"], ["z_head", "y_head"])
    assert J.tolist() == [[5.0e4, 0.0], [0.0, 0.0], [0.0, -1.0]]
    fmu.free()


# -- lumped pantograph ----------------------------------------------------------------------------

PANTO_OUT = ("z_head", "v_head", "y_head", "F_static")
PANTO_IN = ("F_contact", "z_base", "phi_base", "y_base", "F_aero_z", "F_em_z", "z_head_eq",
            "F_em_x", "F_aero_z_head")


def _pantograph(variant: str):
    from tests.compliance.test_native_fmus import forcing, init_pantograph
    fmu = _fmu("pantograph_lumped")
    fmu.set(variant=variant)
    init_pantograph(fmu, forcing(0))
    dt = 1e-3
    for i in range(1, 80):
        fmu.set(**forcing(i))
        fmu.slave.doStep((i - 1) * dt, dt)
    return fmu, 79 * dt, dt, {**forcing(80), "F_em_x": 0.0, "F_aero_z_head": 0.0}


@pytest.mark.parametrize("variant", ["two_mass", "three_mass"])
def test_lumped_pantograph_step_jacobian_is_exact(variant):
    """z_head, v_head are linear in F_contact, z_base, F_aero_z, F_em_z: the derivative times a
    large input change is the change of the step's outputs to rounding; y_head (sin phi_base)
    by central differences."""
    fmu, t, dt, inp = _pantograph(variant)
    state = fmu.slave.getFMUstate()
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    y0 = np.array(fmu.get("z_head", "v_head"))
    J = jacobian(fmu, PANTO_OUT, PANTO_IN)
    for name, big in (("F_contact", 300.0), ("z_base", 0.05), ("F_aero_z", 200.0),
                      ("F_em_z", 200.0)):
        fmu.slave.setFMUstate(state)
        fmu.set(**{**inp, name: inp[name] + big})
        fmu.slave.doStep(t, dt)
        dy = np.array(fmu.get("z_head", "v_head")) - y0
        j = PANTO_IN.index(name)
        # to rounding: 1e-10 relative, and the last bits of z_head (~5 m absolute)
        ulps = 4 * np.spacing(np.abs(y0))
        assert (np.abs(J[:2, j] * big - dy) <= 1e-10 * np.abs(dy) + ulps).all(), name
        assert np.abs(dy).max() > 0.0
    FD = central_differences(fmu, state, t, dt, inp, ["y_head"], ["phi_base", "y_base"],
                             {"phi_base": 1e-5, "y_base": 1e-3})
    assert_agrees(J[2:3, 2:4], FD, 1e-6)
    assert not J[:, 6:].any()                # z_head_eq (initialization), F_em_x, aero parts
    assert not J[3].any()                    # F_static is constant
    fmu.free()


def test_lumped_pantograph_fmu_derivative_equals_numpy_model():
    """The native FMU's step Jacobian and the numpy model's (an independent implementation from
    scipy's expm) after the same inputs."""
    from tests.compliance.test_native_fmus import forcing
    from models.pantograph_lumped.lumped import LumpedPantographModel, load_lumped_params
    fmu, t, dt, inp = _pantograph("two_mass")
    fmu.set(**inp)
    fmu.slave.doStep(t, dt)
    J = jacobian(fmu, PANTO_OUT, PANTO_IN)
    ref = LumpedPantographModel(load_lumped_params())
    ref.initialize(0.0, forcing(0))
    for i in range(1, 81):
        ref.step((i - 1) * dt, dt, forcing(i))
    Jref = ref.interface_jacobian(list(PANTO_OUT), list(PANTO_IN))
    assert np.allclose(J, Jref, rtol=1e-9, atol=1e-15)
    fmu.free()


@pytest.mark.parametrize("time_step", [0.0, 2.5e-4])
def test_catenary_step_jacobian_with_slack_droppers_equals_central_differences(time_step):
    """The head pushed 8 cm above its static height: droppers near the contact go slack (their
    corrections enter the tangent pass: the bordered system's dropper rows); in process, the
    C core of the FMU. The perturbed steps keep the slack set (checked)."""
    from models.catenary_fe.model import OUTPUTS, INPUTS, CatenaryModel
    core = CatenaryModel.from_file(None, {"numerics.time_step_s": time_step} if time_step
                                   else None)
    x0, v, dt = 250.0, 80.0, 1e-3
    zeq = core.initialize(0.0, {"x_pantograph": x0, "F_static": 120.0})["z_head_eq"]

    def inputs(t):
        return {"x_pantograph": x0 + v * t, "z_head": zeq + min(0.08, 2.0 * t), "v_head": 0.0,
                "y_head": 0.0, "F_static": 120.0}
    t = 0.0
    for _ in range(60):
        core.step(t, dt, inputs(t + dt))
        t += dt
    state, inp = core.get_state(), inputs(t + dt)
    o = core.step(t, dt, inp)
    slack = core.dyn.slack.copy()
    assert slack.sum() >= 2 and o["F_contact"] > 10.0
    J = core.interface_jacobian(list(OUTPUTS), list(INPUTS))
    cols = []
    for name in INPUTS:
        got = []
        for sign in (1.0, -1.0):
            core.set_state(state)
            out = core.step(t, dt, {**inp, name: inp[name] + sign * DELTA[name]})
            assert (core.dyn.slack == slack).all()
            got.append(np.array([out[n] for n in OUTPUTS]))
        cols.append((got[0] - got[1]) / (2.0 * DELTA[name]))
    assert_agrees(J, np.array(cols).T, 1e-6)
