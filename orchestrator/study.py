"""Parameter studies on Dask: sweeps of any scenario key, each run isolated, resumable.

Study file (TOML)::

    name = "speed sweep"
    scenario = "../scenarios/seed_160kmh.toml"   # relative to the study file
    [settings]                                    # fixed overrides for every run
    "simulation.stop_time" = 4.0
    [sweep]                                       # the cartesian product of these lists
    "components.vehicle.parameters.speed" = [33.33, 44.44]
    "algorithm.name" = ["jacobi", "gauss-seidel"]

Keys are dotted scenario keys (the same as in the scenario file). Every run is a separate task:
``pcosim run`` of the scenario with its overrides into ``OUT/runs/<id>/``, where the id is a hash
of the overrides. A run whose ``summary.json`` exists is not repeated (resume after a crash or
with a longer sweep). A failing run writes ``error.txt`` and is reported; the others go on.
Results: ``OUT/study.csv`` (one row per run: overrides, status, summary figures) and a plot per
swept parameter of the contact-force statistics.

Runs go to a Dask local cluster of processes by default (FMUs of different runs never share an
interpreter), or to an existing cluster with ``--scheduler ADDRESS``.
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
from pathlib import Path
from typing import Any

from .errors import ScenarioError, did_you_mean
from .scenario import read_toml

STUDY_KEYS = {"name", "scenario", "settings", "sweep", "description"}
SUMMARY_FIELDS = ("mean_contact_force_N", "std_contact_force_N", "statistical_max_N",
                  "statistical_min_N", "actual_max_N", "actual_min_N", "max_uplift_at_support_m",
                  "pantograph_vertical_amplitude_m", "contact_loss_percent", "steps",
                  "rejected_steps", "iterations", "wall_time_s", "simulated_time_s")


def run_id(overrides: dict[str, Any]) -> str:
    blob = json.dumps(overrides, sort_keys=True, default=str).encode()
    return hashlib.sha1(blob).hexdigest()[:12]


def load_study(path: str | Path) -> tuple[dict, Path, list[dict]]:
    """(study table, scenario path, list of override dicts — one per run)."""
    path = Path(path)
    data = read_toml(path, "study")
    for key in data:
        if key not in STUDY_KEYS:
            raise ScenarioError(f"{path}: unknown key '{key}'{did_you_mean(key, STUDY_KEYS)}")
    if "scenario" not in data:
        raise ScenarioError(f"{path}: 'scenario' is missing")
    scenario = (path.parent / data["scenario"]).resolve()
    sweep = data.get("sweep", {})
    for k, v in sweep.items():
        if not isinstance(v, list) or not v:
            raise ScenarioError(f"{path}: 'sweep.{k}' must be a non-empty list")
    settings = data.get("settings", {})
    keys = list(sweep)
    runs = [{**settings, **dict(zip(keys, combo))}
            for combo in itertools.product(*(sweep[k] for k in keys))]
    return data, scenario, runs


def summary_row(summary: dict) -> dict:
    """Status and figures of a finished run ("no figures": it ran, but has no quality figures,
    e.g. it ended before the analysis section was passed)."""
    if "report_error" in summary:
        return {**summary, "status": "no figures", "error": summary["report_error"]}
    return {**summary, "status": "ok"}


def execute_run(scenario: str, overrides: dict, out_dir: str) -> dict:
    """One run, in a fresh Python process (started by the Dask worker).

    A separate process per run: an FMU that failed leaves pythonfmu's shim in a state that must
    not be shared with the next run, and no run can disturb another's interpreter.
    """
    import subprocess
    import sys
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "overrides.json").write_text(json.dumps(overrides, indent=1, default=str))
    cmd = [sys.executable, "-m", "orchestrator.cli", "run", scenario, "--out", str(out), "--quiet"]
    for key, value in overrides.items():
        cmd += ["--set", f"{key}={json.dumps(value)}"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    summary = out / "summary.json"
    if proc.returncode == 0 and summary.is_file():
        return summary_row(json.loads(summary.read_text()))
    lines = proc.stderr.strip().splitlines()
    first = next((i for i, ln in enumerate(lines) if ln.startswith("pcosim: error:")), None)
    message = (" | ".join(lines[first:])[:600] if first is not None else
               (lines[-1] if lines else f"exit code {proc.returncode}, no output"))
    (out / "error.txt").write_text(proc.stdout + "\n" + proc.stderr)
    return {"status": "failed", "error": message}


def _client(scheduler: str | None, workers: int):
    from dask.distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster), cluster


def run_study(path: str | Path, out: str | Path, scheduler: str | None = None,
              workers: int = 2, runs: list[dict] | None = None,
              scenario: Path | None = None) -> list[dict]:
    """Execute a study (or an explicit list of runs of ``scenario``); returns one row per run."""
    swept: list[str] = []
    if runs is None:
        data, scenario, runs = load_study(path)
        swept = list(data.get("sweep", {}))
    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    rows: list[dict | None] = [None] * len(runs)
    todo = []
    for i, ov in enumerate(runs):
        rid = run_id(ov)
        done = out / "runs" / rid / "summary.json"
        if done.is_file():
            rows[i] = {**summary_row(json.loads(done.read_text())), "resumed": True}
        else:
            todo.append((i, rid, ov))
    if todo:
        client, cluster = _client(scheduler, workers)
        try:
            futures = [client.submit(execute_run, str(scenario), ov, str(out / "runs" / rid),
                                     key=f"run-{rid}", pure=False) for _, rid, ov in todo]
            for (i, _, _), fut in zip(todo, futures):
                try:
                    rows[i] = fut.result()
                except Exception as exc:  # the worker itself died
                    rows[i] = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    table = []
    for ov, row in zip(runs, rows):
        rec = {"run_id": run_id(ov), **{k: ov[k] for k in ov}, "status": row.get("status"),
               "error": row.get("error", "")}
        rec.update({k: row.get(k, "") for k in SUMMARY_FIELDS})
        table.append(rec)
    write_table(out / "study.csv", table)
    plot_sweeps(out, table, swept, parameter_units(scenario, swept))
    return table


def parameter_units(scenario, keys) -> dict[str, str]:
    """Unit of each swept ``components.<name>.parameters.<p>`` key, as the component's slave
    declares it (for the plot labels); keys without one are left out."""
    from .execution import open_slave
    from .scenario import load_scenario
    units: dict[str, str] = {}
    try:
        comps = {c.name: c for c in load_scenario(Path(scenario)).components}
    except Exception:   # the runs have reported any scenario error already
        return units
    for key in keys:
        parts = key.split(".")
        comp = comps.get(parts[1]) if len(parts) == 4 and parts[0] == "components" else None
        if comp is None or parts[2] != "parameters":
            continue
        try:
            var = open_slave(comp, build_missing=False).variables.get(parts[3])
        except Exception:
            continue
        if var is not None and var.unit:
            units[key] = var.unit
    return units


def write_table(path: Path, table: list[dict]) -> None:
    fields: list[str] = []
    for row in table:
        for k in row:
            if k not in fields:
                fields.append(k)
    with Path(path).open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(table)


def plot_sweeps(out: Path, table: list[dict], swept: list[str],
                units: dict[str, str] | None = None) -> list[Path]:
    """One figure per swept parameter: F_m (with max and min) and σ against its values, one
    line per combination of the other swept parameters."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import save_figure
    paths = []
    ok = [r for r in table if r["status"] == "ok" and r.get("mean_contact_force_N") != ""]
    for key in swept:
        values = sorted({r[key] for r in ok}, key=lambda v: (isinstance(v, str), v))
        if not values:
            continue
        numeric = all(isinstance(v, (int, float)) for v in values)
        others = [k for k in swept if k != key]
        groups: dict[tuple, list[dict]] = {}
        for r in ok:
            groups.setdefault(tuple(r[k] for k in others), []).append(r)
        fig, (ax_f, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2))
        for combo, rows in sorted(groups.items(),
                                  key=lambda kv: tuple((isinstance(v, str), v) for v in kv[0])):
            rows = sorted(rows, key=lambda r: values.index(r[key]))
            xs = [r[key] if numeric else values.index(r[key]) for r in rows]
            label = ", ".join(f"{k.rsplit('.', 1)[-1]} = {v}" + (f" {units[k]}" if units and
                              k in units else "") for k, v in zip(others, combo)) or None
            line, = ax_f.plot(xs, [float(r["mean_contact_force_N"]) for r in rows], "o-",
                              label=label)
            ax_f.fill_between(xs, [float(r["actual_min_N"]) for r in rows],
                              [float(r["actual_max_N"]) for r in rows], color=line.get_color(),
                              alpha=0.12)
            ax_s.plot(xs, [float(r["std_contact_force_N"]) for r in rows], "o-",
                      color=line.get_color(), label=label)
        for ax, ylabel in ((ax_f, "F_m [N] (band: actual min–max)"), (ax_s, "σ [N]")):
            if not numeric:
                ax.set_xticks(range(len(values)), [str(v) for v in values])
            ax.set_xlabel(f"{key} [{units[key]}]" if units and key in units else key)
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
        if others:
            ax_f.legend(fontsize=7)
        fig.suptitle("Contact-force statistics (analysis section, 20 Hz low-pass)")
        paths.append(save_figure(fig, out / f"sweep_{key.replace('.', '_')}.png", dpi=100))
    return paths
