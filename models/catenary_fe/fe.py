"""Mesh, Hermite beam elements and banded assembly of the two-wire catenary.

Degrees of freedom: at every mesh station (a position x shared by both wires) four DOFs,
``[w_c, theta_c, w_m, theta_m]`` (vertical displacement [m] and slope [rad] of the contact and
messenger wire). With this interleaving the element couplings (station i to i+1) and the droppers
(w_c to w_m at one station) give a symmetric band matrix of half-bandwidth 5.

Element matrices (cubic Hermite shape functions, length h; Przemieniecki 1968, Cook et al. 2002):

    K_b = EI/h^3 [12 6h -12 6h; 6h 4h^2 -6h 2h^2; ...]            bending
    K_g = T/(30h) [36 3h -36 3h; 3h 4h^2 -3h -h^2; ...]            geometric (tension)
    M   = rhoA h/420 [156 22h 54 -13h; 22h 4h^2 13h -3h^2; ...]   consistent mass
    f_q = q h [1/2, h/12, 1/2, -h/12]                              uniform load q [N/m]
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

NDOF = 4                     # DOFs per station
W_C, TH_C, W_M, TH_M = 0, 1, 2, 3
BANDWIDTH = 5                # half-bandwidth of every assembled matrix


def hermite(xi: float, h: float) -> tuple[float, float, float, float]:
    """Cubic Hermite shape functions at xi in [0, 1] of an element of length h [m]."""
    xi2 = xi * xi
    xi3 = xi2 * xi
    return (1.0 - 3.0 * xi2 + 2.0 * xi3, h * (xi - 2.0 * xi2 + xi3),
            3.0 * xi2 - 2.0 * xi3, h * (xi3 - xi2))


def beam_element_matrices(h: np.ndarray, EI: float, T: float, rhoA: float):
    """Stacked (ne, 4, 4) bending+geometric stiffness and consistent mass of Hermite elements."""
    h = np.asarray(h, float)[:, None, None]
    kb = np.array([[12, 6, -12, 6], [6, 4, -6, 2], [-12, -6, 12, -6], [6, 2, -6, 4]], float)
    kg = np.array([[36, 3, -36, 3], [3, 4, -3, -1], [-36, -3, 36, -3], [3, -1, -3, 4]], float)
    mm = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22],
                   [-13, -3, -22, 4]], float)
    # powers of h per entry: rotation DOFs (1, 3) carry one h each
    p = np.array([0, 1, 0, 1])
    hp = h ** (p[:, None] + p[None, :])
    K = EI / h ** 3 * kb * hp + T / (30.0 * h) * kg * hp
    M = rhoA * h / 420.0 * mm * hp
    return K, M


def beam_element_load(h: np.ndarray, q: float) -> np.ndarray:
    """(ne, 4) consistent nodal loads of a uniform load q [N/m] (positive up)."""
    h = np.asarray(h, float)
    return q * np.stack([h / 2, h * h / 12, h / 2, -h * h / 12], axis=1)


@dataclass(frozen=True)
class Mesh:
    """Stations along the line and where supports and droppers sit.

    Attributes
    ----------
    x : (n_nodes,) station positions [m], from 0 at the first support
    h : (n_nodes-1,) element lengths [m]
    support_nodes : (n_spans+1,) station index of each support
    dropper_nodes : (n_droppers,) station index of each dropper
    dropper_span : (n_droppers,) span index (0-based) of each dropper
    """

    x: np.ndarray
    h: np.ndarray
    support_nodes: np.ndarray
    dropper_nodes: np.ndarray
    dropper_span: np.ndarray

    @property
    def n_nodes(self) -> int:
        return self.x.size

    @property
    def n_dof(self) -> int:
        return NDOF * self.x.size

    @cached_property
    def x_list(self) -> list[float]:
        """The station positions as Python floats (for bisect)."""
        return self.x.tolist()

    def element_index(self, xq: float) -> int:
        """Index of the element containing xq [m] (the first / last one beyond the ends)."""
        return min(max(bisect_right(self.x_list, xq) - 1, 0), self.h.size - 1)

    def locate(self, xq: float) -> tuple[int, float]:
        """Element index and local coordinate xi in [0, 1] of position xq [m]."""
        e = self.element_index(xq)
        return e, (xq - self.x[e]) / self.h[e]


def build_mesh(n_spans: int, span_length: float, dropper_positions, element_length: float) -> Mesh:
    """Stations at every support and dropper; each interval between them split into equal
    elements no longer than ``element_length``."""
    breaks = [0.0]
    sup, drop, dspan = [0], [], []
    xs = [0.0]
    for s in range(n_spans):
        x0 = s * span_length
        local = list(dropper_positions) + [span_length]
        for i, xl in enumerate(local):
            a, b = breaks[-1], x0 + xl
            n = max(1, int(np.ceil((b - a) / element_length - 1e-9)))
            xs.extend(a + (b - a) * np.arange(1, n + 1) / n)
            breaks.append(b)
            if i < len(local) - 1:
                drop.append(len(xs) - 1)
                dspan.append(s)
            else:
                sup.append(len(xs) - 1)
    x = np.array(xs)
    x[np.array(sup)] = np.arange(n_spans + 1) * span_length   # exact support positions
    return Mesh(x=x, h=np.diff(x), support_nodes=np.array(sup), dropper_nodes=np.array(drop, int),
                dropper_span=np.array(dspan, int))


def assemble_wire(mesh: Mesh, comp: int, Ke: np.ndarray, Me: np.ndarray, fe: np.ndarray):
    """COO triplets (rows, cols, K values, M values) and load vector of one wire's beam elements.

    ``comp`` is W_C or W_M: the wire's vertical DOF index inside a station.
    """
    ne = mesh.h.size
    n0 = np.arange(ne)
    dofs = np.stack([NDOF * n0 + comp, NDOF * n0 + comp + 1,
                     NDOF * (n0 + 1) + comp, NDOF * (n0 + 1) + comp + 1], axis=1)   # (ne, 4)
    rows = np.repeat(dofs, 4, axis=1).ravel()
    cols = np.tile(dofs, (1, 4)).ravel()
    f = np.zeros(mesh.n_dof)
    np.add.at(f, dofs.ravel(), fe.ravel())
    return rows, cols, Ke.ravel(), Me.ravel(), f


def to_band(A: sp.spmatrix, u: int = BANDWIDTH) -> np.ndarray:
    """Upper band storage (LAPACK 'U': ab[u + i - j, j] = A[i, j]) of a symmetric matrix."""
    A = sp.csr_matrix(A)
    n = A.shape[0]
    ab = np.zeros((u + 1, n))
    for k in range(u + 1):
        ab[u - k, k:] = A.diagonal(k)
    if sp.triu(A, u + 1).nnz:
        raise ValueError("matrix is wider than the band")
    return ab
