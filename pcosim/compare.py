"""`pcosim compare`: which master-algorithm setting gives converged statistics at least cost.

A grid of algorithm (Jacobi, Gauss–Seidel) × fixed-point iteration (off/on) × extrapolation
order × communication step × step rejection (off/on) is run on a scenario (as a study, on Dask).
Each run's contact-force statistics are compared with a reference solution: Gauss–Seidel with
fixed-point iteration and linear extrapolation at half the smallest step of the grid (the
tightest coupling at the smallest step). The error of a run is the largest relative deviation of
F_m, σ, max and min (20 Hz low-pass, analysis section) from the reference [-].

The engine's other algorithms join the grid as named settings (:func:`algorithm_runs`): the
adaptive step (``--adaptive RTOLS``: coupling-error estimate, with rollback), the energy-residual
step control as libcosim's ECCO does it (``--ecco RTOLS``: no rollback, on the power bond
``--bond FORCE,VELOCITY``), NEPCE (``--nepce``: at every step of the grid) and the
interface-Jacobian coupling (``--jacobian SOURCES``: the linearly implicit step, Gauss–Seidel
predictor, at every step and extrapolation order of the grid, each Jacobian source given —
``fd``, ``fmu``, ``auto`` —, refreshed every ``--jacobian-refresh`` steps; with extrapolation
≥ 1 the components of ``--jacobian-end-value`` hold their loop inputs at the end value). An
adaptive
setting starts at the grid's largest step; its "dt" in the table and plots is its mean step.
``--substep COMPONENT.PARAMETER=DT`` sets that parameter (e.g. the catenary's ``dt_internal``)
to DT in every run whose communication step exceeds DT (the reference included).

Written: ``compare.csv``, ``compare.md`` (table + conclusion: the cheapest setting within 1 %),
``error_vs_dt.png`` (with the fitted order of each setting), ``error_vs_wall.png``.
"""
from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np

from cosim.errors import PcosimError

from .study import run_study, write_table

METRICS = ("mean_contact_force_N", "std_contact_force_N", "actual_max_N", "actual_min_N")


def label(row: dict) -> str:
    if row.get("label"):
        return row["label"]
    alg = "GS" if row["algorithm.name"] == "gauss-seidel" else "J"
    it = "+iter" if row["algorithm.iteration.enabled"] else ""
    rej = "+rej" if row["algorithm.rejection.enabled"] else ""
    return f"{alg}{it} ext{row['algorithm.extrapolation']}{rej}"


def grid(dts, algorithms=("jacobi", "gauss-seidel"), extrapolations=(0, 1),
         iterations=(False, True), rejections=(False,), stop_time=None) -> list[dict]:
    runs = []
    for alg, ext, it, rej, dt in itertools.product(algorithms, extrapolations, iterations,
                                                   rejections, dts):
        ov = {"algorithm.name": alg, "algorithm.extrapolation": ext,
              "algorithm.iteration.enabled": it, "algorithm.rejection.enabled": rej,
              "simulation.dt": dt}
        if stop_time:
            ov["simulation.stop_time"] = stop_time
        runs.append(ov)
    return runs


def algorithm_runs(dts, adaptive=(), ecco=(), nepce=False, bond=None, algorithm="gauss-seidel",
                   stop_time=None, jacobian=(), jacobian_refresh=1,
                   extrapolations=(0,), jacobian_end_value=()) -> list[dict]:
    """Override sets of the adaptive, ECCO-like and NEPCE settings (each with a ``label``)."""
    runs = []
    bonds = [{"force": bond[0], "velocity": bond[1]}] if bond else None
    if (ecco or nepce) and not bonds:
        raise PcosimError("--ecco and --nepce need --bond FORCE,VELOCITY (a power bond)")
    base = {"algorithm.name": algorithm, "algorithm.iteration.enabled": False,
            "algorithm.rejection.enabled": False, "simulation.dt": max(dts)}
    if stop_time:
        base["simulation.stop_time"] = stop_time
    for rtol in adaptive:
        runs.append({**base, "algorithm.extrapolation": 0, "algorithm.adaptive.enabled": True,
                     "algorithm.adaptive.rtol": rtol, "algorithm.adaptive.atol": 1e-2,
                     "algorithm.adaptive.dt_min": min(dts) / 16,
                     "algorithm.adaptive.dt_max": 4 * max(dts),
                     "label": f"adaptive rtol={rtol:g}"})
    for rtol in ecco:
        runs.append({**base, "algorithm.extrapolation": 0, "algorithm.power_bonds": bonds,
                     "algorithm.adaptive.enabled": True, "algorithm.adaptive.estimate": "energy",
                     "algorithm.adaptive.reject": False, "algorithm.adaptive.rtol": rtol,
                     "algorithm.adaptive.energy_atol": 1e-5,
                     "algorithm.adaptive.dt_min": min(dts) / 16,
                     "algorithm.adaptive.dt_max": 4 * max(dts),
                     "label": f"ECCO-like rtol={rtol:g}"})
    if nepce:
        for dt in dts:
            runs.append({**base, "algorithm.extrapolation": 0, "algorithm.power_bonds": bonds,
                         "algorithm.nepce.enabled": True, "algorithm.nepce.v_floor": 0.05,
                         "simulation.dt": dt, "label": "GS ext0 NEPCE"})
    every = f" every {jacobian_refresh}" if jacobian_refresh > 1 else ""
    for source, ext, dt in itertools.product(jacobian, extrapolations, dts):
        end = ""
        ov = {**base, "algorithm.extrapolation": ext, "algorithm.jacobian.enabled": True,
              "algorithm.jacobian.source": source,
              "algorithm.jacobian.refresh_every": jacobian_refresh, "simulation.dt": dt}
        if jacobian_end_value and ext:   # (order 0 holds every input at its end value anyway)
            ov["algorithm.jacobian.end_value"] = list(jacobian_end_value)
            end = f" end:{'+'.join(jacobian_end_value)}"
        runs.append({**ov, "label": f"GS ext{ext} lin.-implicit {source}{every}{end}"})
    return runs


def with_substep(runs: list[dict], substep) -> list[dict]:
    """``substep`` = (component, parameter, dt_max): that parameter = dt_max in every run whose
    step exceeds it."""
    if not substep:
        return runs
    comp, param, dt_max = substep
    return [{**r, f"components.{comp}.parameters.{param}": dt_max}
            if r["simulation.dt"] > dt_max * (1 + 1e-9) else r for r in runs]


def reference_run(dts, stop_time=None, reference_dt=None) -> dict:
    ov = {"algorithm.name": "gauss-seidel", "algorithm.extrapolation": 1,
          "algorithm.iteration.enabled": True, "algorithm.rejection.enabled": False,
          "simulation.dt": reference_dt or min(dts) / 2}
    if stop_time:
        ov["simulation.stop_time"] = stop_time
    return ov


def relative_error(row: dict, ref: dict) -> float:
    errs = [abs(float(row[m]) - float(ref[m])) / max(abs(float(ref[m])), 1e-9) for m in METRICS]
    return float(max(errs))


def fitted_order(dts, errors) -> float:
    dts, errors = np.asarray(dts, float), np.asarray(errors, float)
    ok = errors > 0
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(dts[ok]), np.log(errors[ok]), 1)[0])


def run_compare(scenario: str | Path, out: str | Path, dts=(1e-3, 5e-4, 2.5e-4), **kw) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    workers = kw.pop("workers", 2)
    scheduler = kw.pop("scheduler", None)
    reference_dt = kw.pop("reference_dt", None)
    substep = kw.pop("substep", None)
    extra = algorithm_runs(dts, kw.pop("adaptive", ()), kw.pop("ecco", ()),
                           kw.pop("nepce", False), kw.pop("bond", None),
                           stop_time=kw.get("stop_time"), jacobian=kw.pop("jacobian", ()),
                           jacobian_refresh=kw.pop("jacobian_refresh", 1),
                           jacobian_end_value=kw.pop("jacobian_end_value", ()),
                           extrapolations=kw.get("extrapolations", (0,)))
    runs = with_substep(grid(dts, **kw) + extra, substep)
    ref = with_substep([reference_run(dts, kw.get("stop_time"), reference_dt)], substep)[0]
    table = run_study(None, out, scheduler, workers,
                      runs=[{k: v for k, v in r.items() if k != "label"} for r in runs] + [ref],
                      scenario=Path(scenario))
    ref_row = table[-1]
    if ref_row["status"] != "ok":
        raise RuntimeError(f"the reference run failed: {ref_row['error']}")
    rows = []
    for ov, row in zip(runs, table[:-1]):
        rec = {**row, "setting": label(ov)}
        if ov.get("algorithm.adaptive.enabled") and row["status"] == "ok":
            rec["simulation.dt"] = float(row["simulated_time_s"]) / max(1, int(row["steps"]))
        rec["error"] = relative_error(row, ref_row) if row["status"] == "ok" else float("nan")
        rows.append(rec)
    write_table(out / "compare.csv", rows)
    settings = sorted({r["setting"] for r in rows})
    fits = {}
    for s in settings:
        sel = [r for r in rows if r["setting"] == s and np.isfinite(r["error"])]
        fits[s] = fitted_order([r["simulation.dt"] for r in sel], [r["error"] for r in sel])
    converged = [r for r in rows if np.isfinite(r["error"]) and r["error"] <= 0.01]
    best = min(converged, key=lambda r: float(r["wall_time_s"])) if converged else None
    conclusion = {
        "reference": {k: ref_row[k] for k in ("algorithm.name", "simulation.dt")},
        "reference_setting": "GS+iter ext1 at dt = %.3g s" % ref["simulation.dt"],
        "best_within_1_percent": None if best is None else {
            "setting": best["setting"], "dt_s": best["simulation.dt"],
            "error": best["error"], "wall_time_s": float(best["wall_time_s"])},
        "fitted_orders": fits,
    }
    (out / "compare.json").write_text(json.dumps(conclusion, indent=1, default=float))
    _plots(out, rows, settings, fits)
    _markdown(out, rows, conclusion)
    return conclusion


def _plots(out: Path, rows, settings, fits) -> None:
    from .plotting.contact import plot_error_vs
    xs, es, ws = {}, {}, {}
    for s in settings:
        sel = sorted((r for r in rows if r["setting"] == s and np.isfinite(r["error"])
                      and r["error"] > 0), key=lambda r: r["simulation.dt"])
        if sel:
            xs[s] = [r["simulation.dt"] for r in sel]
            es[s] = [r["error"] for r in sel]
            ws[s] = [float(r["wall_time_s"]) for r in sel]
    plot_error_vs(xs, es, out / "error_vs_dt.png", "communication step dt [s]", fits,
                  "Error of the contact-force statistics vs step")
    plot_error_vs(ws, es, out / "error_vs_wall.png", "wall time [s]", None,
                  "Error of the contact-force statistics vs cost")


def _markdown(out: Path, rows, conclusion) -> None:
    lines = ["# Master-algorithm comparison", "",
             f"Reference: {conclusion['reference_setting']}.", "",
             "| setting | dt [s] | error [%] | F_m [N] | σ [N] | wall [s] | steps | rejected |",
             "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["setting"], -r["simulation.dt"])):
        err = f"{100 * r['error']:.3g}" if np.isfinite(r["error"]) else r.get("status")
        fm = r.get("mean_contact_force_N", "")
        sd = r.get("std_contact_force_N", "")
        lines.append(f"| {r['setting']} | {r['simulation.dt']:.3g} | {err} | "
                     f"{float(fm):.2f} | {float(sd):.2f} | {float(r['wall_time_s']):.1f} | "
                     f"{r['steps']} | {r['rejected_steps']} |" if r["status"] == "ok" else
                     f"| {r['setting']} | {r['simulation.dt']:.3g} | failed | | | | | |")
    lines += ["", "Fitted orders (slope of log error vs log dt): " + ", ".join(
        f"{k}: {v:.2f}" for k, v in conclusion["fitted_orders"].items()), ""]
    best = conclusion["best_within_1_percent"]
    lines.append("**Cheapest setting within 1 % of the reference:** " + (
        f"{best['setting']} at dt = {best['dt_s']:.3g} s ({100 * best['error']:.2f} %, "
        f"{best['wall_time_s']:.1f} s wall)" if best else "none of the grid"))
    lines += ["", "![error vs dt](error_vs_dt.png)", "", "![error vs wall](error_vs_wall.png)"]
    (out / "compare.md").write_text("\n".join(lines))
