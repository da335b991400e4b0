"""The study's case, exported with `pcosim export-ssp`, run by libcosim: same contact-force
statistics as our master with the same fixed-step Jacobi settings.

Shortened so the test stays affordable: the train starts at x = 228 m (in static equilibrium
there) and runs 20 m past the analysis section (240-360 m). Both tools run the same FMUs.
"""
from dataclasses import replace

import numpy as np
import pytest

from pcosim.quality import quality_figures
from cosim.scenario import load_scenario
from cosim.ssp import export_ssp
from tests.conftest import ROOT, run_recorded

pytest.importorskip("libcosimpy.CosimExecution")

SIGNALS = {"x": ("vehicle", "x_pantograph"), "F": ("catenary", "F_contact"),
           "z": ("pantograph", "z_head"), "u1": ("catenary", "uplift_support_1"),
           "u2": ("catenary", "uplift_support_2"), "u3": ("catenary", "uplift_support_3")}


def figures(series):
    return quality_figures(series["t"], series["x"], series["F"], series["z"],
                           [series["u1"], series["u2"], series["u3"]], (240.0, 360.0))


@pytest.mark.slow
def test_seed_case_in_libcosim_gives_our_statistics(tmp_path):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from cosim.slaves import FmuSlave
    x0, v, dt = 228.0, 160 / 3.6, 4e-4    # 3.42 s: a whole number of steps
    system = load_scenario(ROOT / "scenarios" / "seed_160kmh.toml", {
        "components.vehicle.parameters.x0": x0, "simulation.dt": dt,
        "simulation.stop_time": round((380.0 - x0) / v, 3),
        # libcosim steps every FMU at the base step: no multi-rate here
        **{f"components.{c}.step_multiple": 1 for c in ("vehicle", "aero", "em")}})
    system = replace(system.with_settings(algorithm="jacobi"), algorithm=replace(
        system.algorithm, name="jacobi", feedthrough=False, order=(), dt_from_time_points=True))
    ours, _ = run_recorded(system)
    mine = {k: ours[f"{c}.{n}"] for k, (c, n) in SIGNALS.items()} | {"t": ours["time"]}

    ssp = export_ssp(system, tmp_path / "seed.ssp")
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(dt * 1e9)))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    obs = CosimObserver.create_time_series(buffer_size=100000)
    ex.add_observer(obs)
    vrs = {}
    for key, (comp, var) in SIGNALS.items():
        vrs[key] = FmuSlave("probe", system.component(comp).fmu).variables[var].vr
        obs.start_time_series(index[comp], vrs[key], CosimVariableType.REAL)
    n = len(ours["time"]) - 1
    assert ex.simulate_until(int(round(system.simulation.stop_time * 1e9)))
    theirs = {}
    for key, (comp, _) in SIGNALS.items():
        t_ns, _, values = obs.time_series_real_samples(index[comp], vrs[key], 1, n)
        theirs[key] = np.array(values)
        theirs["t"] = np.array(t_ns) * 1e-9
    assert len(theirs["t"]) == n
    a = figures({k: v[1:] for k, v in mine.items()})
    b = figures(theirs)
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=1e-9, abs=1e-12), k
