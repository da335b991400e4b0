"""Run one scenario into a folder: the time series, the statistics, the post-processing.

The entry point of ``pcosim run`` and of every application that runs a scenario (EN 50318,
studies): it loads the system (TOML or SSP), applies the command line's settings, checks the
report section before the run, prepares the output folder (an earlier run's files removed),
runs the engine with a streaming CSV observer, post-processes the result and writes
``summary.json``.
"""
from __future__ import annotations

import json
from pathlib import Path

from cosim.errors import PcosimError


class SeriesRecorder:
    """The recorded points kept as arrays beside the streamed CSV (the same points: every
    ``every``-th; the same values: the CSV's text is each float's ``repr``, which reads back
    to the same float), so that the report does not parse the CSV again. Rows go into one
    preallocated block, doubled when full."""

    def __init__(self, every: int = 1):
        self.every = max(1, int(every))
        self._n = 0
        self._rows = 0

    def start(self, exe) -> None:
        import numpy as np
        self.names = list(exe.record_names)
        self._block = np.empty((4096, 1 + len(self.names)))

    def _reserve(self, k: int) -> None:
        """Room for k more rows (the block doubled until they fit)."""
        while self._rows + k > len(self._block):
            import numpy as np
            self._block = np.concatenate([self._block, np.empty_like(self._block)])

    def record(self, t: float, values) -> None:
        if self._n % self.every == 0:
            self._reserve(1)
            row = self._block[self._rows]
            row[0] = t
            row[1:] = values
            self._rows += 1
        self._n += 1

    def record_block(self, times, rows) -> None:
        """The points of several steps at once (the compiled step loop's): the same rows as
        ``record`` of each in order."""
        first = (-self._n) % self.every              # the first row due to be kept
        self._n += len(times)
        t, r = times[first::self.every], rows[first::self.every]
        k = len(t)
        self._reserve(k)
        self._block[self._rows:self._rows + k, 0] = t
        self._block[self._rows:self._rows + k, 1:] = r
        self._rows += k

    def close(self, exe) -> None:
        pass

    def series(self) -> dict:
        """{"time": ..., name: ...}: the columns of the CSV, as float arrays."""
        block = self._block[:self._rows]
        return {"time": block[:, 0], **{n: block[:, j + 1] for j, n in enumerate(self.names)}}


def load_system(path: str | Path, overrides: dict | None = None):
    """A scenario file (.toml) or an SSP package (.ssp / folder) → SystemDescription."""
    from cosim.scenario import load_scenario
    from cosim.ssp import load_ssp
    p = Path(path)
    if p.suffix == ".ssp" or p.is_dir():
        return load_ssp(p, overrides)
    return load_scenario(p, overrides)


# what a run writes into its folder (pcosim/report.py names the figures): removed from
# an existing --out before a run starts, so that a folder never mixes two runs
RUN_FILES = ("summary.json", "timeseries.csv", "report.md", "report.html", "error.txt",
             "step_history.csv", "step_history.png",
             "contact_force.png", "uplift.png", "heights.png", "track.png", "frame.png",
             "em_characteristic.png", "static_characteristic.png", "pantograph_forces.png")


def prepare_out(out: Path) -> Path:
    """The output folder, created; the files of an earlier run in it removed."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise PcosimError(f"--out {out}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name in RUN_FILES:
            (out / name).unlink(missing_ok=True)
    except OSError as exc:
        raise PcosimError(f"--out {out}: cannot prepare the output folder: {exc}") from None
    return out


def run_scenario(scenario, out: Path, algorithm=None, dt=None, stop_time=None,
                 progress=True, overrides=None) -> dict:
    """Run a scenario into ``out``; return the summary (also written to out/summary.json).
    ``algorithm``, ``dt`` and ``stop_time`` (given: not None) are overrides of the scenario's
    keys, checked as the file's values are."""
    from cosim.execution import Execution
    from cosim.observers import CsvObserver, ProgressObserver
    overrides = dict(overrides or {})
    for key, value in (("algorithm.name", algorithm), ("simulation.dt", dt),
                       ("simulation.stop_time", stop_time)):
        if value is not None:
            overrides[key] = value
    system = load_system(scenario, overrides)
    from .postprocess import check_report, report_kind
    check_report(system)
    out = prepare_out(out)
    csv_path = out / "timeseries.csv"
    observers = [CsvObserver(csv_path, system.simulation.record_every)]
    # a run with a report keeps its series in memory too (the report's input)
    recorder = SeriesRecorder(system.simulation.record_every) if report_kind(system) else None
    exe = Execution(system, observers + ([recorder] if recorder else []))
    stats = exe.run(ProgressObserver() if progress else None)
    summary = {"scenario": str(scenario), "system": system.name, **stats.as_dict()}
    if exe.controller.step_log is not None:   # [algorithm.adaptive]: every attempted step
        exe.controller.step_log.write_csv(out / "step_history.csv")
        from .plotting.steps import plot_step_history
        plot_step_history(exe.controller.step_log.rows, out / "step_history.png")
    from .postprocess import postprocess
    summary.update(postprocess(system, csv_path, out, summary,
                               recorder.series() if recorder else None))
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    return summary
