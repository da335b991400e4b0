"""`pcosim study` (Dask, isolated runs, resumable) and `pcosim compare` on small grids."""
import csv
import json

import pytest

from tests.conftest import DEMO, ROOT

SMALL = ROOT / "tests" / "data" / "small_en50318.toml"


def test_dask_study_isolates_failures_and_resumes(tmp_path):
    from pcosim.cli import main
    study = tmp_path / "study.toml"
    study.write_text(f'''
name = "demo sweep"
scenario = "{DEMO}"
[settings]
"simulation.stop_time" = 0.1
[sweep]
"components.mass.parameters.k1" = [10.0, 40.0, -5.0]
''')
    out = tmp_path / "out"
    assert main(["study", str(study), "--out", str(out)]) == 1   # one run fails
    rows = list(csv.DictReader((out / "study.csv").open()))
    status = {r["components.mass.parameters.k1"]: r["status"] for r in rows}
    assert status == {"10.0": "ok", "40.0": "ok", "-5.0": "failed"}
    failed = next(r for r in rows if r["status"] == "failed")
    assert "k1_N_per_m" in failed["error"] and "must be >= 0" in failed["error"]
    # the stiffer spring oscillates faster: different results, each its own run
    ok = {r["components.mass.parameters.k1"]: r for r in rows if r["status"] == "ok"}
    assert ok["10.0"]["steps"] == ok["40.0"]["steps"] == "100"
    # resume: finished runs are not repeated
    stamp = {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")}
    main(["study", str(study), "--out", str(out)])
    assert {p: p.stat().st_mtime_ns for p in (out / "runs").glob("*/summary.json")} == stamp


@pytest.mark.slow
def test_compare_small_grid(tmp_path):
    from pcosim.compare import run_compare
    res = run_compare(SMALL, tmp_path, dts=(8e-4, 4e-4), algorithms=("gauss-seidel",),
                      extrapolations=(0, 1), iterations=(False,), reference_dt=2e-4)
    rows = list(csv.DictReader((tmp_path / "compare.csv").open()))
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    errors = {(r["setting"], float(r["simulation.dt"])): float(r["error"]) for r in rows}
    # each setting gets closer to the reference as dt shrinks
    for setting in ("GS ext0", "GS ext1"):
        assert errors[(setting, 4e-4)] < errors[(setting, 8e-4)]
    assert (tmp_path / "error_vs_dt.png").stat().st_size > 5000
    assert "Cheapest setting within 1 %" in (tmp_path / "compare.md").read_text()
    assert json.loads((tmp_path / "compare.json").read_text())["fitted_orders"]
    assert res["reference_setting"].startswith("GS+iter ext1")


def test_swept_parameters_are_labelled_with_their_fmu_unit():
    from pcosim.study import parameter_units
    units = parameter_units(DEMO, ["components.mass.parameters.k1", "simulation.dt",
                                   "components.nobody.parameters.k1"])
    assert units == {"components.mass.parameters.k1": "N/m"}
