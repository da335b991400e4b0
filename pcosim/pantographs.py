"""Quality figures per pantograph when several run on one catenary (``[report] pantographs``).

Each entry of ``[report] pantographs`` names one pantograph's recorded signals::

    pantographs = [
        { name = "leading", position = "vehicle.x_pantograph", force = "catenary.F_contact",
          head = "pantograph.z_head", wire = "catenary.z_wire" },
        { name = "trailing", position = "vehicle_2.x_pantograph", ... },
    ]

Every pantograph gets the figures of :func:`pcosim.quality.quality_figures` over the same
analysis section (its own samples: those where *its* position lies in the section; all nan
for a pantograph that did not cover the whole section), with one figure defined per pantograph:

- ``max_uplift_at_support_m``: the largest uplift of a monitored support while *this* pantograph
  is within half a span of it, |x_pantograph − x_support| ≤ span/2 (the steady-arm uplift "when
  it passes"; with two pantographs 200 m apart the uplift at a support over the whole run
  mixes both passages). The monitored supports are the ``[report] uplifts`` signals, at
  positions spread evenly over the analysis section (the catenary FMUs' uplift_support_1..3:
  its start, middle and end).
"""
from __future__ import annotations

import numpy as np

from cosim.errors import ScenarioError

from .quality import FIGURE_LABELS, FIGURES, quality_figures

ENTRY_KEYS = {"name", "position", "force", "head", "wire"}


def check_entries(cfg: dict, source) -> list[dict]:
    """The ``[report] pantographs`` list, checked (keys, names unique)."""
    entries = cfg.get("pantographs", [])
    if not isinstance(entries, list):
        raise ScenarioError(f"{source}: 'report.pantographs' must be a list of tables")
    names = set()
    for i, e in enumerate(entries):
        where = f"{source}: 'report.pantographs[{i}]'"
        if not isinstance(e, dict):
            raise ScenarioError(f"{where} must be a table (name, position, force, head)")
        for key in e:
            if key not in ENTRY_KEYS:
                raise ScenarioError(f"{where}: unknown key {key!r} (known: "
                                    f"{', '.join(sorted(ENTRY_KEYS))})")
        for key in ("name", "position", "force", "head"):
            if not isinstance(e.get(key), str):
                raise ScenarioError(f"{where}: '{key}' (a string) is missing")
        if e["name"] in names:
            raise ScenarioError(f"{where}: name {e['name']!r} is used twice")
        names.add(e["name"])
    return entries


def uplift_when_passing(x: np.ndarray, uplifts: list[np.ndarray], support_x: list[float],
                        half_window: float) -> float:
    """Largest uplift of support j over the samples with |x − x_j| ≤ half_window, over all j
    (nan if the pantograph passes none of them)."""
    best = -np.inf
    for u, xs in zip(uplifts, support_x):
        near = np.abs(x - xs) <= half_window
        if np.any(near):
            best = max(best, float(np.max(u[near])))
    return best if np.isfinite(best) else float("nan")


def figures_per_pantograph(data: dict, entries: list[dict], section: tuple[float, float],
                           uplift_names: list[str], span: float, cutoff: float,
                           series) -> dict[str, dict[str, float]]:
    """{name: quality figures} of every pantograph (``series(name)`` reads a recorded signal,
    with a named error if it was not recorded)."""
    uplifts = [series(u) for u in uplift_names]
    support_x = (list(np.linspace(section[0], section[1], len(uplifts))) if uplifts else [])
    out = {}
    for e in entries:
        x = series(e["position"])
        try:
            q = quality_figures(data["time"], x, series(e["force"]), series(e["head"]), [],
                                section, cutoff)
        except ValueError:      # this one did not cover the section: no figures (nan)
            q = dict.fromkeys(FIGURES, float("nan"))
        q["max_uplift_at_support_m"] = uplift_when_passing(x, uplifts, support_x, 0.5 * span)
        out[e["name"]] = q
    return out


LABELS = {**FIGURE_LABELS,   # the figures of each pantograph: the uplift is taken while it passes
          "max_uplift_at_support_m": "max. steady-arm uplift while passing (±span/2) [m]",
          "pantograph_vertical_amplitude_m": "pantograph vertical amplitude [m]",
          "contact_loss_percent": "contact loss [%]"}


def side_by_side_md(per: dict[str, dict[str, float]]) -> str:
    """Markdown table: one row per figure, one column per pantograph."""
    names = list(per)
    lines = ["| quantity | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for k, label in LABELS.items():
        lines.append(f"| {label} | " + " | ".join(f"{per[n][k]:.5g}" for n in names) + " |")
    return "\n".join(lines)


def criteria_md(per_rows: dict[str, list[dict]]) -> str:
    """Markdown table: the scenario's criteria, one value/pass column per pantograph."""
    names = list(per_rows)
    first = per_rows[names[0]]
    lines = ["| criterion | limit | " + " | ".join(names) + " |",
             "|---|---|" + "---|" * len(names)]
    for i, r in enumerate(first):
        cells = []
        for n in names:
            row = per_rows[n][i]
            cells.append(f"{row['value']:.4g}" + ("" if row["pass"] else " **NO**"))
        lines.append(f"| {r['criterion']} | {r['limit']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_forces(data: dict, entries: list[dict], section, cutoff: float, path,
                series) -> "Path":
    """Contact force of every pantograph against its own position, one panel each (raw and
    low-passed), the analysis section shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import save_figure
    from .quality import lowpass, uniform_step
    dt = uniform_step(data["time"]) if len(data["time"]) > 2 else 1e-3
    fig, axes = plt.subplots(len(entries), 1, figsize=(10, 2.8 * len(entries)), sharex=True,
                             squeeze=False)
    for ax, e in zip(axes[:, 0], entries):
        x, F = series(e["position"]), series(e["force"])
        ax.axvspan(section[0], section[1], color="tab:green", alpha=0.08)
        ax.plot(x, F, color="0.7", lw=0.5, label="raw")
        ax.plot(x, lowpass(F, dt, cutoff), color="tab:blue", lw=1.1,
                label=f"low-pass {cutoff:g} Hz")
        ax.set_ylabel(f"{e['name']}: F [N]")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("position of that pantograph x [m] (shaded: analysis section)")
    fig.suptitle("Contact force of each pantograph")
    return save_figure(fig, path, dpi=110)


DEFINITION = ("Per pantograph: the statistics over the samples where that pantograph is in "
              "the analysis section; the steady-arm uplift is the largest uplift of a "
              "monitored support while that pantograph is within half a span of it "
              "(pcosim/pantographs.py).")
