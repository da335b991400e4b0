"""The linear catenary with several pantographs: N moving contact points on one line.

The same C core as ``model.CatenaryModel`` (``native_core``, linear formulation), built with
``n_contacts`` contact points; the penalty contact of each point is that of the single-contact
model (README.md: F_k = k_c max(z_head_k - z_wire(x_k), 0)), all solved together in one step
(the bordered system of the core), so two pantographs see each other only through the wires.

Ports (the contact point k = 1 keeps the single-pantograph names, k >= 2 the same names with
the suffix ``_k``): inputs ``x_pantograph``, ``z_head``, ``v_head``, ``y_head``, ``F_static``;
outputs ``F_contact``, ``z_wire``, ``y_contact``, ``z_head_eq``; plus, once for the line,
``uplift_support_1..3`` and ``uplift_max_analysis`` (the monitored supports of the analysis
section, as in ``model``). Core protocol: models/README.md.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

from ..common.errors import InputError, StepFailed
from ..common.params import ConfigError
from .params import DEFAULT_FILE, CatenaryParams

CONTACT_INPUTS = ("x_pantograph", "z_head", "v_head", "y_head", "F_static")
CONTACT_OUTPUTS = ("F_contact", "z_wire", "y_contact", "z_head_eq")
LINE_OUTPUTS = ("uplift_support_1", "uplift_support_2", "uplift_support_3",
                "uplift_max_analysis")


def port_name(name: str, k: int) -> str:
    """Port ``name`` of contact point k (1-based): the plain name for k = 1, else ``name_k``."""
    return name if k == 1 else f"{name}_{k}"


class MultiContactCatenary:
    """Linear catenary with ``n_contacts`` pantographs (core protocol, models/README.md)."""

    def __init__(self, params: CatenaryParams, n_contacts: int, source: str | Path = "catenary"):
        if params.numerics.formulation != "linear":
            raise ConfigError(f"{source}: several contact points need the linear formulation "
                              f"(numerics.formulation = {params.numerics.formulation!r})")
        from .native_core import NativeCatenary, NativeError
        self._NativeError = NativeError
        try:
            self.dyn = NativeCatenary(params, n_contacts)
        except ValueError as exc:
            raise ConfigError(f"{source}: {exc}") from None
        self.params = params
        self.source = str(source)
        self.n = int(n_contacts)
        self._L = params.line_length
        self._sup_x = self.dyn.analysis_supports()
        self._names = [{p: port_name(p, k + 1) for p in CONTACT_INPUTS + CONTACT_OUTPUTS}
                       for k in range(self.n)]
        self._z_head_eq = [math.nan] * self.n
        self._initialized = False
        # preallocated per-contact input lists of a step (the hot loop builds nothing else)
        self._x = [0.0] * self.n
        self._zh = [0.0] * self.n
        self._vh = [0.0] * self.n
        self._yh = [0.0] * self.n

    @classmethod
    def from_file(cls, n_contacts: int, path: str | Path | None = None,
                  overrides: Mapping | None = None) -> "MultiContactCatenary":
        path = Path(path) if path else DEFAULT_FILE
        return cls(CatenaryParams.from_file(path, overrides), n_contacts, source=path)

    def _value(self, t: float, inputs: Mapping[str, float], k: int, port: str,
               default: float | None = None) -> float:
        name = self._names[k][port]
        if name not in inputs:
            if default is None:
                raise InputError(f"catenary: input '{name}' is missing at t = {t:.6g} s")
            return default
        v = float(inputs[name])
        if not math.isfinite(v):
            raise InputError(f"catenary: input '{name}' = {v} at t = {t:.6g} s is not finite")
        if port == "x_pantograph" and not 0.0 <= v <= self._L:
            raise InputError(f"catenary: input '{name}' = {v:.6g} m at t = {t:.6g} s is outside "
                             f"the modelled line [0, {self._L:.6g}] m")
        if port == "F_static" and v < 0:
            raise InputError(f"catenary: input '{name}' = {v} N at t = {t:.6g} s is negative")
        return v

    def _read(self, t: float, inputs: Mapping[str, float], need_head: bool) -> None:
        for k in range(self.n):
            self._x[k] = self._value(t, inputs, k, "x_pantograph")
            self._zh[k] = self._value(t, inputs, k, "z_head", None if need_head else math.nan)
            self._vh[k] = self._value(t, inputs, k, "v_head", 0.0)
            self._yh[k] = self._value(t, inputs, k, "y_head", 0.0)

    def initialize(self, t0: float, inputs: Mapping[str, float]) -> dict[str, float]:
        """Static equilibrium under every pantograph's ``F_static`` at its ``x_pantograph``
        (one solve: the points share the wires); ``z_head_eq_k = z_wire_k + F_static_k / k_c``
        and ``F_contact_k`` from the given head heights (or z_head_eq where none is given)."""
        self._read(t0, inputs, need_head=False)
        Fs = [self._value(t0, inputs, k, "F_static") for k in range(self.n)]
        given = all(not math.isnan(z) for z in self._zh)
        try:
            res = self.dyn.initialize(t0, self._x, Fs, list(self._zh) if given else None,
                                      self._yh)
        except self._NativeError as exc:
            raise InputError(str(exc)) from None
        self._z_head_eq = [r[3] for r in res]
        self._initialized = True
        return self._outputs([(r[0], r[1], r[2]) for r in res])

    def step(self, t: float, dt: float, inputs: Mapping[str, float]) -> dict[str, float]:
        """Advance from t to t + dt [s] with every head at its given position (end of step);
        sub-stepping and interpolation as in ``model.CatenaryModel.step`` (done by the core)."""
        if not self._initialized:
            raise StepFailed("catenary: step() called before initialize()")
        if not (dt > 0 and math.isfinite(dt)):
            raise InputError(f"catenary: step size dt = {dt} at t = {t:.6g} s must be > 0")
        self._read(t + dt, inputs, need_head=True)
        try:
            res = self.dyn.step(t, dt, self._x, self._zh, self._vh, self._yh)
        except self._NativeError as exc:
            if exc.status == 1:          # PC_DISCARD: state unchanged
                raise StepFailed(str(exc)) from None
            raise InputError(str(exc)) from None
        return self._outputs(res)

    def _outputs(self, res) -> dict[str, float]:
        out = {}
        for k, (F, zw, yc) in enumerate(res):
            nm = self._names[k]
            out[nm["F_contact"]] = float(F)
            out[nm["z_wire"]] = float(zw)
            out[nm["y_contact"]] = float(yc)
            out[nm["z_head_eq"]] = float(self._z_head_eq[k])
        up1, up2, up3, upm = self.dyn.uplift()
        out.update(uplift_support_1=up1, uplift_support_2=up2, uplift_support_3=up3,
                   uplift_max_analysis=upm)
        return out

    def get_state(self) -> dict:
        """Independent, picklable copy of the complete state."""
        return {"dyn": self.dyn.save_state(), "z_head_eq": list(self._z_head_eq),
                "initialized": self._initialized}

    def set_state(self, state: dict) -> None:
        try:
            self.dyn.restore_state(bytes(state["dyn"]))
        except self._NativeError as exc:
            raise InputError(str(exc)) from None
        self._z_head_eq = [float(z) for z in state["z_head_eq"]]
        self._initialized = bool(state["initialized"])

    def interface_jacobian(self, outputs, inputs):
        """Step Jacobian d outputs(t+dt) / d inputs over the last step (n_out x n_in, port
        names), as ``model.CatenaryModel.interface_jacobian`` (the core's rows and columns per
        contact point)."""
        import numpy as np
        d = self.dyn
        rows = {port_name(p, k + 1): 4 * k + q for k in range(self.n)
                for q, p in enumerate(d.JACOBIAN_OUTPUTS)}
        rows.update({p: 4 * self.n + q for q, p in enumerate(d.JACOBIAN_LINE_OUTPUTS)})
        cols = {port_name(p, k + 1): 5 * k + q for k in range(self.n)
                for q, p in enumerate(d.JACOBIAN_INPUTS)}
        for names, table, kind in ((outputs, rows, "output"), (inputs, cols, "input")):
            for name in names:
                if name not in table:
                    raise InputError(f"catenary: '{name}' is not a continuous {kind} of the "
                                     f"step Jacobian (known: {', '.join(table)})")
        try:
            J = d.step_jacobian()
        except self._NativeError as exc:
            raise InputError(str(exc)) from None
        return J[np.ix_([rows[n] for n in outputs], [cols[n] for n in inputs])]

    def calculated_parameters(self) -> dict[str, float]:
        """The analysis section and the spans (as ``model.CatenaryModel``)."""
        x = self._sup_x
        return {"analysis_section_start": float(x[0]), "analysis_section_end": float(x[-1]),
                "span_length_effective": float(self.params.span_length),
                "n_spans_effective": int(self.params.n_spans)}
