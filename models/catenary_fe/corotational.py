"""Geometrically nonlinear catenary: co-rotational beams, 2-D droppers, constant-force tensioning.

DOFs per station: ``[u_c, w_c, theta_c, u_m, w_m, theta_m]`` (axial and vertical displacement,
rotation of the contact and messenger wire). Each beam element is followed by a rigid chord frame
(co-rotational; Crisfield 1991, vol. 1, ch. 7): with chord length l, chord angle beta,

    u_bar = l - L0,  th1_bar = theta_1 - beta,  th2_bar = theta_2 - beta
    U = N0 u_bar + EA u_bar^2 / (2 L0)
        + 1/2 th_bar^T (EI/L0 [4 2; 2 4] + N0 L0/30 [4 -1; -1 4]) th_bar

N0 = T the design tension (prestress of the straight reference). The local N0 L0/30 term is the
part of the tension stiffness the chord rotation does not carry, so that the linearisation of this
element about the straight state is exactly the Hermite element of the linear formulation (plus
the bar). The internal force is f = dU/dd (conservative). Large rotations and the change of
tension with stretch are thus represented; the wires are tensioned by constant horizontal forces
T at the far end of the line (balance weights) and held axially at x = 0.

Droppers: springs between the actual positions of their two clamps, force k_d max(|r| - l_j, 0)
along r. Contact: vertical penalty on the contact wire at the material point under x_pantograph.
Mass: consistent Hermite (vertical) + linear bar (axial), constant. Damping C = alpha M + beta K_t0.

Statics (Newton with the full tangent): shape-finding as in ``system`` but nonlinear (contact wire
prescribed at droppers and supports -> dropper and steady-arm forces; messenger under those
forces -> dropper lengths), then the full static equilibrium. Dynamics: Newmark average
acceleration; each step a modified Newton iteration with the effective matrix of the tangent at
the static equilibrium, factorised once (banded Cholesky); droppers and contact enter the residual
with their exact nonlinear laws.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import cholesky_banded
from scipy.linalg.lapack import dpbtrs

from ..common.errors import StepFailed
from ..common.params import ConfigError
from .fe import beam_element_load, beam_element_matrices, hermite, to_band
from .system import CatenarySystem

NC = 6                       # DOFs per station
BAND = 8                     # half-bandwidth
NEWTON_TOL = 1e-9            # [m] displacement increment (max norm): 1e-7 of the motion
MAX_ITER = 40
_E3 = np.array([0, 0, 1, 0, 0, 0], float)
_E6 = np.array([0, 0, 0, 0, 0, 1], float)


def corotational_element(d, L0, EA, EI, N0, tangent=False):
    """Internal forces (ne, 6) and optionally tangents (ne, 6, 6) of co-rotational elements.

    d : (ne, 6) element DOFs [u1, w1, th1, u2, w2, th2] [m, m, rad, ...]; L0 : (ne,) [m].
    """
    dx = L0 + d[:, 3] - d[:, 0]
    dz = d[:, 4] - d[:, 1]
    l = np.hypot(dx, dz)
    c, s = dx / l, dz / l
    beta = np.arctan2(dz, dx)
    ub = l - L0
    t1, t2 = d[:, 2] - beta, d[:, 5] - beta
    N = N0 + EA * ub / L0
    kb, kg = EI / L0, N0 * L0 / 30.0
    M1 = kb * (4 * t1 + 2 * t2) + kg * (4 * t1 - t2)
    M2 = kb * (2 * t1 + 4 * t2) + kg * (4 * t2 - t1)
    # f = N dl/dd + M1 dth1/dd + M2 dth2/dd, written out per column
    f = np.empty((l.size, 6))
    Mz = (M1 + M2) / l
    f[:, 0] = -N * c - Mz * s
    f[:, 1] = -N * s + Mz * c
    f[:, 2] = M1
    f[:, 3] = -f[:, 0]
    f[:, 4] = -f[:, 1]
    f[:, 5] = M2
    if not tangent:
        return f, None
    zero = np.zeros_like(c)
    r = np.stack([-c, -s, zero, c, s, zero], axis=1)          # d l / d d
    z = np.stack([s, -c, zero, -s, c, zero], axis=1)          # l d beta / d d
    zl = z / l[:, None]
    B = np.stack([r, _E3 - zl, _E6 - zl], axis=1)              # (ne, 3, 6)
    D = np.zeros((l.size, 3, 3))
    D[:, 0, 0] = EA / L0
    D[:, 1, 1] = D[:, 2, 2] = 4 * kb + 4 * kg
    D[:, 1, 2] = D[:, 2, 1] = 2 * kb - kg
    K = np.einsum("eai,eab,ebj->eij", B, D, B)
    K += (N / l)[:, None, None] * np.einsum("ei,ej->eij", z, z)
    rz = np.einsum("ei,ej->eij", r, z)
    K += ((M1 + M2) / l ** 2)[:, None, None] * (rz + rz.transpose(0, 2, 1))
    return f, K


class CorotationalDynamics:
    """Newmark / modified-Newton integration of the co-rotational catenary (module docstring)."""

    gamma, beta = 0.5, 0.25

    def __init__(self, sys: CatenarySystem):
        self.sys = sys
        p, mesh = sys.p, sys.mesh
        self.p, self.mesh = p, mesh
        nn = mesh.n_nodes
        self.n = n = NC * nn
        self.kc, self.kd = p.contact_stiffness, p.dropper_stiffness
        self.alpha, self.beta_r = p.rayleigh_alpha, p.rayleigh_beta
        ne = mesh.h.size
        e = np.arange(ne)
        self.wires = []
        for off, w in ((0, p.contact_wire), (3, p.messenger_wire)):
            dofs = np.stack([NC * e + off, NC * e + off + 1, NC * e + off + 2,
                             NC * (e + 1) + off, NC * (e + 1) + off + 1,
                             NC * (e + 1) + off + 2], axis=1)
            N0 = np.full(ne, w.tension)
            if off == 3:
                # the messenger is held axially at every pole: its reference length is chosen so
                # that the sagged wire carries the design tension (prestress minus the chord
                # strain of the sag, taken from the linear static solution)
                dw = np.diff(sys.u0[2::4])
                N0 -= w.axial_stiffness * (np.hypot(mesh.h, dw) - mesh.h) / mesh.h
            self.wires.append((dofs, w, N0))
        sup = mesh.support_nodes
        inner = sup[1:-1]
        self.dnode = mesh.dropper_nodes
        self.uc, self.wc = NC * self.dnode, NC * self.dnode + 1
        self.um, self.wm = NC * self.dnode + 3, NC * self.dnode + 4
        # constant loads: gravity (consistent, vertical), lumped weights, end tensions
        g = p.gravity
        f = np.zeros(n)
        lump_w = np.zeros(n)
        lump_u = np.zeros(n)
        for dofs, w, _ in self.wires:
            fe = beam_element_load(mesh.h, -w.linear_mass * g)
            np.add.at(f, dofs[:, [1, 2, 4, 5]].ravel(), fe.ravel())
        lump_w[NC * inner + 1] += p.steady_arm_mass
        for dof_w, dof_u, m in ((self.wc, self.uc, p.dropper_clamp_mass_contact),
                                (self.wm, self.um, p.dropper_clamp_mass_messenger)):
            mj = m + 0.5 * p.dropper_linear_mass * sys.length
            lump_w[dof_w] += mj
            lump_u[dof_u] += mj
        f -= lump_w * g
        f[NC * sup[-1]] += p.contact_wire.tension      # balance weight of the contact wire
        self.f_const = f
        self.f_pre = np.zeros(n)
        self.ks = np.zeros(n)
        self.ks[NC * inner + 1] = p.steady_arm_stiffness
        fixed = [np.array([0]), NC * sup + 3, NC * sup[[0, -1]] + 1]
        if p.messenger_support == "rigid":
            fixed.append(NC * sup + 4)
        else:
            self.ks[NC * sup + 4] = p.messenger_support_stiffness
        self.fixed = np.unique(np.concatenate(fixed))
        self.free = np.ones(n)
        self.free[self.fixed] = 0.0
        # constant mass matrix
        rows, cols, vals = [], [], []
        for dofs, w, _ in self.wires:
            _, Me = beam_element_matrices(mesh.h, 0.0, 0.0, w.linear_mass)
            vd = dofs[:, [1, 2, 4, 5]]
            rows.append(np.repeat(vd, 4, axis=1).ravel())
            cols.append(np.tile(vd, (1, 4)).ravel())
            vals.append(Me.ravel())
            ud = dofs[:, [0, 3]]
            Mb = (w.linear_mass * mesh.h / 6.0)[:, None, None] * np.array([[2.0, 1.0], [1.0, 2.0]])
            rows.append(np.repeat(ud, 2, axis=1).ravel())
            cols.append(np.tile(ud, (1, 2)).ravel())
            vals.append(Mb.ravel())
        M = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, n)).tocsr() + sp.diags(lump_w + lump_u)
        self.M = self._constrain(M, float(p.contact_wire.linear_mass * mesh.h.min()))
        self._Mcsr = self.M.tocsr()
        # statics: nonlinear shape-finding, then the initial state
        self.length = sys.length.copy()
        self.target = sys.target
        self._shape_find()
        self.u0 = self._newton(self._sf_state.copy(), None)
        self._check_static()
        _, Kt = self._forces(self.u0, None, tangent=True)
        self.K0 = self._constrain(Kt, max(p.contact_wire.tension, p.messenger_wire.tension)
                                  / float(mesh.h.min()))
        self._bK = (self.beta_r * self.K0).tocsr()
        self._eff: dict[float, np.ndarray] = {}
        self._cv = (None, None)
        self.set_rest(self.u0, 0.0, 0.0)

    # ------------------------------------------------------------------ assembly
    def _constrain(self, A, diag):
        keep = sp.diags(self.free)
        d = np.zeros(self.n)
        d[self.fixed] = diag
        return sp.csr_matrix(keep @ A @ keep + sp.diags(d))

    def _dropper(self, d, tangent=False, active=None):
        """Dropper forces (n,) and tangent triplets; ``active`` overrides the slack test."""
        rx = d[self.um] - d[self.uc]
        rz = self.p.encumbrance + d[self.wm] - d[self.wc]
        l = np.hypot(rx, rz)
        e = l - self.length
        taut = e > 0.0 if active is None else active
        F = np.where(taut, self.kd * e, 0.0)
        nx, nz = rx / l, rz / l
        f = np.zeros(self.n)
        # force on the messenger clamp is -F n, on the contact-wire clamp +F n
        np.add.at(f, self.um, -F * nx)
        np.add.at(f, self.wm, -F * nz)
        np.add.at(f, self.uc, F * nx)
        np.add.at(f, self.wc, F * nz)
        if not tangent:
            return f, None, e
        # stiffness of the relative displacement: k n n^T + F/l (I - n n^T)
        kxx = np.where(taut, self.kd * nx * nx + F / l * (1 - nx * nx), 0.0)
        kzz = np.where(taut, self.kd * nz * nz + F / l * (1 - nz * nz), 0.0)
        kxz = np.where(taut, (self.kd - F / l) * nx * nz, 0.0)
        a = [self.um, self.wm]
        b = [self.uc, self.wc]
        kk = [[kxx, kxz], [kxz, kzz]]
        rows, cols, vals = [], [], []
        for i in range(2):
            for j in range(2):
                for (P, Q, sgn) in ((a, a, 1), (b, b, 1), (a, b, -1), (b, a, -1)):
                    rows.append(P[i])
                    cols.append(Q[j])
                    vals.append(sgn * kk[i][j])
        return f, (np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)), e

    def _forces(self, d, contact, tangent=False, droppers=True, mask=True):
        """Net internal force f_int - f_ext (n,) (residual of statics) and tangent."""
        r = np.zeros(self.n)
        rows, cols, vals = [], [], []
        for dofs, w, N0 in self.wires:
            fe, Ke = corotational_element(d[dofs], self.mesh.h, w.axial_stiffness,
                                          w.bending_stiffness, N0, tangent)
            r += np.bincount(dofs.ravel(), weights=fe.ravel(), minlength=self.n)
            if tangent:
                rows.append(np.repeat(dofs, 6, axis=1).ravel())
                cols.append(np.tile(dofs, (1, 6)).ravel())
                vals.append(Ke.ravel())
        r += self.ks * d - self.f_const - self.f_pre
        if droppers:
            fd, kd, _ = self._dropper(d, tangent)
            r -= fd
            if tangent:
                rows.append(kd[0]), cols.append(kd[1]), vals.append(kd[2])
        if contact is not None:
            idx, w, F = contact
            r[idx] -= F * w
        if mask:
            r *= self.free
        if not tangent:
            return r, None
        K = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(self.n, self.n)).tocsr() + sp.diags(self.ks)
        return r, K

    # ------------------------------------------------------------------ statics
    def _newton(self, d, contact, extra_fixed=(), droppers=True, what="static equilibrium"):
        free = np.ones(self.n, bool)
        free[self.fixed] = False
        free[np.asarray(extra_fixed, int)] = False
        fi = np.flatnonzero(free)
        for it in range(60):
            r, K = self._forces(d, contact, tangent=True, droppers=droppers)
            dd = spla.spsolve(K[fi][:, fi].tocsc(), -r[fi])
            d[fi] += dd
            if np.max(np.abs(dd)) < 1e-12:
                return d
        raise ConfigError(f"catenary (co-rotational): Newton for the {what} did not converge")

    def _guess_from_linear(self):
        d = np.zeros(self.n)
        u = self.sys.u0
        d[1::NC], d[2::NC], d[4::NC], d[5::NC] = u[0::4], u[1::4], u[2::4], u[3::4]
        return d

    def _shape_find(self):
        p, mesh = self.p, self.mesh
        sup = mesh.support_nodes
        d = self._guess_from_linear()
        d[self.wc] = self.target
        d[NC * sup + 1] = 0.0
        mw = np.r_[np.arange(3, self.n, NC), np.arange(4, self.n, NC), np.arange(5, self.n, NC)]
        cw = np.r_[np.arange(0, self.n, NC), np.arange(1, self.n, NC), np.arange(2, self.n, NC)]
        presc = np.r_[self.wc, NC * sup + 1]
        # (a) contact wire alone, prescribed at droppers and supports
        d = self._newton(d, None, np.r_[mw, presc], droppers=False,
                         what="shape-finding of the contact wire")
        # reactions: what the droppers / steady arms must put on the wire (f_int - f_ext at the
        # prescribed DOFs, taken before the constrained rows are zeroed)
        reac = self._raw_residual(d)[presc]
        tension = reac[:self.wc.size]
        if np.any(tension <= 0):
            raise ConfigError("catenary (co-rotational): 'presag_m': shape-finding needs "
                              "compression in a dropper")
        inner = NC * sup[1:-1] + 1
        self.f_pre[inner] = reac[self.wc.size + 1:self.wc.size + 1 + inner.size]
        # (b) messenger alone under its weight and the dropper tensions (vertical), held at
        # the poles (reactions = static forces of spring supports)
        fsave = self.f_const.copy()
        self.f_const[self.wm] -= tension
        msup = NC * sup + 4
        d = self._newton(d, None, np.r_[cw, msup], droppers=False,
                         what="shape-finding of the messenger")
        if p.messenger_support == "spring":
            self.f_pre[msup] = self._raw_residual(d)[msup]
        self.f_const = fsave
        rx = d[self.um] - d[self.uc]
        rz = p.encumbrance + d[self.wm] - d[self.wc]
        self.length = np.hypot(rx, rz) - tension / self.kd
        self._sf_state = d

    def _raw_residual(self, d):
        """f_int - f_ext of the wires alone, constrained rows kept (their reactions)."""
        return self._forces(d, None, droppers=False, mask=False)[0]

    def _check_static(self):
        _, _, e = self._dropper(self.u0)
        if np.any(e <= 0):
            raise ConfigError("catenary (co-rotational): a dropper is slack in the static "
                              "equilibrium")

    # ------------------------------------------------------------------ helpers (as linear)
    def contact_vector(self, x: float):
        hit = self._cv
        if hit[0] == x:
            return hit[1]
        mesh = self.mesh
        e, xi = mesh.locate(x)
        idx = np.array([NC * e + 1, NC * e + 2, NC * (e + 1) + 1, NC * (e + 1) + 2])
        w = np.array(hermite(xi, mesh.h[e])) * self.free[idx]
        out = (e, idx, w)
        self._cv = (x, out)
        return out

    def _material_x(self, x: float) -> float:
        """Reference position of the contact-wire point now under x (one fixed-point pass)."""
        e, xi = self.mesh.locate(x)
        ua, ub = self.u[NC * e], self.u[NC * (e + 1)]
        X = x - ((1 - xi) * ua + xi * ub)
        return min(max(X, 0.0), self.p.line_length)

    def wire_height(self, x: float) -> float:
        _, idx, w = self.contact_vector(self._material_x(x))
        return self.p.contact_wire_height + float(w @ self.u[idx])

    def support_dofs(self, nodes):
        """(CW vertical DOFs of the stations, their static values) for the uplift outputs."""
        d = NC * np.asarray(nodes) + 1
        return d, self.u0[d]

    def wire_profile(self):
        p = self.p
        X = self.mesh.x
        zc = p.contact_wire_height + self.u[1::NC]
        zm = p.contact_wire_height + p.encumbrance + self.u[4::NC]
        return X + self.u[0::NC], zc, zm

    def effective(self, h: float) -> np.ndarray:
        ch = self._eff.get(h)
        if ch is None:
            a0, a1 = 4.0 / (h * h), 2.0 / h
            K = (1 + a1 * self.beta_r) * self.K0 + (a0 + a1 * self.alpha) * self.M
            ch = np.asfortranarray(cholesky_banded(to_band(K, BAND), lower=False))
            self._eff[h] = ch
        return ch

    def set_rest(self, u, x, F):
        self.u = np.array(u, float)
        self.v = np.zeros(self.n)
        self.a = np.zeros(self.n)
        self.F, self.x = float(F), float(x)
        self.contact = self.F > 0

    @property
    def slack(self) -> np.ndarray:
        return self._dropper(self.u)[2] <= 0.0

    def solve_static(self, x: float, force: float) -> None:
        _, idx, w = self.contact_vector(self._material_x(x))
        d = self._newton(self.u0.copy(), (idx, w, force))
        self.set_rest(d, x, force)

    # ------------------------------------------------------------------ dynamics
    def advance(self, h: float, x: float, z_head: float) -> None:
        ch = self.effective(h)
        a0, a2 = 4.0 / (h * h), 4.0 / h
        u, v, a = self.u, self.v, self.a
        X = self._material_x(x)
        _, idx, w = self.contact_vector(X)
        zc0 = self.p.contact_wire_height
        d = u + h * v + (0.5 * h * h) * a                       # predictor: a_n+1 = a_n
        prev = np.inf
        for it in range(1, MAX_ITER + 1):
            an = a0 * (d - u) - a2 * v - a
            vn = v + 0.5 * h * (a + an)
            zw = zc0 + float(w @ d[idx])
            F = self.kc * max(z_head - zw, 0.0)
            r, _ = self._forces(d, (idx, w, F))
            r += (self._Mcsr @ (an + self.alpha * vn) + self._bK @ vn) * self.free
            dd, info = dpbtrs(ch, -r[:, None])
            d += dd[:, 0]
            step = float(np.max(np.abs(dd)))
            # linear convergence with ratio rho: the remaining error is below step rho/(1-rho)
            rho = step / prev if it > 1 else 1.0
            if step < NEWTON_TOL or (rho < 0.5 and step * rho / (1.0 - rho) < NEWTON_TOL):
                break
            prev = step
        else:
            raise StepFailed(f"co-rotational step did not converge in {MAX_ITER} iterations")
        an = a0 * (d - u) - a2 * v - a
        zw = zc0 + float(w @ d[idx])
        self.v = v + 0.5 * h * (a + an)
        self.a = an
        self.u = d
        self.F = self.kc * max(z_head - zw, 0.0)
        self.contact = self.F > 0
        self.x = x
        self.iterations = it

    def get_state(self) -> dict:
        return {"u": self.u.copy(), "v": self.v.copy(), "a": self.a.copy(), "F": self.F,
                "x": self.x}

    def set_state(self, st: dict) -> None:
        self.u = np.array(st["u"], float)
        self.v = np.array(st["v"], float)
        self.a = np.array(st["a"], float)
        self.F, self.x = float(st["F"]), float(st["x"])
        self.contact = self.F > 0
