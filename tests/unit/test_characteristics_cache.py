"""The report's characteristics are cached by the FMU's content, its parameters and the options:
the same measurement is read back bit for bit without running the FMU, anything different is
measured again (pcosim/characteristics.py)."""
import shutil

import numpy as np
import pytest

from cosim.scenario import PROJECT_FMU_DIR
from cosim.system import Component
from pcosim import characteristics as ch


@pytest.fixture
def counted(monkeypatch, tmp_path):
    """The cache in tmp_path, and a count of the measurements really run through the FMU."""
    monkeypatch.setenv("PCOSIM_CACHE_DIR", str(tmp_path / "cache"))
    runs = []
    real = ch._em_characteristic

    def measured(*args):
        runs.append(args)
        return real(*args)
    monkeypatch.setattr(ch, "_em_characteristic", measured)
    return runs


def _em(**parameters):
    return Component("em", fmu=PROJECT_FMU_DIR / "em.fmu",
                     parameters={"strip_grid": "graded", **parameters})


def test_same_fmu_and_parameters_read_back_without_running(counted, tmp_path):
    first = ch.em_characteristic(_em(), n=5)
    again = ch.em_characteristic(_em(), n=5)
    assert len(counted) == 1                        # the second one came from the cache
    for k in first:
        np.testing.assert_array_equal(again[k], first[k])
    assert len(list((tmp_path / "cache").glob("em_*.npz"))) == 1


def test_changed_parameter_or_option_recomputes(counted, tmp_path):
    base = ch.em_characteristic(_em(), n=5)
    higher = ch.em_characteristic(_em(gap=0.05), n=5)      # contact wire 5 cm above the strip
    assert len(counted) == 2
    # a larger gap weakens the force on the strip (the field falls off with distance)
    assert np.all(np.abs(higher["F_em_x"]) < np.abs(base["F_em_x"]))
    ch.em_characteristic(_em(), n=7)
    assert len(counted) == 3
    assert len(list((tmp_path / "cache").glob("em_*.npz"))) == 3


def test_changed_fmu_file_recomputes(counted, tmp_path):
    copy = tmp_path / "em.fmu"
    shutil.copy(PROJECT_FMU_DIR / "em.fmu", copy)
    comp = Component("em", fmu=copy, parameters={"strip_grid": "graded"})
    ch.em_characteristic(comp, n=5)
    with open(copy, "ab") as f:      # other bytes (a zip tolerates trailing data): another key
        f.write(b"\0")
    ch.em_characteristic(comp, n=5)
    assert len(counted) == 2


def test_damaged_cache_file_is_measured_again(counted, tmp_path):
    first = ch.em_characteristic(_em(), n=5)
    (path,) = (tmp_path / "cache").glob("em_*.npz")
    path.write_bytes(b"not a cache file")
    again = ch.em_characteristic(_em(), n=5)
    assert len(counted) == 2
    np.testing.assert_array_equal(again["F_em_x"], first["F_em_x"])


def test_cache_off_and_in_process_cores_always_measure(counted, monkeypatch):
    monkeypatch.setenv("PCOSIM_CACHE_DIR", "")
    ch.em_characteristic(_em(), n=5)
    ch.em_characteristic(_em(), n=5)
    assert len(counted) == 2
    assert ch.cache_key("em", Component("em", core="em"), {}) is None
