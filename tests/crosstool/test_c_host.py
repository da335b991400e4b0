"""Every FMU we ship runs in a plain C FMI host with no environment variables, and gives fmpy's numbers.

The host (tests/crosstool/c_host/fmi2_host.c) is compiled with gcc and run as a subprocess with
``env={"PATH": "/usr/bin:/bin"}`` (no LD_PRELOAD, PYTHONPATH, VIRTUAL_ENV, PYTHONHOME): the FMU's
entry library (fmus/native/pcosim_fmu_entry.c) must bring libpython and the recorded Python
environment itself. The same fixed-step Jacobi run is repeated in this (Python) process through
cosim.slaves.FmuSlave, where the entry library uses the interpreter already there. Both runs
execute the same Python code on the same inputs in the same order, so the outputs must agree to
round-off; the tolerance is 1e-12 relative to each output's largest magnitude (they are expected,
and measured, bit-identical: the C host prints every number with %.17g, which round-trips).

The missing-environment cases point the FMU at no environment, a non-existent libpython, a
library that is not libpython, an environment without numpy, a recorded environment that is not
on the machine, and a malformed environment file: each must give a non-OK status, a logged
message naming what is missing and how to fix it, and a clean exit of the host (no signal).

Run ``python -m tests.crosstool.test_c_host`` to print the load-time costs.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest

from fmus.build import available_wrappers, build_fmu
from fmus.native import ENV_FILE, FMI2_HEADERS
from tests.native_fmus import project_fmu

HERE = Path(__file__).resolve().parent
HOST_SOURCE = HERE / "c_host" / "fmi2_host.c"
CLEAN_ENV = {"PATH": "/usr/bin:/bin"}
DEMO = ("oscillator_mass", "oscillator_coupling")
RTOL = 1e-12

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="linux64 binaries only")


# ------------------------------------------------------------------------------------------------
@dataclass
class Unpacked:
    """An FMU unzipped for the C host, with what the spec file needs."""

    path: Path          # the .fmu
    dir: Path           # unzip folder
    identifier: str
    guid: str
    vr: dict[str, int]
    inputs: list[str]
    outputs: list[str]


def unpack(fmu: Path, dest: Path) -> Unpacked:
    from fmpy import read_model_description
    dest.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    md = read_model_description(str(dest), validate=False)
    return Unpacked(fmu, dest, md.coSimulation.modelIdentifier, md.guid,
                    {v.name: v.valueReference for v in md.modelVariables},
                    [v.name for v in md.modelVariables if v.causality == "input"],
                    [v.name for v in md.modelVariables if v.causality == "output"])


@dataclass
class Run:
    """A Jacobi run: FMUs by label, Reals set before initialization, connections, outputs."""

    fmus: dict[str, Unpacked]
    sets: list[tuple[str, str, float | str]]   # a str value is set with fmi2SetString
    connections: list[tuple[str, str, str, str]]
    outputs: list[tuple[str, str]]
    t0: float = 0.0
    dt: float = 1e-3
    steps: int = 20

    def spec(self) -> str:
        lines = [f"fmu {k} {quote(str(u.dir), safe='/')} {u.identifier} {u.guid}"
                 for k, u in self.fmus.items()]
        lines += [f"string {k} {self.fmus[k].vr[n]} {v}" if isinstance(v, str)
                  else f"set {k} {self.fmus[k].vr[n]} {v!r}" for k, n, v in self.sets]
        lines += [f"connect {a} {self.fmus[a].vr[x]} {b} {self.fmus[b].vr[y]}"
                  for a, x, b, y in self.connections]
        lines += [f"output {k} {self.fmus[k].vr[n]}" for k, n in self.outputs]
        lines.append(f"run {self.t0!r} {self.dt!r} {self.steps}")
        return "\n".join(lines) + "\n"


def by_name_connections(fmus: dict[str, Unpacked]) -> list[tuple[str, str, str, str]]:
    """Connect every input to the output of the same name of another FMU (the scenarios' rule)."""
    conns = []
    for b, ub in fmus.items():
        for name in ub.inputs:
            for a, ua in fmus.items():
                if a != b and name in ua.outputs:
                    conns.append((a, name, b, name))
                    break
    return conns


@dataclass
class HostResult:
    rc: int
    rows: np.ndarray
    stderr: str

    def times(self, what: str) -> dict[str, float]:
        return {m.group(1): float(m.group(2))
                for m in re.finditer(rf"^TIME {what} (\S+) (\S+)$", self.stderr, re.M)}


def run_c_host(host: Path, run: Run, workdir: Path, env: dict | None = None,
               timeout: float = 300.0) -> HostResult:
    workdir.mkdir(parents=True, exist_ok=True)
    spec = workdir / "spec.txt"
    spec.write_text(run.spec())
    proc = subprocess.run([str(host), str(spec)], env=CLEAN_ENV if env is None else env,
                          capture_output=True, text=True, timeout=timeout)
    rows = [[float(x) for x in line.split()] for line in proc.stdout.splitlines() if line.strip()]
    return HostResult(proc.returncode, np.array(rows) if rows else np.zeros((0, 0)), proc.stderr)


def run_fmpy(run: Run) -> np.ndarray:
    """The C host's algorithm, call for call, through FmuSlave (fmpy) in this process."""
    from cosim.slaves import FmuSlave
    slaves = {k: FmuSlave(k, u.path) for k, u in run.fmus.items()}
    vr = {k: u.vr for k, u in run.fmus.items()}
    one = lambda k, n: np.array([vr[k][n]], dtype=np.uint32)  # noqa: E731
    buf = np.zeros(1)

    def get(k, n):
        return float(slaves[k].get_real(one(k, n), buf)[0])

    def exchange():
        values = [get(a, x) for a, x, _, _ in run.connections]
        for (_, _, b, y), v in zip(run.connections, values):
            slaves[b].set_real(one(b, y), np.array([v]))

    def row(t):
        return [t] + [get(k, n) for k, n in run.outputs]

    for s in slaves.values():
        s.instantiate(run.t0)
    for k, n, v in run.sets:
        slaves[k].set_real(one(k, n), np.array([v]))
    for s in slaves.values():
        s.enter_init()
    exchange()
    for s in slaves.values():
        s.exit_init()
    rows = [row(run.t0)]
    for i in range(run.steps):
        t = run.t0 + i * run.dt
        if i > 0:
            exchange()
        for s in slaves.values():
            assert s.do_step(t, run.dt), f"{s.name}: doStep discarded at t={t}"
        rows.append(row(run.t0 + (i + 1) * run.dt))
    for s in slaves.values():
        s.terminate()
    return np.array(rows)


def assert_same(c_rows: np.ndarray, py_rows: np.ndarray, labels) -> None:
    assert c_rows.shape == py_rows.shape, (c_rows.shape, py_rows.shape)
    for j, label in enumerate(["time"] + [f"{k}.{n}" for k, n in labels]):
        scale = max(np.max(np.abs(py_rows[:, j])), 1e-300)
        np.testing.assert_allclose(c_rows[:, j], py_rows[:, j], rtol=RTOL, atol=RTOL * scale,
                                   err_msg=f"C host vs fmpy: {label}")


# ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    subprocess.run([cc, "-O2", "-Wall", f"-I{FMI2_HEADERS}", "-o", str(out), str(HOST_SOURCE),
                    "-ldl"], check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="session")
def fmu_files(tmp_path_factory, demo_fmu_dir):
    """name -> built .fmu: the demo pair from conftest, every other available FMU built here once."""
    out = tmp_path_factory.mktemp("c_host_fmus")
    built = {n: demo_fmu_dir / f"{n}.fmu" for n in DEMO}

    def get(name: str) -> Path:
        if name not in built:
            built[name] = project_fmu(name, out)
        return built[name]
    return get


@pytest.fixture
def oscillator_pair(fmu_files, tmp_path):
    return {"mass": unpack(fmu_files("oscillator_mass"), tmp_path / "mass"),
            "coupling": unpack(fmu_files("oscillator_coupling"), tmp_path / "coupling")}


def _oscillator_run(fmus, steps=50) -> Run:
    return Run(fmus, sets=[("mass", "k1", 12.0), ("mass", "x1_0", 0.05)],
               connections=by_name_connections(fmus),
               outputs=[("mass", "x1"), ("mass", "v1"), ("coupling", "Fc")], dt=1e-3, steps=steps)


# ------------------------------------------------------------------------------------------------
def test_demo_pair_coupled_in_c_host_matches_fmpy(c_host, oscillator_pair, tmp_path):
    """Both oscillator FMUs in one C process (one interpreter, two shims), coupled by Jacobi."""
    run = _oscillator_run(oscillator_pair)
    assert {(a, b) for a, _, b, _ in run.connections} == {("mass", "coupling"), ("coupling", "mass")}
    res = run_c_host(c_host, run, tmp_path / "c")
    assert res.rc == 0, res.stderr
    assert "running in Python started by the FMU" in res.stderr  # no interpreter in the host
    py = run_fmpy(run)
    assert_same(res.rows, py, run.outputs)
    # the coupled system really moves: the coupling force changes sign as the masses swing
    assert np.ptp(res.rows[:, 3]) > 0.0 and np.ptp(res.rows[:, 1]) > 0.0


def _alone_names():
    return [n for n in available_wrappers() if n not in DEMO]


@pytest.mark.parametrize("name", _alone_names())
def test_each_fmu_alone_in_c_host_matches_fmpy(name, c_host, fmu_files, tmp_path):
    """Every other FMU, inputs at their start values, a short fixed-step run."""
    u = unpack(fmu_files(name), tmp_path / name)
    run = Run({name: u}, sets=[], connections=[], outputs=[(name, o) for o in u.outputs],
              dt=1e-3, steps=10)
    res = run_c_host(c_host, run, tmp_path / "c")
    assert res.rc == 0, res.stderr
    py = run_fmpy(run)
    assert_same(res.rows, py, run.outputs)


def test_all_fmus_connected_in_one_c_host(c_host, fmu_files, tmp_path):
    """Every non-demo FMU in one C process, inputs fed by the outputs of the same name."""
    names = _alone_names()
    if len(names) < 2:
        pytest.skip("fewer than two FMUs besides the demo")
    fmus = {n: unpack(fmu_files(n), tmp_path / n) for n in names}
    run = Run(fmus, sets=[], connections=by_name_connections(fmus),
              outputs=[(k, o) for k, u in fmus.items() for o in u.outputs], dt=1e-3, steps=20)
    assert run.connections, "no two FMUs share a variable name"
    res = run_c_host(c_host, run, tmp_path / "c")
    assert res.rc == 0, res.stderr
    assert_same(res.rows, run_fmpy(run), run.outputs)


def test_python_host_uses_its_own_interpreter(fmu_files):
    """In fmpy (this process) the entry library forwards: no second interpreter is started."""
    from cosim.slaves import FmuSlave
    s = FmuSlave("m", fmu_files("oscillator_mass"))
    s.instantiate(0.0)
    s.enter_init()
    s.exit_init()
    assert s.do_step(0.0, 1e-3)
    s.terminate()
    running = [m for m in s.log if "running in" in m]
    assert running and "running in the host's Python" in running[0], s.log
    assert f"sys.prefix {sys.prefix} " in running[0]


def _dynamic_symbols(lib: Path, which: str) -> set[str]:
    out = subprocess.run(["nm", "-D", which, str(lib)], capture_output=True, text=True, check=True)
    return {line.split()[-1].split("@")[0] for line in out.stdout.splitlines() if line.strip()}


def test_entry_library_exports_fmi_and_needs_no_python(oscillator_pair):
    """Loading the entry library can never fail on a Python symbol: it references none, and it
    exports exactly the FMI 2.0 co-simulation functions the shim has."""
    if shutil.which("nm") is None:
        pytest.skip("no nm")
    lib = oscillator_pair["mass"].dir / "binaries" / "linux64"
    entry, shim = lib / "oscillator_mass.so", lib / "oscillator_mass_pythonfmu.so"
    undefined = _dynamic_symbols(entry, "--undefined-only")
    assert not {s for s in undefined if s.startswith(("Py", "_Py"))}, undefined
    shim_fmi = {s for s in _dynamic_symbols(shim, "--defined-only") if s.startswith("fmi2")}
    assert _dynamic_symbols(entry, "--defined-only") == shim_fmi
    assert len(shim_fmi) == 34  # FMI 2.0: 25 common + 9 co-simulation functions


def test_recorded_environment_is_the_build_interpreter(oscillator_pair):
    text = (oscillator_pair["mass"].dir / "resources" / ENV_FILE).read_text()
    import tomllib
    env = tomllib.loads(text)   # the C parser's subset is valid TOML
    assert env["python_executable"] == sys.executable
    assert env["python_version"] == f"{sys.version_info.major}.{sys.version_info.minor}"
    assert Path(env["python_library"]).is_file()
    assert re.search(r"\bnumpy==\S+", env["requirements"])


# ------------------------------------------------------------------------------------------------
def _fails_cleanly(res: HostResult, *needles: str, rc: int = 3) -> None:
    assert res.rc == rc, f"rc={res.rc}\n{res.stderr}"   # a signal would give a negative rc
    assert "EXIT" in res.stderr                          # the host ran to its own end
    for n in needles:
        assert n in res.stderr, f"{n!r} not in:\n{res.stderr}"


def _mass_alone(oscillator_pair) -> Run:
    return Run({"mass": oscillator_pair["mass"]}, sets=[], connections=[],
               outputs=[("mass", "x1")], steps=3)


def test_missing_environment_folder(c_host, oscillator_pair, tmp_path):
    env = dict(CLEAN_ENV, PCOSIM_PYTHON_ENV=str(tmp_path / "no_such_env"))
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c", env)
    _fails_cleanly(res, "LOG [error]", "PCOSIM_PYTHON_ENV=", "no such environment", "Fix:",
                   "pip install", "numpy==")


def test_missing_libpython(c_host, oscillator_pair, tmp_path):
    env = dict(CLEAN_ENV, PCOSIM_PYTHON_LIB=str(tmp_path / "libpython3.11.so.1.0"))
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c", env)
    _fails_cleanly(res, "LOG [error]", "cannot load a Python", "no such file", "PCOSIM_PYTHON_LIB")


def test_fake_libpython(c_host, oscillator_pair, tmp_path):
    fake = tmp_path / "libpython_fake.so"
    src = tmp_path / "fake.c"
    src.write_text("int not_python(void) { return 0; }\n")
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(fake), str(src)], check=True)
    env = dict(CLEAN_ENV, PCOSIM_PYTHON_LIB=str(fake))
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c", env)
    _fails_cleanly(res, "LOG [error]", "not a Python library", "Py_IsInitialized")


def test_environment_without_numpy(c_host, oscillator_pair, tmp_path):
    """A bare venv of the same Python: the import error is logged with what to install."""
    venv = tmp_path / "bare_env"
    base = Path(sys.base_prefix) / "bin" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    subprocess.run([str(base), "-m", "venv", "--without-pip", str(venv)], check=True)
    env = dict(CLEAN_ENV, PCOSIM_PYTHON_ENV=str(venv))
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c", env)
    # numpy is first imported when the model is built (initialization mode): fmi2Error there
    _fails_cleanly(res, "No module named 'numpy'", f"sys.prefix {venv} ", "has no module 'numpy'",
                   f"{venv}/bin/python3 -m pip install numpy==", "cannot be used any more", rc=4)


def test_recorded_environment_not_on_machine(c_host, oscillator_pair, tmp_path):
    u = oscillator_pair["mass"]
    env_file = u.dir / "resources" / ENV_FILE
    text = env_file.read_text()
    env_file.write_text(re.sub(r'^python_executable = .*$', 'python_executable = "/opt/gone/bin/python"',
                               text, flags=re.M))
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c")
    _fails_cleanly(res, "not on this machine", "/opt/gone/bin/python", "PCOSIM_PYTHON_ENV")


def test_malformed_environment_file(c_host, oscillator_pair, tmp_path):
    env_file = oscillator_pair["mass"].dir / "resources" / ENV_FILE
    env_file.write_text(env_file.read_text() + "python_library = unquoted\n")
    res = run_c_host(c_host, _mass_alone(oscillator_pair), tmp_path / "c")
    _fails_cleanly(res, "bad Python environment file", ENV_FILE, "line")


def test_python_error_then_free_is_safe(c_host, oscillator_pair, tmp_path):
    """A model error (negative mass) in the C host: fmi2Error, logged reason, FreeInstance safe."""
    run = _mass_alone(oscillator_pair)
    run.sets = [("mass", "m1", -1.0)]
    res = run_c_host(c_host, run, tmp_path / "c")
    _fails_cleanly(res, "'m1_kg': must be > 0", "cannot be used any more", rc=4)
    # fmi2Error (3), not fmi2Fatal: only this instance is lost; the host then freed it safely
    assert re.search(r"^FAILED fmi2(Enter|Exit)InitializationMode mass status=3", res.stderr, re.M)


def test_percent_in_a_model_message_reaches_a_formatting_host(c_host, oscillator_pair, tmp_path):
    """The C host formats messages (vfprintf): a '%' from Python must not be read as a format."""
    run = _mass_alone(oscillator_pair)
    missing = tmp_path / "100%s_%n_data.toml"
    run.sets = [("mass", "config_file", str(missing))]
    res = run_c_host(c_host, run, tmp_path / "c")
    _fails_cleanly(res, str(missing), rc=4)


# ------------------------------------------------------------------------------------------------
def _measure() -> None:  # pragma: no cover - a report, not a test
    """Print what the entry library costs at load time (python -m tests.crosstool.test_c_host)."""
    import tempfile
    import time
    tmp = Path(tempfile.mkdtemp(prefix="pcosim_c_host_"))
    host = tmp / "fmi2_host"
    subprocess.run(["gcc", "-O2", f"-I{FMI2_HEADERS}", "-o", str(host), str(HOST_SOURCE), "-ldl"],
                   check=True)
    fmus = {label: unpack(build_fmu(n, tmp / "fmus"), tmp / n)
            for label, n in zip(("mass", "coupling"), DEMO)}
    run = _oscillator_run(fmus, steps=1)
    first, second, ready = [], [], []
    for _ in range(5):
        res = run_c_host(host, run, tmp / "c")
        t = res.times("instantiate")
        first.append(t["mass"])
        second.append(t["coupling"])
        ready.append(float(re.search(r"started by the FMU .* ready in (\S+) ms", res.stderr).group(1)))
    print(f"C host, first fmi2Instantiate (starts Python, imports the FMU): "
          f"median {np.median(first):.1f} ms")
    print(f"  of which the entry library (dlopen libpython, Py_InitializeFromConfig, shim): "
          f"median {np.median(ready):.1f} ms")
    print(f"C host, second FMU's fmi2Instantiate (interpreter running): "
          f"median {np.median(second):.1f} ms")
    from fmpy.fmi2 import FMU2Slave
    from cosim.slaves import FmuSlave
    s = FmuSlave("m", fmus["mass"].path)
    t0 = time.perf_counter()
    s.instantiate(0.0)
    t_host = (time.perf_counter() - t0) * 1e3
    ms = re.search(r"ready in (\S+) ms", " ".join(s.log))
    print(f"fmpy host (this process), first fmi2Instantiate: {t_host:.1f} ms, of which the entry "
          f"library {ms.group(1) if ms else '?'} ms")
    # the shim alone (as the FMUs were before): its own copy loaded directly, same FMU
    u = fmus["coupling"]
    d = tmp / "shim_only"
    shutil.copytree(u.dir, d)
    lib = d / "binaries" / "linux64"
    shutil.copy(lib / f"{u.identifier}_pythonfmu.so", lib / f"{u.identifier}.so")
    from ctypes import c_double, c_uint
    slaves = {}
    for label, folder in (("entry library", u.dir), ("shim only", d)):
        f = FMU2Slave(guid=u.guid, unzipDirectory=str(folder), modelIdentifier=u.identifier,
                      instanceName=label)
        f.instantiate()                                     # warm-up: imports done once
        slaves[label] = f
    inst = {k: [] for k in slaves}
    for _ in range(5):
        for label, f in slaves.items():
            t0 = time.perf_counter()
            c = f.fmi2Instantiate(label.encode(), 1, u.guid.encode(),
                                  f"file://{f.unzipDirectory}/resources".encode(),
                                  f.callbacks, 0, 0)
            inst[label].append((time.perf_counter() - t0) * 1e3)
            f.fmi2FreeInstance(c)
    per_call = {}
    vr, val = (c_uint * 1)(u.vr["Fc"]), (c_double * 1)()
    for label, f in slaves.items():
        n = 5000
        t0 = time.perf_counter()
        for _ in range(n):
            f.fmi2GetReal(f.component, vr, 1, val)
        per_call[label] = (time.perf_counter() - t0) / n * 1e6
    print(f"fmpy host, later fmi2Instantiate of oscillator_coupling: entry library "
          f"{np.median(inst['entry library']):.2f} ms, shim alone {np.median(inst['shim only']):.2f} ms")
    print(f"fmpy host, one fmi2GetReal: entry library {per_call['entry library']:.2f} us, "
          f"shim alone {per_call['shim only']:.2f} us "
          f"(ratio {per_call['entry library'] / per_call['shim only']:.3f})")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":  # pragma: no cover
    import fmpy.fmi1
    fmpy.fmi1._FMU.freeLibrary = lambda self: None
    _measure()
