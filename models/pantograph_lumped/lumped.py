"""Lumped-mass pantograph (EN 50318 two-mass reference model, or any N-mass chain).

Governing equations (EN 50318:2002 reference pantograph, masses in a chain, head first)::

    M y'' + C y' + K y = e_1 (F_static - F_contact + F_aero_z + F_em_z) + (k_N w + c_N w') e_N

y [m]: absolute vertical displacements of the masses from their static equilibrium (head = y_1),
w = z_base - z_base(t0) the base displacement, K and C tridiagonal chain matrices. Gravity and the
constant uplift on the frame are balanced in the static equilibrium with F_contact = F_static (so
only the deviation F_static - F_contact drives the head; the EN 50318 model has no gravity).

Time integration: exact. The system is linear; with the forces held over the step (FMI inputs)
and the base displacement ramped linearly from its previous value (first-order hold, so the
frame damper sees the base velocity), the state after a step is ``x1 = Phi x0 + Gamma u`` with
``Phi, Gamma`` from the matrix exponential of an augmented system (Van Loan), computed once per
step size: no step-size error, one small matrix-vector product per step.

Verified against: the analytic free-vibration frequencies of the 2-DOF chain, the modal
(closed-form) free response, scipy's ODE solver on a damped forced response, and the static
equilibrium (tests/verification/test_pantograph_lumped.py).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from ..common.pantograph import check_inputs
from ..common.errors import InputError
from ..common.params import ConfigError, from_toml
from .params import DEFAULT_LUMPED2_FILE, DEFAULT_LUMPED3_FILE, LumpedParams

IGNORED_INPUTS_NOTE = ("per-component aerodynamic forces, F_em_x, F_em_y and phi_base only "
                       "enter y_head; F_aero_z is the equivalent head uplift")


def load_lumped_params(config_file: str | Path = "", variant: str = "two_mass") -> LumpedParams:
    """Read a lumped pantograph data file (empty: the built-in file of ``variant``)."""
    if config_file:
        path = Path(config_file)
    elif variant == "two_mass":
        path = DEFAULT_LUMPED2_FILE
    elif variant == "three_mass":
        path = DEFAULT_LUMPED3_FILE
    else:
        raise ConfigError(f"unknown lumped pantograph variant {variant!r} "
                          "(expected 'two_mass' or 'three_mass')")
    return from_toml(LumpedParams, path)


def chain_matrices(p: LumpedParams) -> tuple:
    """Mass, damping and stiffness matrices of the chain (head first) [kg], [N s/m], [N/m]."""
    n = len(p.masses)
    M = np.diag(np.asarray(p.masses, float))
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    for i in range(n):
        # element i joins mass i to mass i+1 (to the base for the last one)
        for mat, val in ((K, p.k[i]), (C, p.c[i])):
            mat[i, i] += val
            if i + 1 < n:
                mat[i + 1, i + 1] += val
                mat[i, i + 1] -= val
                mat[i + 1, i] -= val
    return M, C, K


class LumpedPantographModel:
    """EN 50318-type lumped pantograph behind the pantograph port contract.

    Parameters
    ----------
    params : LumpedParams
    F_static : float or None
        static uplift [N]; None takes the data file's value (120 N for EN 50318 [INF]).
    working_height_default : float
        head height above the mount when ``z_head_eq`` <= 0 [m].
    z_base_default : float
        mount height above rail used when no ``z_base`` input is given [m].
    """

    def __init__(self, params: LumpedParams, F_static: float | None = None,
                 working_height_default: float = 1.4, z_base_default: float = 3.9):
        self.p = params
        self.F_static = float(params.static_force if F_static is None else F_static)
        if not (math.isfinite(self.F_static) and self.F_static > 0):
            raise ConfigError(f"F_static must be a finite number > 0, got {F_static!r}")
        self.h_default = float(working_height_default)
        self.z_base_default = float(z_base_default)
        self.n = len(params.masses)
        M, C, K = chain_matrices(params)
        self.M, self.C, self.K = M, C, K
        n = self.n
        Minv = np.diag(1.0 / np.diag(M))
        # x = [y, y'];  x' = A x + B u,  u = [f_head, w, w']
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ K
        A[n:, n:] = -Minv @ C
        B = np.zeros((2 * n, 3))
        B[n, 0] = 1.0 / M[0, 0]
        B[2 * n - 1, 1] = params.k[-1] / M[-1, -1]
        B[2 * n - 1, 2] = params.c[-1] / M[-1, -1]
        self.A, self.B = A, B
        self._disc: dict = {}
        self.x = np.zeros(2 * n)
        self.w = 0.0
        self.z_head_eq = 0.0
        self.z_base0 = self.z_base_default
        self.t = 0.0
        self._jac: tuple | None = None   # ("instant" | "step" | "restored", dt, inputs)

    # -- discretisation ------------------------------------------------------------------------
    def _discrete(self, dt: float) -> tuple:
        """(Phi, G_f, G_w0, G_s): x1 = Phi x0 + G_f f + G_w0 w0 + G_s s for force f held and
        base w(tau) = w0 + s tau over the step (Van Loan augmented exponential)."""
        key = float(dt)
        hit = self._disc.get(key)
        if hit is not None:
            return hit
        n2 = 2 * self.n
        # augmented state [x, f, w, s]: f' = 0, w' = s, s' = 0
        Z = np.zeros((n2 + 3, n2 + 3))
        Z[:n2, :n2] = self.A
        Z[:n2, n2] = self.B[:, 0]
        Z[:n2, n2 + 1] = self.B[:, 1]
        Z[:n2, n2 + 2] = self.B[:, 2]      # damper term c_N w' = c_N s
        Z[n2 + 1, n2 + 2] = 1.0
        E = expm(Z * dt)
        out = (E[:n2, :n2].copy(), E[:n2, n2].copy(), E[:n2, n2 + 1].copy(), E[:n2, n2 + 2].copy())
        if len(self._disc) > 8:
            self._disc.clear()
        self._disc[key] = out
        return out

    # -- protocol ------------------------------------------------------------------------------
    def _check(self, inputs: dict, t: float) -> None:
        check_inputs(inputs, t)

    def initialize(self, t0: float, inputs: dict) -> dict:
        """Head at ``z_head_eq`` (if > 0, else z_base + working height) at rest, static."""
        self._check(inputs, t0)
        self.t = float(t0)
        self.z_base0 = float(inputs.get("z_base", self.z_base_default))
        z_eq = float(inputs.get("z_head_eq", 0.0))
        self.z_head_eq = z_eq if z_eq > 0.0 else self.z_base0 + self.h_default
        if self.z_head_eq <= self.z_base0:
            raise InputError(f"input 'z_head_eq' = {self.z_head_eq:.4f} m is not above the "
                             f"pantograph base z_base = {self.z_base0:.4f} m at t = {t0:.6g} s")
        self.x[:] = 0.0
        self.w = 0.0
        self._jac = ("instant", 0.0, dict(inputs))
        return self._outputs(inputs)

    def step(self, t: float, dt: float, inputs: dict) -> dict:
        """Advance from t to t + dt exactly (forces held, base ramped); outputs at t + dt."""
        self._check(inputs, t)
        if not dt > 0:
            raise InputError(f"step size must be > 0, got {dt!r} at t = {t:.6g} s")
        Phi, Gf, Gw, Gs = self._discrete(dt)
        f = (self.F_static - inputs.get("F_contact", self.F_static)
             + inputs.get("F_aero_z", 0.0) + inputs.get("F_em_z", 0.0))
        w1 = inputs.get("z_base", self.z_base0) - self.z_base0
        s = (w1 - self.w) / dt
        self.x = Phi @ self.x + Gf * f + Gw * self.w + Gs * s
        self.w = w1
        self.t = t + dt
        self._jac = ("step", float(dt), dict(inputs))
        return self._outputs(inputs)

    def _outputs(self, inputs: dict) -> dict:
        z_head = self.z_head_eq + self.x[0]
        z_base = inputs.get("z_base", self.z_base0)
        phi = inputs.get("phi_base", 0.0)
        h = z_head - z_base
        return {"z_head": float(z_head), "v_head": float(self.x[self.n]),
                "y_head": float(inputs.get("y_base", 0.0) - h * math.sin(phi)),
                "F_static": self.F_static}

    def get_state(self) -> tuple:
        return (self.x.copy(), self.w, self.t, self.z_head_eq, self.z_base0)

    def set_state(self, state: tuple) -> None:
        x, self.w, self.t, self.z_head_eq, self.z_base0 = state
        self.x = np.array(x, float)
        if self._jac is not None:        # the last step is not part of the state
            self._jac = ("restored", 0.0, {})

    # -- step Jacobian -------------------------------------------------------------------------
    JACOBIAN_OUTPUTS = ("z_head", "v_head", "y_head", "F_static")

    def interface_jacobian(self, outputs, inputs) -> np.ndarray:
        """Step Jacobian d outputs(t+dt) / d inputs over the last step (n_out x n_in, SI units,
        port names), exact: x1 = Phi x0 + G_f f + G_w w0 + G_s (w1 - w0)/dt is linear in
        f = F_static - F_contact + F_aero_z + F_em_z and in w1 = z_base - z_base(t0), so
        dx1/dF_contact = -G_f, dx1/dF_aero_z = dx1/dF_em_z = G_f, dx1/dz_base = G_s / dt; and
        y_head = y_base - (z_head - z_base) sin(phi_base). Before the first step: the
        instantaneous derivative (state fixed: only y_head moves). Inputs the model does not
        read give zero columns."""
        if self._jac is None:
            raise InputError("lumped pantograph: step Jacobian asked before initialization")
        kind, dt, last = self._jac
        if kind == "restored":
            raise InputError("lumped pantograph: step Jacobian: no step since the state was set "
                             "(it belongs to a step; do one first)")
        from .native_core import INPUT_FIELDS, JACOBIAN_OUTPUTS, jacobian_entries
        col = {n: i for i, n in enumerate(INPUT_FIELDS)}
        Jx = np.zeros((2, len(INPUT_FIELDS)))               # rows: z_head, v_head
        if kind == "step":
            _, Gf, _, Gs = self._discrete(dt)
            for r, i in ((0, 0), (1, self.n)):
                Jx[r, col["F_contact"]] = -Gf[i]
                Jx[r, col["F_aero_z"]] = Jx[r, col["F_em_z"]] = Gf[i]
                Jx[r, col["z_base"]] = Gs[i] / dt
        phi = last.get("phi_base", 0.0)
        h = self.z_head_eq + self.x[0] - last.get("z_base", self.z_base0)
        Jy = -Jx[0] * math.sin(phi)
        Jy[col["z_base"]] += math.sin(phi)
        Jy[col["phi_base"]] = -h * math.cos(phi)
        Jy[col["y_base"]] = 1.0
        rows = {"z_head": Jx[0], "v_head": Jx[1], "y_head": Jy}
        J = np.array([rows.get(n, np.zeros(len(INPUT_FIELDS))) for n in JACOBIAN_OUTPUTS])
        return jacobian_entries(J, outputs, inputs)

    # -- analysis ------------------------------------------------------------------------------
    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies [Hz] (generalized eigenproblem K v = w^2 M v)."""
        from scipy.linalg import eigh
        w2 = eigh(self.K, self.M, eigvals_only=True)
        return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi)

    def receptance(self, freqs: np.ndarray) -> np.ndarray:
        """Head receptance y_1 / F_1 [m/N] at frequencies [Hz] (base fixed)."""
        out = np.empty(len(freqs), complex)
        for i, f in enumerate(freqs):
            w = 2 * np.pi * f
            Hm = np.linalg.inv(self.K - w * w * self.M + 1j * w * self.C)
            out[i] = Hm[0, 0]
        return out
