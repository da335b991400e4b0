"""ctypes binding of the C core of the linear catenary (``native/catenary.h``).

``NativeCatenary(params, n_contacts)`` builds the C model from a ``CatenaryParams``; its methods
mirror the C API (initialize, step, state save/restore, queries). The library is compiled on
first use by ``common.native_lib`` into ``native/build/``. ``CatenaryModel`` (model.py) runs the
linear formulation on it; the numpy ``linear.py`` is kept as an independent test oracle.
"""
from __future__ import annotations

import ctypes as C
from pathlib import Path

import numpy as np

from ..common.native_lib import load_library
from .params import MESSENGER_SUPPORTS, CatenaryParams

NATIVE_DIR = Path(__file__).parent / "native"
SOURCES = tuple(sorted(NATIVE_DIR.glob("*.c")))
MAX_DROPPERS_PER_SPAN = 64          # PC_MAX_DROPPERS_PER_SPAN
PC_OK, PC_DISCARD, PC_ERROR = 0, 1, 2
_ERR = 512


class Params(C.Structure):
    """pc_catenary_params (field order of catenary.h)."""

    _fields_ = [("n_spans", C.c_int), ("span_length", C.c_double), ("encumbrance", C.c_double),
                ("stagger", C.c_double), ("contact_wire_height", C.c_double),
                ("presag", C.c_double), ("n_droppers_per_span", C.c_int),
                ("dropper_positions", C.c_double * MAX_DROPPERS_PER_SPAN),
                ("dropper_stiffness", C.c_double), ("dropper_clamp_mass_messenger", C.c_double),
                ("dropper_clamp_mass_contact", C.c_double), ("dropper_linear_mass", C.c_double),
                ("steady_arm_mass", C.c_double), ("steady_arm_stiffness", C.c_double),
                ("messenger_support", C.c_int), ("messenger_support_stiffness", C.c_double),
                ("contact_stiffness", C.c_double), ("rayleigh_alpha", C.c_double),
                ("rayleigh_beta", C.c_double), ("gravity", C.c_double),
                ("cw_tension", C.c_double), ("cw_linear_mass", C.c_double),
                ("cw_bending_stiffness", C.c_double), ("mw_tension", C.c_double),
                ("mw_linear_mass", C.c_double), ("mw_bending_stiffness", C.c_double),
                ("element_length", C.c_double), ("time_step", C.c_double)]


class ContactInput(C.Structure):
    _fields_ = [("x_pantograph", C.c_double), ("z_head", C.c_double), ("v_head", C.c_double),
                ("y_head", C.c_double)]


class ContactOutput(C.Structure):
    _fields_ = [("F_contact", C.c_double), ("z_wire", C.c_double), ("y_contact", C.c_double),
                ("z_head_eq", C.c_double)]


_lib = None


def library() -> C.CDLL:
    """The compiled core (built on first use), with the argument types of catenary.h."""
    global _lib
    if _lib is None:
        lib = load_library(SOURCES, "pcosim_catenary")
        P, V, D, I, S = C.c_void_p, None, C.c_double, C.c_int, C.c_size_t
        dp, ucp = C.POINTER(C.c_double), C.POINTER(C.c_ubyte)
        sig = {
            "pc_catenary_default_params": (Params, []),
            "pc_catenary_new": (P, [C.POINTER(Params), I, C.c_char_p, S]),
            "pc_catenary_free": (V, [P]),
            "pc_catenary_initialize": (I, [P, D, C.POINTER(ContactInput), dp, I,
                                           C.POINTER(ContactOutput), C.c_char_p, S]),
            "pc_catenary_step": (I, [P, D, D, C.POINTER(ContactInput), C.POINTER(ContactOutput),
                                     C.c_char_p, S]),
            "pc_catenary_uplift": (V, [P, dp]),
            "pc_catenary_state_size": (S, [P]),
            "pc_catenary_state_save": (I, [P, C.c_char_p, S]),
            "pc_catenary_state_restore": (I, [P, C.c_char_p, S, C.c_char_p, S]),
            "pc_catenary_n_contacts": (I, [P]), "pc_catenary_n_dof": (I, [P]),
            "pc_catenary_n_stations": (I, [P]), "pc_catenary_n_droppers": (I, [P]),
            "pc_catenary_line_length": (D, [P]),
            "pc_catenary_dropper_lengths": (V, [P, dp]),
            "pc_catenary_dropper_tensions": (V, [P, dp]),
            "pc_catenary_analysis_supports": (V, [P, dp]),
            "pc_catenary_wire_height": (D, [P, D]), "pc_catenary_stagger": (D, [P, D]),
            "pc_catenary_stations": (V, [P, dp]), "pc_catenary_displacement": (V, [P, dp]),
            "pc_catenary_velocity": (V, [P, dp]),
            "pc_catenary_static_displacement": (V, [P, dp]),
            "pc_catenary_slack": (V, [P, ucp]), "pc_catenary_energy": (V, [P, dp, dp]),
            "pc_catenary_band_matrices": (V, [P, dp, dp]),
            "pc_catenary_free_mask": (V, [P, ucp]),
            "pc_catenary_static_forces": (V, [P, dp]),
            "pc_catenary_dropper_elongations": (V, [P, dp]),
            "pc_catenary_solve_effective": (I, [P, D, dp]),
            "pc_catenary_step_jacobian": (I, [P, dp, C.c_char_p, S]),
        }
        for name, (res, args) in sig.items():
            f = getattr(lib, name)
            f.restype, f.argtypes = res, args
        _lib = lib
    return _lib


def to_native(p: CatenaryParams) -> Params:
    """The C parameter struct of a ``CatenaryParams``."""
    if len(p.dropper_positions) > MAX_DROPPERS_PER_SPAN:
        raise ValueError(f"'dropper_positions_m': {len(p.dropper_positions)} droppers per span, "
                         f"the native core takes at most {MAX_DROPPERS_PER_SPAN}")
    cw, mw = p.contact_wire, p.messenger_wire
    s = Params()
    s.n_spans, s.span_length, s.encumbrance = p.n_spans, p.span_length, p.encumbrance
    s.stagger, s.contact_wire_height, s.presag = p.stagger, p.contact_wire_height, p.presag
    s.n_droppers_per_span = len(p.dropper_positions)
    for i, x in enumerate(p.dropper_positions):
        s.dropper_positions[i] = x
    s.dropper_stiffness = p.dropper_stiffness
    s.dropper_clamp_mass_messenger = p.dropper_clamp_mass_messenger
    s.dropper_clamp_mass_contact = p.dropper_clamp_mass_contact
    s.dropper_linear_mass = p.dropper_linear_mass
    s.steady_arm_mass, s.steady_arm_stiffness = p.steady_arm_mass, p.steady_arm_stiffness
    s.messenger_support = MESSENGER_SUPPORTS.index(p.messenger_support)
    s.messenger_support_stiffness = p.messenger_support_stiffness
    s.contact_stiffness = p.contact_stiffness
    s.rayleigh_alpha, s.rayleigh_beta, s.gravity = p.rayleigh_alpha, p.rayleigh_beta, p.gravity
    s.cw_tension, s.cw_linear_mass, s.cw_bending_stiffness = (cw.tension, cw.linear_mass,
                                                             cw.bending_stiffness)
    s.mw_tension, s.mw_linear_mass, s.mw_bending_stiffness = (mw.tension, mw.linear_mass,
                                                             mw.bending_stiffness)
    s.element_length, s.time_step = p.numerics.element_length, p.numerics.time_step
    return s


class NativeError(Exception):
    """A C call answered PC_DISCARD or PC_ERROR; ``status`` says which, the message why."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def _dp(a: np.ndarray):
    return a.ctypes.data_as(C.POINTER(C.c_double))


class NativeCatenary:
    """One C catenary model (owns the pc_catenary object)."""

    def __init__(self, params: CatenaryParams | Params, n_contacts: int = 1):
        lib = self._lib = library()
        self._p = params if isinstance(params, Params) else to_native(params)
        err = C.create_string_buffer(_ERR)
        h = lib.pc_catenary_new(C.byref(self._p), int(n_contacts), err, _ERR)
        if not h:
            raise ValueError(err.value.decode(errors="replace"))
        self._h = C.c_void_p(h)
        self.m = int(n_contacts)
        self.n = lib.pc_catenary_n_dof(self._h)
        self.nd = lib.pc_catenary_n_droppers(self._h)
        self.nn = lib.pc_catenary_n_stations(self._h)
        self.line_length = lib.pc_catenary_line_length(self._h)
        self._in = (ContactInput * self.m)()
        self._out = (ContactOutput * self.m)()
        self._fs = (C.c_double * self.m)()
        self._err = err
        self._up = (C.c_double * 4)()
        self._state_size = lib.pc_catenary_state_size(self._h)
        self._step = lib.pc_catenary_step
        self._uplift = lib.pc_catenary_uplift

    def __del__(self):
        h = getattr(self, "_h", None)
        if h is not None and h.value:
            self._lib.pc_catenary_free(h)
            self._h = None

    def _fail(self, rc: int):
        raise NativeError(rc, self._err.value.decode(errors="replace"))

    # ------------------------------------------------------------ dynamics
    def initialize(self, t0: float, x, F_static, z_head=None, y_head=None):
        """Static equilibrium; returns the list of per-contact (F, z_wire, y_contact, z_head_eq)."""
        for k in range(self.m):
            ci = self._in[k]
            ci.x_pantograph = x[k]
            ci.z_head = 0.0 if z_head is None else z_head[k]
            ci.v_head = 0.0
            ci.y_head = 0.0 if y_head is None else y_head[k]
            self._fs[k] = F_static[k]
        rc = self._lib.pc_catenary_initialize(self._h, t0, self._in, self._fs,
                                              int(z_head is not None), self._out, self._err, _ERR)
        if rc:
            self._fail(rc)
        return [(o.F_contact, o.z_wire, o.y_contact, o.z_head_eq) for o in self._out]

    def step1(self, t: float, dt: float, x: float, zh: float, vh: float, yh: float):
        """One contact: (F_contact, z_wire, y_contact) at t + dt."""
        ci = self._in[0]
        ci.x_pantograph, ci.z_head, ci.v_head, ci.y_head = x, zh, vh, yh
        rc = self._step(self._h, t, dt, self._in, self._out, self._err, _ERR)
        if rc:
            self._fail(rc)
        o = self._out[0]
        return o.F_contact, o.z_wire, o.y_contact

    def step(self, t: float, dt: float, x, zh, vh=None, yh=None):
        """All contacts: list of (F_contact, z_wire, y_contact)."""
        for k in range(self.m):
            ci = self._in[k]
            ci.x_pantograph, ci.z_head = x[k], zh[k]
            ci.v_head = 0.0 if vh is None else vh[k]
            ci.y_head = 0.0 if yh is None else yh[k]
        rc = self._step(self._h, t, dt, self._in, self._out, self._err, _ERR)
        if rc:
            self._fail(rc)
        return [(o.F_contact, o.z_wire, o.y_contact) for o in self._out]

    def uplift(self) -> tuple[float, float, float, float]:
        self._uplift(self._h, self._up)
        return tuple(self._up)

    # ------------------------------------------------------------ state
    def save_state(self) -> bytes:
        buf = C.create_string_buffer(self._state_size)
        if self._lib.pc_catenary_state_save(self._h, buf, self._state_size):
            raise NativeError(PC_ERROR, "catenary: state save failed")
        return buf.raw

    def restore_state(self, data: bytes) -> None:
        rc = self._lib.pc_catenary_state_restore(self._h, data, len(data), self._err, _ERR)
        if rc:
            self._fail(rc)

    # ------------------------------------------------------------ queries
    def _vec(self, fn, size, dtype=np.float64):
        a = np.zeros(size, dtype)
        ptr = a.ctypes.data_as(C.POINTER(C.c_ubyte if dtype == np.uint8 else C.c_double))
        getattr(self._lib, fn)(self._h, ptr)
        return a

    @property
    def u(self) -> np.ndarray:
        return self._vec("pc_catenary_displacement", self.n)

    @property
    def v(self) -> np.ndarray:
        return self._vec("pc_catenary_velocity", self.n)

    @property
    def u0(self) -> np.ndarray:
        return self._vec("pc_catenary_static_displacement", self.n)

    @property
    def slack(self) -> np.ndarray:
        return self._vec("pc_catenary_slack", self.nd, np.uint8).astype(bool)

    @property
    def stations(self) -> np.ndarray:
        return self._vec("pc_catenary_stations", self.nn)

    @property
    def dropper_lengths(self) -> np.ndarray:
        return self._vec("pc_catenary_dropper_lengths", self.nd)

    @property
    def dropper_tensions(self) -> np.ndarray:
        return self._vec("pc_catenary_dropper_tensions", self.nd)

    @property
    def static_forces(self) -> np.ndarray:
        return self._vec("pc_catenary_static_forces", self.n)

    @property
    def free_mask(self) -> np.ndarray:
        return self._vec("pc_catenary_free_mask", self.n, np.uint8).astype(bool)

    def dropper_elongations(self) -> np.ndarray:
        return self._vec("pc_catenary_dropper_elongations", self.nd)

    def analysis_supports(self) -> np.ndarray:
        return self._vec("pc_catenary_analysis_supports", 3)

    def wire_height(self, x: float) -> float:
        return self._lib.pc_catenary_wire_height(self._h, float(x))

    def stagger(self, x: float) -> float:
        return self._lib.pc_catenary_stagger(self._h, float(x))

    def energy(self) -> tuple[float, float]:
        T, V = C.c_double(), C.c_double()
        self._lib.pc_catenary_energy(self._h, C.byref(T), C.byref(V))
        return T.value, V.value

    def band_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(K_s, M) in row band storage, shape (n_dof, 6): ab[i, k] = A(i, i+k)."""
        K = np.zeros((self.n, 6))
        M = np.zeros((self.n, 6))
        self._lib.pc_catenary_band_matrices(self._h, _dp(K), _dp(M))
        return K, M

    # ------------------------------------------------------------ step Jacobian
    JACOBIAN_INPUTS = ("x_pantograph", "z_head", "v_head", "y_head", "F_static")
    JACOBIAN_OUTPUTS = ("F_contact", "z_wire", "y_contact", "z_head_eq")
    JACOBIAN_LINE_OUTPUTS = ("uplift_support_1", "uplift_support_2", "uplift_support_3",
                             "uplift_max_analysis")

    def step_jacobian(self) -> np.ndarray:
        """d outputs / d inputs of the last step (catenary.h pc_catenary_step_jacobian), shape
        (4 m + 4, 5 m): rows 4k + (F_contact, z_wire, y_contact, z_head_eq) of contact k, then
        the uplifts (JACOBIAN_LINE_OUTPUTS); columns 5k + (x_pantograph, z_head, v_head, y_head,
        F_static). Before the first step: the instantaneous derivative (dt -> 0)."""
        J = np.zeros((4 * self.m + 4, 5 * self.m))
        rc = self._lib.pc_catenary_step_jacobian(self._h, _dp(J), self._err, _ERR)
        if rc:
            self._fail(rc)
        return J

    def solve_effective(self, h: float, b: np.ndarray) -> None:
        """b <- K_eff(h)^-1 b in place (b contiguous float64 of n_dof)."""
        if self._lib.pc_catenary_solve_effective(self._h, float(h), _dp(b)):
            raise NativeError(PC_ERROR, f"solve_effective: bad step {h}")
