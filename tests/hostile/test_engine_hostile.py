"""The engine under hostile conditions: Ctrl-C, non-finite outputs, algebraic loops, a diverging
initialization. Each is reported as what it is, naming the component, variable and time."""
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import pytest

from cosim.errors import ConnectionError_, Interrupted, PcosimError, SlaveError
from cosim.execution import Execution
from cosim.observers import CsvObserver, MemoryRecorder
from tests.conftest import DEMO, ROOT
from tests.unit.scripted_slaves import Script, system_of


@pytest.fixture
def foreground_sigint():
    """Python's own SIGINT handler, as in a terminal (a background job starts with SIGINT ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_sigint_ends_the_run_at_a_step_boundary_with_the_csv_complete(tmp_path, foreground_sigint):
    system, slaves = system_of({"a": Script(sigint_at=0.005), "b": Script()}, stop_time=1.0)
    csv = tmp_path / "timeseries.csv"
    with pytest.raises(Interrupted) as err:
        Execution(system, [CsvObserver(csv)], slaves=slaves).run()
    assert err.value.time == pytest.approx(0.006)        # the step started at 5 ms completed
    assert "interrupted at t = 0.006 s" in str(err.value)
    lines = csv.read_text().splitlines()
    assert lines[0] == "time,a.y,b.y" and len(lines) == 1 + 7      # t = 0 ... 6 ms
    assert float(lines[-1].split(",")[0]) == pytest.approx(0.006)
    assert all(s.mode == "terminated" for s in slaves)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # handler put back


def test_ctrl_c_of_pcosim_run_exits_130_naming_time_and_folder(tmp_path):
    """A real SIGINT to `pcosim run` with FMUs, wherever it lands (mostly inside an FMU call)."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "pcosim.cli", "run", str(DEMO), "--out",
                             str(out), "--stop-time", "1000", "--quiet"], cwd=ROOT,
                            stderr=subprocess.PIPE, text=True)
    csv = out / "timeseries.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not csv.is_file() or csv.stat().st_size < 20_000):
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "pcosim: interrupted at t = " in err and f"results so far in {out}" in err
    assert "Traceback" not in err and "failed" not in err
    lines = csv.read_text().splitlines()
    assert lines[-1].count(",") == lines[0].count(",")          # the last line is complete
    t_msg = float(err.split("interrupted at t = ")[1].split(" s")[0])
    assert float(lines[-1].split(",")[0]) == pytest.approx(t_msg)


def test_non_finite_output_names_the_producer_not_the_receiver():
    system, slaves = system_of({"producer": Script(nan_from=0.004),
                                "receiver": Script(inputs=("u",), rate=lambda u: u["u"])},
                               connections=[("producer.y", "receiver.u")])
    with pytest.raises(SlaveError) as err:
        Execution(system, [MemoryRecorder()], slaves=slaves).run()
    msg = str(err.value)
    assert "component 'producer'" in msg and "output 'y' = nan" in msg and "t=0.004 s" in msg
    assert all(t < 0.004 for t, _ in slaves[1].steps()[:-1])   # never stepped with the NaN


def test_algebraic_loop_is_named_before_any_slave_starts():
    loop = {"a": Script(inputs=("u",), feedthrough={"u": 0.5}),
            "b": Script(inputs=("v",), feedthrough={"v": 0.5})}
    conns = [("a.y", "b.v"), ("b.y", "a.u")]
    system, slaves = system_of(loop, connections=conns)
    with pytest.raises(ConnectionError_, match=r"algebraic loop.*a\.y -> b\.y -> a\.y"):
        Execution(system, [], slaves=slaves)
    assert not any(s.calls for s in slaves)                    # nobody was started
    # broken by a one-step delay when feedthrough refresh is off
    system, slaves = system_of(loop, connections=conns, feedthrough=False)
    Execution(system, [], slaves=slaves).run()
    # and no loop if one side has no feedthrough
    system, slaves = system_of({"a": loop["a"], "b": Script(inputs=("v",))}, connections=conns)
    Execution(system, [], slaves=slaves).run()


def test_project_systems_have_no_algebraic_loop():
    from cosim.scenario import load_scenario
    for name in ("seed_160kmh.toml", "en50318_250kmh.toml", "demo_oscillator.toml"):
        system = load_scenario(ROOT / "scenarios" / name)
        system = replace(system, components=tuple(replace(c, fmu=None, core=c.fmu.stem)
                                                  for c in system.components))
        Execution(system, []).close()


def test_diverging_initialization_fixed_point_is_reported():
    # init-mode outputs y_a = 1 + 2 u_a, y_b = 1 + 2 u_b, crossed: gain 4 per sweep, no limit
    system, slaves = system_of({"a": Script(inputs=("u",), init_gain={"u": 2.0}),
                                "b": Script(inputs=("u",), init_gain={"u": 2.0})},
                               connections=[("a.y", "b.u"), ("b.y", "a.u")])
    with pytest.raises(PcosimError, match=r"initialization loop did not reach a fixed point in "
                                          r"20 sweeps: '[ab]\.y' still changed"):
        Execution(system, [], slaves=slaves).run()
    # a contracting one converges (gain 1/4) and the run goes on
    system, slaves = system_of({"a": Script(inputs=("u",), init_gain={"u": 0.5}),
                                "b": Script(inputs=("u",), init_gain={"u": 0.5})},
                               connections=[("a.y", "b.u"), ("b.y", "a.u")])
    stats = Execution(system, [], slaves=slaves).run()
    assert 1 < stats.init_iterations < 20
