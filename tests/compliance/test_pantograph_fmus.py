"""The pantograph FMUs: fmpy validation, same numbers as the cores, FMU state round trip, the
initialization ports, and the swap (one coupling loop, either FMU)."""

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description                               # noqa: E402
from fmpy.validation import validate_fmu                              # noqa: E402

from fmus import pantograph_lumped, pantograph_mb                     # noqa: E402
from tests.native_fmus import project_fmu                             # noqa: E402

WRAPPERS = {"pantograph_mb": pantograph_mb, "pantograph_lumped": pantograph_lumped}


@pytest.fixture(scope="module")
def fmu_paths(tmp_path_factory):
    out = tmp_path_factory.mktemp("pantograph_fmus")
    return {name: project_fmu(name, out) for name in WRAPPERS}


def _slave(kind, name, fmu_paths):
    from cosim.slaves import CoreSlave, FmuSlave
    sl = FmuSlave(f"{name}_{kind}", fmu_paths[name]) if kind == "fmu" else CoreSlave(
        f"{name}_{kind}", name)
    sl.instantiate(0.0)
    return sl


def _get(sl, names):
    vrs = sl.real_vrs(names)
    return sl.get_real(vrs, np.zeros(len(names)))


def _set(sl, values: dict):
    sl.set_real(sl.real_vrs(list(values)), np.array(list(values.values()), float))


def _force(t):
    return 100.0 + 20.0 * np.sin(2 * np.pi * 2.0 * t)


def _coupled_run(sl, k=5.0e4, dt=1e-4, n=1000, lift=1e-3):
    """Gauss-Seidel, pantograph first, penalty wire k; initialization loop of models/README.md
    (F_static -> z_head_eq), then the wire rises by ``lift`` at t = 5 ms."""
    sl.enter_init()
    F_static = _get(sl, ["F_static"])[0]
    z_wire = 5.3
    _set(sl, {"z_head_eq": z_wire + F_static / k})
    z = _get(sl, ["z_head"])[0]
    sl.exit_init()
    F = k * (z - z_wire)
    forces = []
    for i in range(n):
        _set(sl, {"F_contact": F})
        assert sl.do_step(i * dt, dt)
        z = _get(sl, ["z_head"])[0]
        zw = z_wire + (lift if (i + 1) * dt >= 5e-3 else 0.0)
        F = max(0.0, k * (z - zw))
        forces.append(F)
    return F_static, np.array(forces)


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_fmu_validates_and_documents_every_variable(fmu_paths, name):
    assert validate_fmu(str(fmu_paths[name])) == []
    md = read_model_description(str(fmu_paths[name]))
    names = [v.name for v in md.modelVariables]
    for port in ("F_contact", "z_base", "phi_base", "y_base", "F_em_z", "F_aero_z",
                 "F_aero_z_upper_arm", "z_head_eq", "z_head", "v_head", "y_head", "F_static"):
        assert port in names
    assert all(v.description for v in md.modelVariables)


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_fmu_matches_core_and_state_round_trips(fmu_paths, name):
    """Through the master's slave interface: the FMU and the in-process core (same wrapper)
    give the same numbers bit for bit over 300 coupled steps; then get state / 10 steps /
    set state / the same 10 steps again: identical."""
    runs = {}
    for kind in ("fmu", "core"):
        sl = _slave(kind, name, fmu_paths)
        try:
            F_static, forces = _coupled_run(sl, n=300)
            state = sl.get_state()
            first, again = [], []
            for rec in (first, again):
                if rec is again:
                    sl.set_state(state)
                for i in range(300, 310):
                    _set(sl, {"F_contact": _force(i * 1e-4)})
                    sl.do_step(i * 1e-4, 1e-4)
                    rec.append(tuple(_get(sl, ["z_head", "v_head"])))
            assert again == first
            runs[kind] = (F_static, forces, first)
        finally:
            sl.terminate()
    assert runs["fmu"][0] == runs["core"][0]
    assert np.array_equal(runs["fmu"][1], runs["core"][1])
    assert runs["fmu"][2] == runs["core"][2]


def test_swap_one_coupling_loop_either_fmu(fmu_paths):
    """The same coupling loop (penalty wire 50 kN/m, 0.1 ms, the wire rising 1 mm at 5 ms) with
    either FMU: both start on the wire at exactly their static force (initialization ports);
    the lift drops the force by k x 1 mm = 50 N at once, the head follows and the contact mode
    (~11-13 Hz, lightly damped) oscillates about the static force: the force never falls below
    that first drop (the pantograph only pushes back), stays below 2 F_static, and its mean
    over 0.3 s is within 6 % of F_static (frames nearly neutral; friction band 7.5 N (mb))."""
    for name in WRAPPERS:
        sl = _slave("fmu", name, fmu_paths)
        try:
            F_static, forces = _coupled_run(sl, n=3000)
        finally:
            sl.terminate()
        assert forces[0] == pytest.approx(F_static, abs=1e-3), name
        assert np.all(np.isfinite(forces)), name
        assert forces.min() >= F_static - 50.0 - 1e-6, name
        assert forces.min() < F_static - 49.0, name             # the lift was felt
        assert forces.max() < 2 * F_static, name
        assert np.mean(forces[50:]) == pytest.approx(F_static, rel=0.06), name
