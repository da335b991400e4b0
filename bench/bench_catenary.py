"""Catenary step cost, as ratios measured in one run (DESIGN.md section 7).

(a) one catenary step (contact moving at 250 km/h, time step 0.5 ms and 0.2 ms, default EN 50318
    catenary) relative to one banded solve of its effective matrix (same matrix, same run; blocks
    of steps and blocks of solves are interleaved so that machine load affects both alike). Linear
    formulation: two solves are timed, the one the step uses (unit-diagonal LDL^T form of the
    Cholesky factor, BLAS dtbsv) and LAPACK dpbtrs with the same Cholesky factor (the solve of
    earlier versions), so that step / dpbtrs compares with the ratios quoted before;
(b) cost per step at 10, 20 and 40 spans and the ratios to 10 spans (linear growth expected);
(c) the study's conditions (scenarios/seed_160kmh.toml: 160 km/h, step 0.5 ms): the head moves as
    the EN 50318 two-mass pantograph on a synthetic base motion (1.3, 3.7, 8.1 Hz, 20 mm), so that
    F_contact spans ~40-210 N and droppers slacken (~18 % of the steps); the catenary replays the
    recorded head inputs from a saved state (blocks of steps interleaved with blocks of solves).

Usage: .venv/bin/python bench/bench_catenary.py [--steps N] [--formulation linear|corotational]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from models.catenary_fe.model import CatenaryModel  # noqa: E402
from models.catenary_fe.params import load  # noqa: E402

SPEED = 250.0 / 3.6   # [m/s]
DT = 5.0e-4           # [s]
F_STATIC = 120.0      # [N]


def make(n_spans: int, formulation: str) -> tuple[CatenaryModel, float, float]:
    m = CatenaryModel(load(n_spans=n_spans, numerics__formulation=formulation))
    x0 = m.params.span_length * (n_spans // 2 - 1)
    out = m.initialize(0.0, {"x_pantograph": x0, "F_static": F_STATIC})
    return m, x0, out["z_head_eq"]


def time_steps(m, x0, zh, n, k0=0, dt=DT):
    """Seconds per step over n steps (head held at its static height, contact moving)."""
    t = time.perf_counter()
    for k in range(k0, k0 + n):
        m.step(k * dt, dt, {"x_pantograph": x0 + SPEED * (k + 1) * dt, "z_head": zh,
                            "v_head": 0.0, "y_head": 0.0})
    return (time.perf_counter() - t) / n


def time_solves(solver, n):
    """Seconds per solve of the step's kind (in place, one right-hand side)."""
    b = np.ones(solver.chol.shape[1])
    t = time.perf_counter()
    for _ in range(n):
        solver.solve_inplace(b)
    return (time.perf_counter() - t) / n


def time_solves_band(chol, n):
    """Seconds per banded Cholesky solve with a given factor (co-rotational matrix)."""
    from scipy.linalg.lapack import dpbtrs
    b = np.ones((chol.shape[1], 1), order="F")
    t = time.perf_counter()
    for _ in range(n):
        dpbtrs(chol, b)
    return (time.perf_counter() - t) / n


def seed_inputs(m, x0, n, dt=DT, speed=160.0 / 3.6, amp=0.02):
    """Head inputs of n steps from a coupled run with the EN 50318 two-mass pantograph on a
    synthetic base motion (the catenary m advances along; its state is returned to the start)."""
    from models.catenary_fe.validation import reference_pantograph
    pan = reference_pantograph()
    po = pan.initialize(0.0, {"z_base": 0.0, "z_head_eq": 0.0})
    co = m.initialize(0.0, {"x_pantograph": x0, "F_static": po["F_static"]})
    po = pan.initialize(0.0, {"z_base": 0.0, "z_head_eq": co["z_head_eq"]})
    co = m.initialize(0.0, {"x_pantograph": x0, "F_static": po["F_static"], "z_head": po["z_head"]})
    start, Fc, ins, F = m.get_state(), co["F_contact"], [], []
    w = 2.0 * np.pi
    for k in range(n):
        t = k * dt
        zb = amp * (np.sin(w * 1.3 * t) + 0.6 * np.sin(w * 3.7 * t + 1.0) + 0.3 * np.sin(w * 8.1 * t))
        po = pan.step(t, dt, {"F_contact": Fc, "z_base": float(zb)})
        d = {"x_pantograph": x0 + speed * (k + 1) * dt, "z_head": po["z_head"],
             "v_head": po["v_head"], "y_head": po["y_head"]}
        ins.append(d)
        Fc = m.step(t, dt, d)["F_contact"]
        F.append(Fc)
    m.set_state(start)
    return ins, np.array(F)


def replay(m, ins, k0, n, dt=DT):
    """Seconds per step replaying ins[k0:k0+n]."""
    t = time.perf_counter()
    for k in range(k0, k0 + n):
        m.step(k * dt, dt, ins[k])
    return (time.perf_counter() - t) / n


def seed_case(steps: int, blocks: int) -> None:
    m = CatenaryModel(load())
    x0 = 200.0
    ins, F = seed_inputs(m, x0, steps + 50)
    replay(m, ins, 0, 50)                           # warm the caches
    solver = m.dyn.effective_solver(DT)
    nb = steps // blocks
    ts, tv = [], []
    for i in range(blocks):
        ts.append(replay(m, ins, 50 + i * nb, nb))
        tv.append(time_solves(solver, nb))
    step, solve = float(np.median(ts)), float(np.median(tv))
    print(f"(c) study conditions: 10 spans, {m.dyn.u.size} DOF, dt = {DT * 1e3} ms, 160 km/h, "
          f"F_contact {F.min():.0f}-{F.max():.0f} N")
    print(f"    one step {step * 1e3:.3f} ms, one banded solve {solve * 1e3:.3f} ms -> step / "
          f"solve = {step / solve:.2f}, rest of the step {(step - solve) * 1e6:.0f} us")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="steps per measurement")
    ap.add_argument("--formulation", default="linear")
    a = ap.parse_args(argv)
    blocks = 5
    for dt in (DT, 2.0e-4):
        m, x0, zh = make(10, a.formulation)
        time_steps(m, x0, zh, 50, dt=dt)            # warm caches (factorisation of this dt)
        solver = m.dyn.effective_solver(dt) if a.formulation == "linear" else None
        ts, tv, tp, k = [], [], [], 50
        nb = a.steps // blocks
        for _ in range(blocks):
            ts.append(time_steps(m, x0, zh, nb, k, dt=dt))
            k += nb
            if solver is not None:
                tv.append(time_solves(solver, nb))
                tp.append(time_solves_band(solver.chol, nb))
            else:
                tv.append(time_solves_band(m.dyn.effective(dt), nb))
        step, solve = float(np.median(ts)), float(np.median(tv))
        print(f"(a) 10 spans, {m.dyn.u.size} DOF, formulation {a.formulation}, dt = "
              f"{dt * 1e3} ms, {SPEED * 3.6:.0f} km/h")
        print(f"    one step {step * 1e3:.3f} ms, one banded solve {solve * 1e3:.3f} ms "
              f"-> step / solve = {step / solve:.2f}")
        if tp:
            dp = float(np.median(tp))
            print(f"    dpbtrs (same Cholesky factor) {dp * 1e3:.3f} ms -> step / dpbtrs = "
                  f"{step / dp:.2f}, step's solve / dpbtrs = {solve / dp:.2f}")
    print("(b) cost per step vs number of spans")
    base = None
    for ns in (10, 20, 40):
        m, x0, zh = make(ns, a.formulation)
        time_steps(m, x0, zh, 50)
        c = float(np.median([time_steps(m, x0, zh, a.steps // blocks, 50 + i * a.steps // blocks)
                             for i in range(blocks)]))
        base = base or c
        print(f"    {ns:3d} spans ({m.dyn.u.size:6d} DOF): {c * 1e3:.3f} ms/step, "
              f"ratio to 10 spans {c / base:.2f} (spans ratio {ns / 10:.0f})")
    if a.formulation == "linear":
        seed_case(a.steps, blocks)


if __name__ == "__main__":
    main()
