"""Catenary step cost, as ratios measured in one run (DESIGN.md section 7).

(a) one catenary step (contact moving at 250 km/h, time step 0.5 ms and 0.2 ms, default EN 50318
    catenary) relative to one banded solve of its effective matrix (same matrix, same run; blocks
    of steps and blocks of solves are interleaved so that machine load affects both alike). Linear
    formulation: two solves are timed, the one the step uses (unit-diagonal LDL^T form of the
    Cholesky factor, BLAS dtbsv) and LAPACK dpbtrs with the same Cholesky factor (the solve of
    earlier versions), so that step / dpbtrs compares with the ratios quoted before;
(b) cost per step at 10, 20 and 40 spans and the ratios to 10 spans (linear growth expected).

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


if __name__ == "__main__":
    main()
