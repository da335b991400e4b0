"""Finite-element catenary core (EN 50318:2002 reference catenary by default).

Governing equations: contact and messenger wires are tensioned Euler-Bernoulli beams,

    rhoA w_tt + EI w_xxxx - T w_xx = q  (+ point forces of droppers, steady arms, contact),

discretised with cubic Hermite elements (``fe``); droppers are tension-only springs; steady arms are
masses on vertical springs at the intermediate supports (prismatic joint); the messenger is fixed
at the poles [SEED]; the contact wire is anchored at both line ends. Rayleigh damping
C = alpha M + beta K. The pantograph touches the contact wire through a penalty spring
F = k_c max(z_head - z_wire, 0) at the moving contact point x_pantograph.

Two formulations (``numerics.formulation``):

- ``"linear"`` (default): vertical DOFs only, constant tension; Newmark average acceleration with
  the effective matrix factorised once, run by the C core ``native/`` (``native_core``; the numpy
  ``linear`` is its independent test oracle);
- ``"corotational"``: the same wires with axial DOFs, co-rotational beam elements (large
  rotations, tension from the axial strain, wires tensioned by constant end forces as by balance
  weights), Newmark with a modified Newton iteration on a once-factorised tangent
  (``corotational``).

Verified against (tests/verification/test_catenary_*.py): the wave speed sqrt(T/rhoA), the static
point-load deflection of a taut wire, the eigenfrequencies of a pinned tensioned beam, the
shape-finding target and dropper signs, energy conservation without damping, mesh and time-step
convergence; validated against the EN 50318:2002 acceptance ranges at 250 and 300 km/h.

Core protocol: see models/README.md. Ports: inputs ``x_pantograph`` [m], ``z_head`` [m],
``v_head`` [m/s] (accepted, not used by the spring-only contact), ``y_head`` [m], ``F_static`` [N]
(initialization); outputs ``F_contact`` [N], ``z_wire`` [m], ``y_contact`` [m], ``z_head_eq`` [m],
``uplift_support_1..3`` [m] (the three supports bounding the two central spans, see
``system.monitored_supports``) and ``uplift_max_analysis`` [m] (the largest of the three).
"""
from __future__ import annotations

import math
from functools import cached_property
from pathlib import Path
from typing import Mapping

import numpy as np

from ..common.errors import InputError, StepFailed
from ..common.params import ConfigError
from .params import DEFAULT_FILE, CatenaryParams, load
from .system import build_system

INPUTS = ("x_pantograph", "z_head", "v_head", "y_head", "F_static")
OUTPUTS = ("F_contact", "z_wire", "y_contact", "z_head_eq", "uplift_support_1",
           "uplift_support_2", "uplift_support_3", "uplift_max_analysis")
REQUIRED_STEP_INPUTS = ("x_pantograph", "z_head")

__all__ = ["CatenaryModel", "CatenaryParams", "DEFAULT_FILE", "load", "INPUTS", "OUTPUTS"]


class CatenaryModel:
    """Catenary core: ``initialize``, ``step``, ``get_state``/``set_state`` (models/README.md).

    Parameters
    ----------
    params : CatenaryParams
        The catenary (see ``params`` and the default data file).
    source : str
        Name of the data file, used in error messages.
    """

    def __init__(self, params: CatenaryParams, source: str | Path = "catenary"):
        self.params = params
        self.source = str(source)
        self._native = params.numerics.formulation == "linear"
        if self._native:                 # the C core (native/); imported here: the co-rotational
            from .native_core import NativeCatenary, NativeError   # path needs no compiler
            self._NativeError = NativeError
            try:
                self.dyn = NativeCatenary(params)
            except ValueError as exc:
                raise ConfigError(f"{self.source}: {exc}") from None
            self._sup_x = self.dyn.analysis_supports()
        else:
            from .corotational import CorotationalDynamics
            self.__dict__["system"] = build_system(params, source=self.source)
            self.dyn = CorotationalDynamics(self.system)
            sys = self.system
            self._sup_nodes = sys.mesh.support_nodes[sys.monitored]
            self._sup_dofs, u_static = self.dyn.support_dofs(self._sup_nodes)
            self._sup_u0 = u_static.tolist()         # uplift = u - u_static at these DOFs
            self._sup_x = self.system.mesh.x[self._sup_nodes]
        self._hmax = params.numerics.time_step
        self.provides_interface_jacobian = self._native     # the C core's tangent pass
        if self._native:                 # only then has the core the method (a master checks
            self.interface_jacobian = self._step_jacobian   # callable(core.interface_jacobian))
        self._z_head_eq = math.nan
        self._last = None            # inputs of the previous step (x, z_head) for sub-stepping
        self._t = None
        self._L = params.line_length

    @cached_property
    def system(self):
        """The assembled numpy system (``system.CatenarySystem``): the co-rotational
        formulation's matrices; for the linear one (C core) built on first use, for the mesh,
        the matrices and the oracle tests."""
        return build_system(self.params, source=self.source)

    @classmethod
    def from_file(cls, path: str | Path | None = None,
                  overrides: Mapping | None = None) -> "CatenaryModel":
        path = Path(path) if path else DEFAULT_FILE
        return cls(CatenaryParams.from_file(path, overrides), source=path)

    # ---------------------------------------------------------------- inputs
    def _read(self, t: float, inputs: Mapping[str, float], names) -> dict[str, float]:
        out = {}
        for name in names:
            if name not in inputs:
                raise InputError(f"catenary: input '{name}' is missing at t = {t:.6g} s")
            out[name] = float(inputs[name])
        for name in INPUTS:
            if name in inputs and name not in out:
                out[name] = float(inputs[name])
        for name, v in out.items():
            if not math.isfinite(v):
                raise InputError(f"catenary: input '{name}' = {v} at t = {t:.6g} s is not finite")
        x = out.get("x_pantograph")
        L = self.params.line_length
        if x is not None and not 0.0 <= x <= L:
            raise InputError(f"catenary: input 'x_pantograph' = {x:.6g} m at t = {t:.6g} s is "
                             f"outside the modelled line [0, {L:.6g}] m")
        return out

    # ---------------------------------------------------------------- protocol
    def initialize(self, t0: float, inputs: Mapping[str, float]) -> dict[str, float]:
        """Static equilibrium under ``F_static`` at ``x_pantograph``; returns all outputs, with
        ``z_head_eq = z_wire + F_static / k_c`` and ``F_contact`` from the given ``z_head``."""
        inp = self._read(t0, inputs, ("x_pantograph", "F_static"))
        Fs = inp["F_static"]
        if Fs < 0:
            raise InputError(f"catenary: input 'F_static' = {Fs} N at t = {t0:.6g} s is negative")
        x = inp["x_pantograph"]
        zh_in, yh = inp.get("z_head"), inp.get("y_head", 0.0)
        if self._native:
            try:
                (F, zw, _, zeq), = self.dyn.initialize(t0, [x], [Fs], None if zh_in is None
                                                       else [zh_in], [yh])
            except self._NativeError as exc:
                raise InputError(str(exc)) from None
            self._z_head_eq = zeq
            self._last = (x, zeq if zh_in is None else zh_in)
            self._t = t0
            return self._outputs(F, zw, x, yh)
        self.dyn.solve_static(x, Fs)
        zw = self.dyn.wire_height(x)
        self._z_head_eq = float(zw + Fs / self.params.contact_stiffness)
        zh = self._z_head_eq if zh_in is None else zh_in
        self._last = (x, zh)
        self._t = t0
        F = self.params.contact_stiffness * max(zh - zw, 0.0)
        return self._outputs(F, zw, x, yh)

    def step(self, t: float, dt: float, inputs: Mapping[str, float]) -> dict[str, float]:
        """Advance from t to t + dt [s] with the head at the given position (end of the step).

        With ``numerics.time_step_s`` > 0 and dt larger than it, dt is split into equal sub-steps
        and x_pantograph, z_head are interpolated linearly from the previous step's inputs.
        """
        if self._last is None:
            raise StepFailed("catenary: step() called before initialize()")
        if not (dt > 0 and math.isfinite(dt)):
            raise InputError(f"catenary: step size dt = {dt} at t = {t:.6g} s must be > 0")
        x, zh, yh = self._step_inputs(t + dt, inputs)
        if self._native:                 # sub-stepping, interpolation, active set: in C
            try:
                F, zw, yc = self.dyn.step1(t, dt, x, zh, float(inputs.get("v_head", 0.0)), yh)
            except self._NativeError as exc:
                if exc.status == 1:      # PC_DISCARD: state unchanged
                    raise StepFailed(str(exc)) from None
                raise InputError(str(exc)) from None
            self._last = (x, zh)
            self._t = t + dt
            up1, up2, up3, upm = self.dyn.uplift()
            return {"F_contact": F, "z_wire": zw, "y_contact": yc, "z_head_eq": self._z_head_eq,
                    "uplift_support_1": up1, "uplift_support_2": up2,
                    "uplift_support_3": up3, "uplift_max_analysis": upm}
        hmax = self._hmax
        nsub = max(1, math.ceil(dt / hmax - 1e-9)) if hmax > 0 else 1
        if nsub == 1:
            self.dyn.advance(dt, x, zh)
        else:
            h = dt / nsub
            saved = self.dyn.get_state()
            x0, z0 = self._last
            try:
                for i in range(1, nsub + 1):
                    f = i / nsub
                    self.dyn.advance(h, x0 + f * (x - x0), z0 + f * (zh - z0))
            except StepFailed:
                self.dyn.set_state(saved)
                raise
        self._last = (x, zh)
        self._t = t + dt
        return self._outputs(self.dyn.F, self.dyn.wire_height(x), x, yh)

    def _step_inputs(self, t: float, inputs: Mapping[str, float]) -> tuple[float, float, float]:
        """(x_pantograph, z_head, y_head) of a step: one cheap check of all given inputs (their
        sum is finite, x on the line); ``_read`` names the bad input if that check fails."""
        try:
            x, zh = float(inputs["x_pantograph"]), float(inputs["z_head"])
            yh = float(inputs.get("y_head", 0.0))
            ok = (0.0 <= x <= self._L
                  and math.isfinite(zh + yh + float(inputs.get("v_head", 0.0))
                                    + float(inputs.get("F_static", 0.0))))
        except (KeyError, TypeError, ValueError):
            ok = False
        if not ok:                       # raises with the detailed message (a finite overflow of
            inp = self._read(t, inputs, REQUIRED_STEP_INPUTS)       # the sum passes here)
            x, zh, yh = inp["x_pantograph"], inp["z_head"], inp.get("y_head", 0.0)
        return x, zh, yh

    def _outputs(self, F: float, zw: float, x: float, y_head: float) -> dict[str, float]:
        if self._native:
            up1, up2, up3, _ = self.dyn.uplift()
            y = self.dyn.stagger(x)
        else:
            u1, u2, u3 = self.dyn.u[self._sup_dofs].tolist()   # uplift = u - u_static
            s1, s2, s3 = self._sup_u0
            up1, up2, up3 = u1 - s1, u2 - s2, u3 - s3
            y = self.system.stagger_y(x)
        return {"F_contact": float(F), "z_wire": zw,
                "y_contact": y - y_head,
                "z_head_eq": self._z_head_eq,
                "uplift_support_1": up1, "uplift_support_2": up2,
                "uplift_support_3": up3, "uplift_max_analysis": max(up1, up2, up3)}

    def get_state(self) -> dict:
        """Independent, picklable copy of the complete state."""
        dyn = self.dyn.save_state() if self._native else self.dyn.get_state()
        return {"dyn": dyn, "z_head_eq": self._z_head_eq, "last": self._last, "t": self._t}

    def set_state(self, state: dict) -> None:
        if self._native:
            try:
                self.dyn.restore_state(bytes(state["dyn"]))
            except self._NativeError as exc:
                raise InputError(str(exc)) from None
        else:
            self.dyn.set_state(state["dyn"])
        self._z_head_eq = float(state["z_head_eq"])
        self._last = None if state["last"] is None else tuple(state["last"])
        self._t = state["t"]

    # ---------------------------------------------------------------- step Jacobian
    def _step_jacobian(self, outputs, inputs) -> np.ndarray:
        """``interface_jacobian(outputs, inputs)`` of the linear formulation (the C core's
        tangent-linear pass; the co-rotational formulation has no such method): step Jacobian
        d outputs(t+dt) / d inputs over the last step (n_out x n_in, SI units, port names), the
        state at t fixed, the active set of the step (slack droppers, contact on/off) frozen,
        x_pantograph and z_head interpolated over the sub-steps as the step does (README.md
        "Step Jacobian"); before the first step the instantaneous derivative."""
        rows = {n: i for i, n in enumerate(self.dyn.JACOBIAN_OUTPUTS
                                           + self.dyn.JACOBIAN_LINE_OUTPUTS)}
        cols = {n: i for i, n in enumerate(self.dyn.JACOBIAN_INPUTS)}
        ri = [_index(rows, n, "output") for n in outputs]
        ci = [_index(cols, n, "input") for n in inputs]
        try:
            J = self.dyn.step_jacobian()
        except self._NativeError as exc:
            raise InputError(str(exc)) from None
        return J[np.ix_(ri, ci)]

    # ---------------------------------------------------------------- extras
    @property
    def support_x(self) -> np.ndarray:
        """Positions of the monitored supports [m] (uplift_support_1..3)."""
        return np.array(self._sup_x, float)

    def calculated_parameters(self) -> dict[str, float]:
        """Geometry a post-processor needs, computed from the parameters: the analysis section
        (first and last of the three monitored supports) [m], the span length [m] and the
        number of spans."""
        x = self._sup_x
        return {"analysis_section_start": float(x[0]), "analysis_section_end": float(x[-1]),
                "span_length_effective": float(self.params.span_length),
                "n_spans_effective": int(self.params.n_spans)}

    def wire_profile(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, z_contact_wire, z_messenger) [m] of the current state at every station."""
        if self._native:
            p, u = self.params, self.dyn.u
            return (self.dyn.stations, p.contact_wire_height + u[0::4],
                    p.contact_wire_height + p.encumbrance + u[2::4])
        return self.dyn.wire_profile()


def _index(table: dict, name: str, kind: str) -> int:
    if name not in table:
        raise InputError(f"catenary: '{name}' is not a continuous {kind} of the step Jacobian "
                         f"(known: {', '.join(table)})")
    return table[name]
