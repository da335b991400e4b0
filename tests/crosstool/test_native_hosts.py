"""The native FMUs (C, no Python inside) give the same numbers in three FMI hosts.

- the project's plain C host (tests/crosstool/c_host/fmi2_host.c) run with an EMPTY environment
  (``env -i``: no PATH, no Python anywhere in reach): the native pantograph and catenary coupled
  at x = 250 m (the host's one-pass initialization, then the head under a 30 N aerodynamic load),
  and the whole EN 50318 system of three native FMUs (the rigid vehicle carrying the pantograph
  along the catenary at 250 km/h);
- fmpy in this process, call for call the C host's algorithm (tests/crosstool/test_c_host.py);
- libcosim (libcosimpy) on the SSP export of the EN 50318 case at 250 km/h with the native FMUs
  (shortened: from x = 200 m, 0.3 s), against our master's Jacobi run of the same system.

The hosts call the same C code with the same inputs in the same order, so the numbers must be the
same bits.
"""
from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from fmus.native_build import NATIVE_FMUS
from tests.conftest import ROOT, run_recorded
from tests.crosstool.test_c_host import (Run, by_name_connections, c_host,  # noqa: F401
                                         run_c_host, run_fmpy, unpack)

pytestmark = [pytest.mark.skipif(not sys.platform.startswith("linux"), reason="linux64 only"),
              pytest.mark.skipif("catenary" not in NATIVE_FMUS, reason="catenary glue missing")]


@pytest.fixture(scope="module")
def native() -> dict[str, Path]:
    from tests.native_fmus import native_fmu
    return {n: native_fmu(n) for n in ("catenary", "pantograph_lumped", "vehicle_rigid")}


def _coupled_run(native, tmp_path, steps=400) -> Run:
    fmus = {"pantograph": unpack(native["pantograph_lumped"], tmp_path / "p"),
            "catenary": unpack(native["catenary"], tmp_path / "c")}
    return Run(fmus=fmus,
               sets=[("catenary", "x_pantograph", 250.0), ("pantograph", "F_aero_z", 30.0)],
               connections=by_name_connections(fmus),
               outputs=[("catenary", "F_contact"), ("catenary", "z_wire"),
                        ("pantograph", "z_head"), ("pantograph", "v_head"),
                        ("catenary", "uplift_support_1")],
               dt=2e-4, steps=steps)


def test_native_pair_in_c_host_with_empty_environment_equals_fmpy(
        c_host, native, tmp_path):  # noqa: F811
    run = _coupled_run(native, tmp_path)
    res = run_c_host(c_host, run, tmp_path / "host", env={})
    assert res.rc == 0, res.stderr
    assert "LOG [error]" not in res.stderr
    ref = run_fmpy(run)
    assert res.rows.shape == ref.shape
    assert np.array_equal(res.rows, ref)          # %.17g round-trips: the same bits
    F, z_head = ref[:, 1], ref[:, 3]
    assert np.ptp(F) > 10.0 and F.max() > 100.0 and np.ptp(z_head) > 1e-3   # a dynamic run


def test_native_en50318_system_in_c_host_with_empty_environment_equals_fmpy(
        c_host, native, tmp_path):  # noqa: F811
    """vehicle_rigid -> x_pantograph (catenary), z_base, phi_base, y_base (pantograph): the EN
    50318 case with no Python in any FMU and none in the host's environment."""
    fmus = {"vehicle": unpack(native["vehicle_rigid"], tmp_path / "v"),
            "pantograph": unpack(native["pantograph_lumped"], tmp_path / "p"),
            "catenary": unpack(native["catenary"], tmp_path / "c")}
    run = Run(fmus=fmus, sets=[("vehicle", "speed", 250.0 / 3.6), ("vehicle", "x0", 230.0)],
              connections=by_name_connections(fmus),
              outputs=[("vehicle", "x_pantograph"), ("catenary", "F_contact"),
                       ("pantograph", "z_head"), ("catenary", "uplift_support_1")],
              dt=2e-4, steps=1500)
    assert ("vehicle", "x_pantograph", "catenary", "x_pantograph") in run.connections
    assert ("vehicle", "z_base", "pantograph", "z_base") in run.connections
    res = run_c_host(c_host, run, tmp_path / "host", env={})
    assert res.rc == 0, res.stderr
    assert "LOG [error]" not in res.stderr
    ref = run_fmpy(run)
    assert np.array_equal(res.rows, ref)
    x, F = ref[:, 1], ref[:, 2]
    assert x[-1] == pytest.approx(230.0 + 250.0 / 3.6 * 0.3, rel=1e-12)   # 0.3 s at 250 km/h
    assert np.ptp(F) > 10.0 and F[-500:].min() > 50.0  # a dynamic run, the strip on the wire


def test_bad_parameter_in_c_host_is_a_logged_error_and_a_clean_exit(
        c_host, native, tmp_path):  # noqa: F811
    run = _coupled_run(native, tmp_path, steps=2)
    run = replace(run, sets=run.sets + [("catenary", "contact_wire_tension", -1.0)])
    res = run_c_host(c_host, run, tmp_path / "host", env={})
    assert res.rc == 4, res.stderr                         # a call failed; no signal
    assert "contact_wire_tension" in res.stderr and "must be > 0" in res.stderr


def test_libcosim_runs_the_native_en50318_case_as_our_master(native, tmp_path):
    pytest.importorskip("libcosimpy.CosimExecution")
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from cosim.scenario import load_scenario
    from cosim.slaves import FmuSlave
    from cosim.ssp import export_ssp
    dt, stop = 2e-4, 0.3
    system = load_scenario(ROOT / "scenarios" / "en50318_250kmh.toml", {
        "components.vehicle.parameters.x0": 200.0, "simulation.dt": dt,
        "simulation.stop_time": stop, "components.vehicle.step_multiple": 1})
    system = replace(system, components=tuple(
        replace(c, fmu=native[Path(str(c.fmu)).stem]) if Path(str(c.fmu)).stem in native else c
        for c in system.components))
    system = replace(system.with_settings(algorithm="jacobi"), algorithm=replace(
        system.algorithm, name="jacobi", feedthrough=False, order=(), dt_from_time_points=True))
    ours, _ = run_recorded(system)
    ssp = export_ssp(system, tmp_path / "en50318.ssp")
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(dt * 1e9)))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    obs = CosimObserver.create_time_series(buffer_size=10000)
    ex.add_observer(obs)
    signals = {"F": ("catenary", "F_contact"), "z": ("pantograph", "z_head"),
               "u": ("catenary", "uplift_support_1")}
    vrs = {}
    for key, (comp, var) in signals.items():
        vrs[key] = FmuSlave("probe", system.component(comp).fmu).variables[var].vr
        obs.start_time_series(index[comp], vrs[key], CosimVariableType.REAL)
    assert ex.simulate_until(int(round(stop * 1e9)))
    n = len(ours["time"]) - 1
    for key, (comp, var) in signals.items():
        _, _, values = obs.time_series_real_samples(index[comp], vrs[key], 1, n)
        assert np.array_equal(np.array(values), ours[f"{comp}.{var}"][1:]), key
    assert np.ptp(ours["catenary.F_contact"]) > 5.0                # the case is dynamic
