"""EN 50318:2002 through the whole tool chain: FMUs, master, report, `pcosim en50318`.

The reference catenary FMU and the two-mass reference pantograph FMU — the native ones (C, no
Python inside) that `pcosim build` makes — coupled by the master (Gauss-Seidel, pantograph
first, dt = 0.2 ms), must put every quantity inside its range at both speeds ([P1] Table III),
and give the table of docs/results.md: to 1e-6 relative of the full-precision values of the run
that produced it (pythonfmu FMUs with the numpy linear catenary, 2026-12-12 build; the two
implementations agree to 4e-10 here), and hence to every digit printed there. Independent of the
in-process validation of the catenary core.
"""
import json
import zipfile

import pytest

from cosim.scenario import load_scenario
from pcosim.cli import main
from tests.conftest import ROOT

# speed -> figure -> (full-precision value of the pythonfmu/numpy run, as printed in results.md)
REFERENCE = {
    "250": {"mean_contact_force_N": (118.18339776898381, "118.2"),
            "std_contact_force_N": (28.433508802549866, "28.43"),
            "statistical_max_N": (203.48392417663342, "203.5"),
            "statistical_min_N": (32.88287136133421, "32.88"),
            "actual_max_N": (183.75677075470452, "183.8"),
            "actual_min_N": (59.15128068879727, "59.15"),
            "max_uplift_at_support_m": (0.05198254883419842, "0.05198")},
    "300": {"mean_contact_force_N": (116.62310957995199, "116.6"),
            "std_contact_force_N": (33.51112521112774, "33.51"),
            "statistical_max_N": (217.1564852133352, "217.2"),
            "statistical_min_N": (16.089733946568757, "16.09"),
            "actual_max_N": (198.38227289577353, "198.4"),
            "actual_min_N": (41.49418291576615, "41.49"),
            "max_uplift_at_support_m": (0.060175560607487084, "0.06018")},
}


@pytest.mark.slow
def test_pcosim_en50318_passes_and_writes_its_files(tmp_path):
    for speed in REFERENCE:   # the scenarios run the native FMUs
        system = load_scenario(ROOT / "scenarios" / f"en50318_{speed}kmh.toml")
        for name in ("catenary", "pantograph"):
            with zipfile.ZipFile(system.component(name).fmu) as zf:
                assert not [m for m in zf.namelist() if m.endswith(".py")], name
    rc = main(["en50318", "--out", str(tmp_path)])
    result = json.loads((tmp_path / "en50318.json").read_text())
    failed = {speed: [q for q, v in result[speed].items() if isinstance(v, dict) and not v["pass"]]
              for speed in ("250", "300")}
    assert rc == 0 and result["all_pass"], failed
    for speed in ("250", "300"):
        assert (tmp_path / f"{speed}kmh" / "report.html").stat().st_size > 10_000
        summary = json.loads((tmp_path / f"{speed}kmh" / "summary.json").read_text())
        for key in ("mean_contact_force_N", "std_contact_force_N", "statistical_max_N",
                    "statistical_min_N", "actual_max_N", "actual_min_N",
                    "max_uplift_at_support_m", "pantograph_vertical_amplitude_m",
                    "contact_loss_percent", "algorithm", "dt_s", "steps", "rejected_steps",
                    "wall_time_s", "simulated_time_s"):
            assert key in summary
        for figure, (value, printed) in REFERENCE[speed].items():
            assert summary[figure] == pytest.approx(value, rel=1e-6), (speed, figure)
            digits = len(printed.replace(".", "").lstrip("0"))
            assert f"{summary[figure]:.{digits}g}" == printed, (speed, figure)
        assert summary["contact_loss_percent"] == 0.0
    assert "| mean_contact_force_N |" in (tmp_path / "en50318.md").read_text()
