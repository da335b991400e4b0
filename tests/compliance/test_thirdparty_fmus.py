"""The third-party test FMUs (tests/thirdparty_fmus, C sources built with gcc) are valid FMUs and
fmpy's own simulation of each gives its analytic answer: that is the reference the master's
results on the same FMUs are checked against.
"""
from __future__ import annotations

import math
import signal
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from tests.thirdparty_fmus.build import FMUS
from tests.thirdparty_fmus.fixtures import thirdparty_fmus  # noqa: F401  (fixture)

H = 0.01  # communication step of every test below [s]


@pytest.mark.parametrize("fmu_id", FMUS)
def test_fmpy_validation_finds_no_problem(thirdparty_fmus, fmu_id):
    assert validate_fmu(str(thirdparty_fmus[fmu_id])) == []


def test_capability_flags_as_declared(thirdparty_fmus):
    cs = {k: read_model_description(str(p)).coSimulation for k, p in thirdparty_fmus.items()}
    assert cs["fixedstep2"].canHandleVariableCommunicationStepSize is False
    assert cs["stateless2"].canGetAndSetFMUstate is False
    assert cs["once2"].canBeInstantiatedOnlyOncePerProcess is True
    assert cs["types2"].canGetAndSetFMUstate and cs["types2"].canSerializeFMUstate
    assert cs["types3"].canGetAndSetFMUstate and cs["types3"].canSerializeFMUstate  # (fmpy's names)


# ---- types2 ------------------------------------------------------------------------------------
def test_types2_discrete_and_real_semantics(thirdparty_fmus):
    """x integrates the held ramp u = a t with the sign of direction (forward, then backward from
    t = 0.5); counter adds the held increment (1, then 3) while enable; exact sums."""
    a, gain, x0, c0 = 2.0, 1.5, 0.25, 7
    signals = np.array([(0.0, 0.0, 1, 1), (0.5, a * 0.5, 1, 1), (0.5, a * 0.5, 3, 3),
                        (1.0, a * 1.0, 3, 3)],
                       dtype=[("time", float), ("u", float), ("increment", np.int32),
                              ("direction", np.int32)])
    r = simulate_fmu(str(thirdparty_fmus["types2"]), stop_time=1.0, output_interval=H,
                     input=signals, start_values={"gain": gain, "x0": x0, "counter0": c0})
    n = np.rint(r["time"] / H).astype(int)
    assert np.array_equal(n, np.arange(101))
    # left Riemann sum of the held ramp: S(N) = a h^2 N (N - 1) / 2
    s = a * H * H * n * (n - 1) / 2
    s50 = a * H * H * 50 * 49 / 2
    x = np.where(n <= 50, x0 + gain * s, x0 + gain * (s50 - (s - s50)))
    assert np.allclose(r["x"], x, rtol=0, atol=1e-13)
    counter = np.where(n <= 50, c0 + n, c0 + 50 + 3 * (n - 50))
    assert np.array_equal(r["counter"], counter)
    assert np.array_equal(r["counter_even"], counter % 2 == 0)
    motion = np.where(n == 0, 2, np.where(n == 1, 2, np.where(n <= 50, 1, 3)))
    assert np.array_equal(r["motion"], motion)   # stopped, (u(0) = 0) stopped, forward, backward
    assert np.all(r["text_length"] == len("hello"))


def _slave(path: Path, tmp_path: Path, log: list | None = None):
    from fmpy.fmi2 import FMU2Slave
    md = read_model_description(str(path))
    unzip = extract(str(path), unzipdir=str(tmp_path / path.stem))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=path.stem)
    logger = None
    if log is not None:
        def logger(env, name, status, category, message):
            log.append(message.decode())
    fmu.instantiate(loggingOn=True, callbacks=None if logger is None else _callbacks(logger))
    return md, fmu


def _callbacks(fn):
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(fn)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    _callbacks.keep.append(cb)   # ctypes callbacks must outlive the instance
    return cb


_callbacks.keep = []


def _vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def test_types2_strings_and_state_round_trip(thirdparty_fmus, tmp_path):
    md, fmu = _slave(thirdparty_fmus["types2"], tmp_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setString([vr["prefix"]], ["id="])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setString([vr["text"]], ["pantograph"])
    assert fmu.getString([vr["echo"]]) == [b"id=pantograph"]
    assert fmu.getInteger([vr["text_length"]]) == [len("pantograph")]
    fmu.exitInitializationMode()
    fmu.setReal([vr["u"]], [0.3])
    fmu.setInteger([vr["direction"], vr["increment"]], [1, 2])
    t = 0.0
    for _ in range(5):
        fmu.doStep(t, H)
        t += H
    state = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(state)
    fmu.setString([vr["text"]], ["changed"])   # part of the state: restored below
    outs = [vr["x"]]

    def step_and_read():
        fmu.doStep(t, H)
        return (fmu.getReal(outs), fmu.getInteger([vr["counter"], vr["motion"]]),
                fmu.getBoolean([vr["counter_even"]]), fmu.getString([vr["echo"]]))

    first = step_and_read()
    assert first[3] == [b"id=changed"]
    fmu.setFMUstate(state)
    again = step_and_read()
    fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
    third = step_and_read()
    assert again == third
    assert again[0][0] == pytest.approx(0.3 * 6 * H, rel=0, abs=1e-15)   # x = u t
    assert again[1] == [12, 1] and again[2] == [True] and again[3] == [b"id=pantograph"]
    assert first[:3] == again[:3]
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


# ---- fixedstep2 --------------------------------------------------------------------------------
def test_fixedstep2_runs_at_its_step_and_refuses_another(thirdparty_fmus, tmp_path):
    r = simulate_fmu(str(thirdparty_fmus["fixedstep2"]), stop_time=1.0, output_interval=H)
    n = np.rint(r["time"] / H).astype(int)
    assert np.array_equal(r["steps"], n)
    assert np.allclose(r["y"], 1.0 * n * H, rtol=0, atol=1e-14)   # y = u t, u = 1
    log: list[str] = []
    md, fmu = _slave(thirdparty_fmus["fixedstep2"], tmp_path, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, H)
    with pytest.raises(FMICallException) as err:
        fmu.doStep(H, 2 * H)
    assert err.value.status == 3  # fmi2Error
    assert any("differs from the fixed step" in m for m in log)


# ---- stateless2 --------------------------------------------------------------------------------
def test_stateless2_lag_exact_and_no_state(thirdparty_fmus, tmp_path):
    u, tau, y0 = 1.0, 0.1, 0.0
    r = simulate_fmu(str(thirdparty_fmus["stateless2"]), stop_time=1.0, output_interval=H)
    assert np.allclose(r["y"], u + (y0 - u) * np.exp(-r["time"] / tau), rtol=0, atol=1e-14)
    log: list[str] = []
    md, fmu = _slave(thirdparty_fmus["stateless2"], tmp_path, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.getFMUstate()
    assert any("canGetAndSetFMUstate is false" in m for m in log)


# ---- once2 -------------------------------------------------------------------------------------
def test_once2_sine_and_second_instance_refused(thirdparty_fmus, tmp_path):
    r = simulate_fmu(str(thirdparty_fmus["once2"]), stop_time=1.0, output_interval=H)
    assert np.allclose(r["y"], np.sin(2 * np.pi * r["time"]), rtol=0, atol=1e-14)
    from fmpy.fmi2 import FMU2Slave
    log: list[str] = []
    md, first = _slave(thirdparty_fmus["once2"], tmp_path, log)   # loads the library once
    second = FMU2Slave(guid=md.guid, unzipDirectory=str(tmp_path / "once2"),
                       modelIdentifier="once2", instanceName="second")
    with pytest.raises(Exception, match="[Ii]nstantiate"):
        second.instantiate(callbacks=_callbacks(
            lambda env, name, status, cat, msg: log.append(msg.decode())))
    assert any("canBeInstantiatedOnlyOncePerProcess" in m for m in log)
    first.terminate()
    first.freeInstance()


# ---- crash2 ------------------------------------------------------------------------------------
_CHILD = """
import sys
from fmpy import simulate_fmu
def progress(t, recorder):
    print(f"{t:.6f}", flush=True)
    return True
simulate_fmu(sys.argv[1], stop_time=1.0, output_interval=0.01,
             start_values={"crash_mode": int(sys.argv[2]), "crash_time": 0.5},
             step_finished=progress)
print("done", flush=True)
"""


def _last_time(stdout: str) -> str:
    """The last communication point the child reported (fmpy prints the FMU log there too)."""
    return [w for w in stdout.split() if w.replace(".", "", 1).isdigit()][-1]


def _run_child(fmu: Path, mode: int, timeout: float):
    return subprocess.run([sys.executable, "-c", _CHILD, str(fmu), str(mode)],
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("mode, sig", [(1, signal.SIGSEGV), (2, signal.SIGABRT)])
def test_crash2_kills_the_process_at_its_time(thirdparty_fmus, mode, sig):
    proc = _run_child(thirdparty_fmus["crash2"], mode, timeout=60)
    assert proc.returncode == -sig, proc.stderr
    assert _last_time(proc.stdout) == "0.490000"   # the step from 0.49 to 0.5 crashed


def test_crash2_fmi2error_and_no_crash(thirdparty_fmus):
    proc = _run_child(thirdparty_fmus["crash2"], 4, timeout=60)
    assert proc.returncode == 1 and "fmi2DoStep" in proc.stderr
    assert "crash2 fails at t=0.5 s as asked" in proc.stdout   # its log message
    assert _last_time(proc.stdout) == "0.490000"
    proc = _run_child(thirdparty_fmus["crash2"], 0, timeout=60)
    assert proc.returncode == 0 and proc.stdout.split()[-1] == "done"


def test_crash2_hangs(thirdparty_fmus):
    child = subprocess.Popen([sys.executable, "-c", _CHILD, str(thirdparty_fmus["crash2"]), "3"],
                             stdout=subprocess.PIPE, text=True)
    try:
        lines = []
        for line in child.stdout:   # progress up to the hanging step, then silence
            lines.append(line.strip())
            if line.strip() == "0.490000":
                break
        with pytest.raises(subprocess.TimeoutExpired):
            child.wait(timeout=2.0)
        assert lines[-1] == "0.490000"
    finally:
        child.kill()
        child.wait()


# ---- types3 (FMI 3.0) --------------------------------------------------------------------------
def test_types3_every_type_exact(thirdparty_fmus):
    start = {"f64_in": 0.75, "gain": 2.0, "f32_in": 0.1, "i8_in": 3, "u8_in": 7, "i16_in": -300,
             "u16_in": 1000, "i32_in": 2 ** 30, "u32_in": 2 ** 31 + 5, "i64_in": 2 ** 62 + 1,
             "u64_in": 2 ** 63 + 1, "i32_offset": -11, "toggle": True}
    r = simulate_fmu(str(thirdparty_fmus["types3"]), stop_time=1.0, output_interval=H,
                     start_values=start)
    n = np.rint(r["time"] / H).astype(int)
    assert np.array_equal(n, np.arange(101))
    assert np.allclose(r["f64_out"], 2.0 * 0.75 * n * H, rtol=0, atol=1e-14)
    f32 = np.zeros(101, dtype=np.float32)   # the single-precision running sum
    for k in range(1, 101):
        f32[k] = np.float32(f32[k - 1] + np.float32(0.1))
    assert r["f32_out"].dtype == np.float32 and np.array_equal(r["f32_out"], f32)
    for name, bits, signed in [("i8", 8, True), ("u8", 8, False), ("i16", 16, True),
                               ("u16", 16, False), ("u32", 32, False), ("i64", 64, True),
                               ("u64", 64, False)]:
        exact = [(int(k) * start[f"{name}_in"]) % 2 ** bits for k in n]  # Python ints: no wrap
        if signed:
            exact = [e - 2 ** bits if e >= 2 ** (bits - 1) else e for e in exact]
        assert [int(v) for v in r[f"{name}_out"]] == exact, name
    i32 = [((-11 + int(k) * 2 ** 30 + 2 ** 31) % 2 ** 32) - 2 ** 31 for k in n]
    assert [int(v) for v in r["i32_out"]] == i32
    assert np.array_equal(r["toggled"], n % 2 == 1)
    assert r["vector"].shape == (101, 3)
    assert np.allclose(r["vector"], np.outer(r["time"], [1, 2, 3]), rtol=0, atol=1e-15)


def test_types3_array_string_and_state(thirdparty_fmus, tmp_path):
    from fmpy.fmi3 import FMU3Slave
    path = thirdparty_fmus["types3"]
    md = read_model_description(str(path))
    arrays = [v.name for v in md.modelVariables if v.dimensions]
    assert arrays == ["vector"]
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzip = extract(str(path), unzipdir=str(tmp_path / "types3"))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="types3",
                    instanceName="types3")
    fmu.instantiate()
    fmu.enterInitializationMode(startTime=0.0)
    fmu.setString([vr["text"]], ["catenary"])
    assert fmu.getString([vr["echo"]]) == ["catenary"]
    fmu.exitInitializationMode()
    t = 0.0
    for _ in range(3):
        fmu.doStep(t, H)
        t += H
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    outs = [vr[n] for n in ("f64_out", "time")]

    def step_and_read():
        fmu.doStep(t, H)
        return (fmu.getFloat64(outs), fmu.getFloat64([vr["vector"]], nValues=3),
                fmu.getUInt64([vr["u64_out"]]), fmu.getInt8([vr["i8_out"]]),
                fmu.getBoolean([vr["toggled"]]))

    first = step_and_read()
    fmu.setFMUState(state)
    again = step_and_read()
    fmu.setFMUState(fmu.deserializeFMUState(blob))
    third = step_and_read()
    assert first == again == third
    assert first[2] == [4] and first[3] == [4] and first[4] == [False]
    assert math.isclose(first[0][1], 4 * H) and math.isclose(first[1][2], 3 * 4 * H)
    fmu.freeFMUState(state)
    fmu.terminate()
    fmu.freeInstance()


def test_archives_hold_the_library_for_their_platform(thirdparty_fmus):
    for fmu_id, path in thirdparty_fmus.items():
        names = zipfile.ZipFile(path).namelist()
        folder = "x86_64-linux" if fmu_id == "types3" else "linux64"
        assert f"binaries/{folder}/{fmu_id}.so" in names and "modelDescription.xml" in names


# ---- jacobian2 ---------------------------------------------------------------------------------
def test_jacobian2_trapezoidal_oscillator_conserves_energy(thirdparty_fmus):
    """Undamped, uncoupled: the trapezoidal rule keeps k x² + m v² exactly (it is a Cayley
    transform of the skew system) and follows x0 cos(ω t) to its phase error ω³ h² t / 12."""
    m, k, x0 = 1.0, 100.0, 0.1
    r = simulate_fmu(str(thirdparty_fmus["jacobian2"]), stop_time=1.0, output_interval=H,
                     start_values={"m": m, "k": k, "x0": x0}, output=["x", "v", "F_c"])
    energy = k * r["x"] ** 2 + m * r["v"] ** 2
    assert np.allclose(energy, k * x0 ** 2, rtol=1e-12, atol=0)
    w, h = math.sqrt(k / m), H / 4   # 4 sub-steps per communication step
    assert np.max(np.abs(r["x"] - x0 * np.cos(w * r["time"]))) < 2 * x0 * w ** 3 * h ** 2 / 12
    assert np.all(r["F_c"] == 0.0)   # kc = cc = 0


def test_jacobian2_declares_the_step_jacobian_and_nomarker2_does_not(thirdparty_fmus):
    from cosim.slaves import declares_step_jacobian
    for fmu_id, marked in (("jacobian2", True), ("nomarker2", False)):
        path = str(thirdparty_fmus[fmu_id])
        md = read_model_description(path)
        assert md.coSimulation.providesDirectionalDerivative
        assert declares_step_jacobian(extract(path), md) is marked
