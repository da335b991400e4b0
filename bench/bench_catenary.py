"""Catenary step cost, as ratios measured in one run.

Linear formulation (the C core, models/catenary_fe/native/, and its numpy oracle linear.py):
(a) one native step (contact moving at 250 km/h, time steps 0.5 ms and 0.2 ms, default EN 50318
    catenary) relative to one band solve of its own K_eff (the solve the step uses: the twisted
    L D L^T of band.c, half-bandwidth 5, 4804 DOF) and to the floor of a one-ended solve (a plain
    C L D L^T of the same K_eff adding each row's x[i-1] term last, bench/floor_solve.c, gcc -O2:
    one dependent multiply-add per row; its result is checked against the core's), the same step
    through the core protocol (``CatenaryModel.step``: dicts, input checks, uplift outputs) and
    one step of the numpy oracle (LinearDynamics). Blocks of steps and blocks of solves are
    interleaved so that machine load affects all alike; times are the thread's CPU time, each
    figure the fastest block (the least disturbed one);
(b) cost per native step and the core's peak memory at 10, 20 and 40 spans, ratios to 10 spans
    (linear growth expected; memory measured as the peak RSS growth of a fresh process);
(c) time of construction + initialise for 10 spans (mesh, assembly, shape-finding,
    factorisations, static equilibrium; the library already compiled);
(d) the study's conditions (scenarios/seed_160kmh.toml: 160 km/h, step 0.5 ms): the head moves
    as the EN 50318 two-mass pantograph on a synthetic base motion (1.3, 3.7, 8.1 Hz, 20 mm), so
    that F_contact spans ~40-210 N and droppers slacken; the catenary replays the recorded head
    inputs from a saved state, native and numpy oracle, blocks interleaved with blocks of solves.

``--formulation corotational``: (a) and (b) for the co-rotational formulation (Python), against
LAPACK dpbtrs with its effective matrix.

Usage: .venv/bin/python bench/bench_catenary.py [--steps N] [--formulation linear|corotational]
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from models.catenary_fe.linear import LinearDynamics  # noqa: E402
from models.catenary_fe.model import CatenaryModel  # noqa: E402
from models.catenary_fe.native_core import NativeCatenary  # noqa: E402
from models.catenary_fe.params import load  # noqa: E402
from models.catenary_fe.system import build_system  # noqa: E402

SPEED = 250.0 / 3.6   # [m/s]
DT = 5.0e-4           # [s]
F_STATIC = 120.0      # [N]
BLOCKS = 7
# CPU time of this thread: on a shared machine the time spent descheduled does not count (wall
# time through perf_counter was up to 10x off on the loaded 2-core test machine)
_clock = time.thread_time


def start_x(n_spans: int) -> float:
    return 60.0 * (n_spans // 2 - 1)


def native(n_spans: int):
    c = NativeCatenary(load(n_spans=n_spans))
    x0 = start_x(n_spans)
    (_, _, _, zh), = c.initialize(0.0, [x0], [F_STATIC])
    return c, x0, zh


def oracle(n_spans: int):
    d = LinearDynamics(build_system(load(n_spans=n_spans)))
    x0 = start_x(n_spans)
    d.solve_static(x0, F_STATIC)
    return d, x0, d.wire_height(x0) + F_STATIC / d.kc


def model(n_spans: int, formulation: str = "linear"):
    m = CatenaryModel(load(n_spans=n_spans, numerics__formulation=formulation))
    x0 = start_x(n_spans)
    zh = m.initialize(0.0, {"x_pantograph": x0, "F_static": F_STATIC})["z_head_eq"]
    return m, x0, zh


def steps_native(c, x0, zh, k0, n, dt):
    step = c.step1
    t = _clock()
    for k in range(k0, k0 + n):
        step(k * dt, dt, x0 + SPEED * (k + 1) * dt, zh, 0.0, 0.0)
    return (_clock() - t) / n


def steps_oracle(d, x0, zh, k0, n, dt):
    t = _clock()
    for k in range(k0, k0 + n):
        d.advance(dt, x0 + SPEED * (k + 1) * dt, zh)
    return (_clock() - t) / n


def steps_model(m, x0, zh, k0, n, dt):
    t = _clock()
    for k in range(k0, k0 + n):
        m.step(k * dt, dt, {"x_pantograph": x0 + SPEED * (k + 1) * dt, "z_head": zh,
                            "v_head": 0.0, "y_head": 0.0})
    return (_clock() - t) / n


def solves_native(c, dt, n):
    """Seconds per band solve of K_eff(dt) (pc_catenary_solve_effective, one bare ctypes call
    each, the vector's pointer made once). The right-hand side is refreshed before each solve
    (a copy of 8 n bytes, counted): solving the previous solution again would drive the values
    into subnormal numbers, which are far slower."""
    import ctypes
    from models.catenary_fe.native_core import library
    b0 = np.full(c.n, 100.0)
    b = b0.copy()
    ptr = b.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    solve, h, copy = library().pc_catenary_solve_effective, c._h, np.copyto
    t = _clock()
    for _ in range(n):
        copy(b, b0)
        solve(h, dt, ptr)
    return (_clock() - t) / n


class FloorSolve:
    """The one-ended plain C L D L^T solve of K_eff(dt) (bench/floor_solve.c)."""

    def __init__(self, c, dt: float):
        import ctypes
        import tempfile
        p = load()
        self._tmp = tempfile.TemporaryDirectory(prefix="pcosim_floor_")   # removed with self
        lib_path = Path(self._tmp.name) / "floor_solve.so"
        subprocess.run(["gcc", "-std=c99", "-O2", "-shared", "-fPIC", "-o", str(lib_path),
                        str(ROOT / "bench" / "floor_solve.c")], check=True)
        self.lib = ctypes.CDLL(str(lib_path))
        K, M = c.band_matrices()
        alpha, beta = p.rayleigh_alpha, p.rayleigh_beta
        ab = (1.0 + 2.0 * beta / dt) * K + (4.0 / dt**2 + 2.0 * alpha / dt) * M
        self.n = c.n
        self.ab = np.ascontiguousarray(ab)
        self.L = np.zeros(self.n * 5)
        self.dinv = np.zeros(self.n)
        dp = ctypes.POINTER(ctypes.c_double)
        self.ptr = lambda a: a.ctypes.data_as(dp)
        self.lib.floor_factor(ctypes.c_int(self.n), self.ptr(self.ab), self.ptr(self.L),
                              self.ptr(self.dinv))
        b = np.full(self.n, 100.0)
        x = b.copy()
        self.lib.floor_solve(ctypes.c_int(self.n), self.ptr(self.L), self.ptr(self.dinv),
                             self.ptr(x))
        y = b.copy()
        c.solve_effective(dt, y)
        self.check = float(np.max(np.abs(x - y)) / np.max(np.abs(y)))

    def solves(self, n: int) -> float:
        import ctypes
        b0 = np.full(self.n, 100.0)
        b = b0.copy()
        solve, N, L, d, x = (self.lib.floor_solve, ctypes.c_int(self.n), self.ptr(self.L),
                             self.ptr(self.dinv), self.ptr(b))
        copy = np.copyto
        t = _clock()
        for _ in range(n):
            copy(b, b0)
            solve(N, L, d, x)
        return (_clock() - t) / n


def solves_dpbtrs(chol, n):
    from scipy.linalg.lapack import dpbtrs
    b = np.ones((chol.shape[1], 1), order="F")
    t = _clock()
    for _ in range(n):
        dpbtrs(chol, b)
    return (_clock() - t) / n


def case_a(steps: int) -> None:
    nb = steps // BLOCKS
    for dt in (DT, 2.0e-4):
        c, x0, zh = native(10)
        m, _, _ = model(10)
        d, _, zd = oracle(10)
        steps_native(c, x0, zh, 0, 50, dt)             # warm: factorisation of this dt
        steps_model(m, x0, zh, 0, 50, dt)
        steps_oracle(d, x0, zd, 0, 50, dt)
        floor = FloorSolve(c, dt)
        tn, tm, to, tv, tf = [], [], [], [], []
        k = 50
        for _ in range(BLOCKS):
            tn.append(steps_native(c, x0, zh, k, nb, dt))
            tv.append(solves_native(c, dt, nb))
            tf.append(floor.solves(nb))
            tm.append(steps_model(m, x0, zh, k, nb, dt))
            to.append(steps_oracle(d, x0, zd, k, nb, dt))
            k += nb
        sn, sv, sm, so, sf = (float(np.min(v)) for v in (tn, tv, tm, to, tf))
        print(f"(a) 10 spans, {c.n} DOF, dt = {dt * 1e3} ms, {SPEED * 3.6:.0f} km/h")
        print(f"    native step {sn * 1e6:.1f} us, one band solve of its K_eff {sv * 1e6:.1f} us "
              f"-> step / solve = {sn / sv:.2f}")
        print(f"    one-ended plain L D L^T solve (floor of a one-ended solve) {sf * 1e6:.1f} us "
              f"-> twisted solve / floor = {sv / sf:.2f}, step / floor = {sn / sf:.2f} "
              f"(floor's result vs the core's: {floor.check:.1e} relative)")
        print(f"    through CatenaryModel.step {sm * 1e6:.1f} us ({sm / sn:.2f} x the native "
              f"step); numpy oracle step {so * 1e6:.1f} us -> oracle / native = {so / sn:.1f}")


_MEM_CHILD = """
import json, resource, sys, time
sys.path.insert(0, {root!r})
from models.catenary_fe.native_core import NativeCatenary, library
from models.catenary_fe.params import load
library()
p = load(n_spans={ns})
def rss():
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * resource.getpagesize()
before = rss()
peak0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
c = NativeCatenary(p)
(_, _, _, zh), = c.initialize(0.0, [{x0}], [120.0])
for k in range(200):
    c.step1(k * 5e-4, 5e-4, {x0} + 69.4 * (k + 1) * 5e-4, zh, 0.0, 0.0)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(peak - max(before, peak0) if peak > peak0 else rss() - before))
"""


def peak_memory(n_spans: int) -> float | None:
    """Peak RSS growth [bytes] of a fresh process building and stepping the native core."""
    if not Path("/proc/self/statm").exists():
        return None
    code = _MEM_CHILD.format(root=str(ROOT), ns=n_spans, x0=start_x(n_spans))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    return float(json.loads(out.stdout)) if out.returncode == 0 else None


def case_b(steps: int, formulation: str) -> None:
    """Blocks of steps of the three line lengths interleaved (the same machine load for all)."""
    print("(b) cost per step and peak memory vs number of spans")
    nb = steps // BLOCKS
    spans = (10, 20, 40)
    if formulation == "linear":
        cases = {ns: native(ns) for ns in spans}
        run, k0 = steps_native, 50
    else:
        cases = {ns: model(ns, formulation) for ns in spans}
        run, k0 = steps_model, 20
    for c, x0, zh in cases.values():
        run(c, x0, zh, 0, k0, DT)
    times = {ns: [] for ns in spans}
    for i in range(BLOCKS):
        for ns, (c, x0, zh) in cases.items():
            times[ns].append(run(c, x0, zh, k0 + i * nb, nb, DT))
    base = mbase = None
    for ns in spans:
        c = cases[ns][0]
        cost = float(np.min(times[ns]))
        n = c.n if formulation == "linear" else c.dyn.u.size
        mem = peak_memory(ns) if formulation == "linear" else None
        base = base or cost
        line = (f"    {ns:3d} spans ({n:6d} DOF): {cost * 1e6:.1f} us/step, ratio to 10 spans "
                f"{cost / base:.2f} (spans ratio {ns / 10:.0f})")
        if mem:
            mbase = mbase or mem
            line += f"; peak memory {mem / 2**20:.2f} MiB, ratio {mem / mbase:.2f}"
        print(line)


def case_c() -> None:
    p = load()
    NativeCatenary(load(n_spans=2))                    # library compiled and loaded
    ts = []
    for _ in range(5):
        t = _clock()
        c = NativeCatenary(p)
        c.initialize(0.0, [200.0], [F_STATIC])
        ts.append(_clock() - t)
    print(f"(c) new + initialise, 10 spans ({c.n} DOF, {c.nd} droppers): "
          f"{np.min(ts) * 1e3:.1f} ms (fastest of 5, median {np.median(ts) * 1e3:.1f} ms; "
          f"goal <= 50 ms)")


def seed_inputs(m, x0, n, dt=DT, speed=160.0 / 3.6, amp=0.02):
    """Head inputs of n steps from a coupled run with the EN 50318 two-mass pantograph on a
    synthetic base motion (the catenary m advances along; its state is returned to the start)."""
    from pcosim.catenary_validation import reference_pantograph
    pan = reference_pantograph()
    po = pan.initialize(0.0, {"z_base": 0.0, "z_head_eq": 0.0})
    co = m.initialize(0.0, {"x_pantograph": x0, "F_static": po["F_static"]})
    po = pan.initialize(0.0, {"z_base": 0.0, "z_head_eq": co["z_head_eq"]})
    co = m.initialize(0.0, {"x_pantograph": x0, "F_static": po["F_static"],
                            "z_head": po["z_head"]})
    start, Fc, ins, F = m.get_state(), co["F_contact"], [], []
    w = 2.0 * np.pi
    for k in range(n):
        t = k * dt
        zb = amp * (np.sin(w * 1.3 * t) + 0.6 * np.sin(w * 3.7 * t + 1.0)
                    + 0.3 * np.sin(w * 8.1 * t))
        po = pan.step(t, dt, {"F_contact": Fc, "z_base": float(zb)})
        d = {"x_pantograph": x0 + speed * (k + 1) * dt, "z_head": po["z_head"],
             "v_head": po["v_head"], "y_head": po["y_head"]}
        ins.append(d)
        Fc = m.step(t, dt, d)["F_contact"]
        F.append(Fc)
    m.set_state(start)
    return ins, np.array(F), po["F_static"]


def replay(m, ins, k0, n, dt=DT):
    t = _clock()
    for k in range(k0, k0 + n):
        m.step(k * dt, dt, ins[k])
    return (_clock() - t) / n


def replay_oracle(d, ins, k0, n, dt=DT):
    t = _clock()
    for k in range(k0, k0 + n):
        d.advance(dt, ins[k]["x_pantograph"], ins[k]["z_head"])
    return (_clock() - t) / n


def case_d(steps: int) -> None:
    m = CatenaryModel(load())
    x0 = 200.0
    ins, F, Fs = seed_inputs(m, x0, steps + 50)
    d = LinearDynamics(build_system(load()))
    d.solve_static(x0, Fs)
    replay(m, ins, 0, 50)
    replay_oracle(d, ins, 0, 50)
    nb = steps // BLOCKS
    ts, to, tv = [], [], []
    for i in range(BLOCKS):
        ts.append(replay(m, ins, 50 + i * nb, nb))
        to.append(replay_oracle(d, ins, 50 + i * nb, nb))
        tv.append(solves_native(m.dyn, DT, nb))
    step, orc, solve = (float(np.min(v)) for v in (ts, to, tv))
    print(f"(d) study conditions: 10 spans, {m.dyn.n} DOF, dt = {DT * 1e3} ms, 160 km/h, "
          f"F_contact {F.min():.0f}-{F.max():.0f} N")
    print(f"    CatenaryModel.step {step * 1e6:.1f} us, one band solve {solve * 1e6:.1f} us -> "
          f"step / solve = {step / solve:.2f}; numpy oracle step {orc * 1e6:.1f} us "
          f"-> oracle / native = {orc / step:.1f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="steps per measurement")
    ap.add_argument("--formulation", default="linear", choices=("linear", "corotational"))
    a = ap.parse_args(argv)
    if a.formulation == "linear":
        case_a(a.steps)
        case_b(a.steps, "linear")
        case_c()
        case_d(a.steps)
        return
    nb = a.steps // BLOCKS
    m, x0, zh = model(10, a.formulation)
    steps_model(m, x0, zh, 0, 20, DT)
    ts, tv = [], []
    for i in range(BLOCKS):
        ts.append(steps_model(m, x0, zh, 20 + i * nb, nb, DT))
        tv.append(solves_dpbtrs(m.dyn.effective(DT), nb))
    step, solve = float(np.min(ts)), float(np.min(tv))
    print(f"(a) 10 spans, {m.dyn.u.size} DOF, co-rotational, dt = {DT * 1e3} ms: one step "
          f"{step * 1e3:.3f} ms, one dpbtrs solve {solve * 1e3:.3f} ms -> {step / solve:.2f}")
    case_b(a.steps, a.formulation)


if __name__ == "__main__":
    main()
