"""ctypes binding of the lumped pantograph C core (``native/lumped.h``).

``NativeLumpedPantograph(params, F_static, working_height_default)`` follows the core protocol
of models/README.md with the ports of ``fmus/ports.py`` (``pantograph('lumped')``): the in-process slave and
the native FMU ``pantograph_lumped`` run the same C code, so their numbers are the same bits. The
library is compiled on first use by ``common.native_lib`` into ``native/build/``.
"""
from __future__ import annotations

import ctypes as C
import math
from pathlib import Path

from ..common.errors import InputError
from ..common.native_lib import load_library
from ..common.params import ConfigError

NATIVE_DIR = Path(__file__).parent / "native"
SOURCES = (NATIVE_DIR / "lumped.c",)
MAX_MASSES = 8                       # PL_MAX_MASSES
PL_OK = 0
_ERR = 512
# pl_inputs field order; the step reads these ports (the others only enter y_head or nothing)
INPUT_FIELDS = ("F_contact", "z_base", "phi_base", "y_base", "F_aero_z", "F_em_z", "z_head_eq")
INPUT_DEFAULTS = {"z_base": 3.9}
JACOBIAN_OUTPUTS = ("z_head", "v_head", "y_head", "F_static")       # rows of pl_step_jacobian


class Params(C.Structure):
    _fields_ = [("n", C.c_int), ("mass", C.c_double * MAX_MASSES),
                ("k", C.c_double * MAX_MASSES), ("c", C.c_double * MAX_MASSES),
                ("static_force", C.c_double)]


class Inputs(C.Structure):
    _fields_ = [(n, C.c_double) for n in INPUT_FIELDS]


class Outputs(C.Structure):
    _fields_ = [(n, C.c_double) for n in ("z_head", "v_head", "y_head", "F_static")]


_lib = None


def library() -> C.CDLL:
    """The compiled core (built on first use) with the argument types of lumped.h."""
    global _lib
    if _lib is None:
        lib = load_library(SOURCES, "pcosim_lumped")
        P, D, I, S, dp = C.c_void_p, C.c_double, C.c_int, C.c_size_t, C.POINTER(C.c_double)
        for name, res, args in (
                ("pl_builtin_params", I, [I, C.POINTER(Params)]),
                ("pl_new", P, [C.POINTER(Params), D, D, C.c_char_p, S]),
                ("pl_free", None, [P]),
                ("pl_initialize", I, [P, D, C.POINTER(Inputs), C.POINTER(Outputs), C.c_char_p, S]),
                ("pl_step", I, [P, D, D, C.POINTER(Inputs), C.POINTER(Outputs), C.c_char_p, S]),
                ("pl_state_size", S, [P]), ("pl_state_save", None, [P, C.c_char_p]),
                ("pl_state_load", None, [P, C.c_char_p]),
                ("pl_discrete", I, [P, D, dp, dp, dp, dp]), ("pl_n", I, [P]),
                ("pl_step_jacobian", I, [P, dp, C.c_char_p, S])):
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        _lib = lib
    return _lib


def builtin_params(variant: str) -> Params:
    """The C core's built-in data set of ``variant`` ('two_mass' or 'three_mass')."""
    which = {"two_mass": 0, "three_mass": 1}.get(variant)
    if which is None:
        raise ConfigError(f"unknown lumped pantograph variant {variant!r} "
                          "(expected 'two_mass' or 'three_mass')")
    p = Params()
    library().pl_builtin_params(which, C.byref(p))
    return p


def params_from(masses, k, c, static_force: float) -> Params:
    """Params from sequences (head first), e.g. a ``pantograph_lumped.params.LumpedParams``."""
    n = len(masses)
    if not 1 <= n <= MAX_MASSES or len(k) != n or len(c) != n:
        raise ConfigError(f"lumped pantograph: 1..{MAX_MASSES} masses with as many stiffnesses "
                          f"and dampings, got {len(masses)}, {len(k)}, {len(c)}")
    p = Params()
    p.n = n
    for i in range(n):
        p.mass[i], p.k[i], p.c[i] = float(masses[i]), float(k[i]), float(c[i])
    p.static_force = float(static_force)
    return p


class NativeLumpedPantograph:
    """The C core behind the pantograph port contract (core protocol of models/README.md)."""

    def __init__(self, params: Params, F_static: float | None = None,
                 working_height_default: float = 1.4):
        self._lib = library()
        self._err = C.create_string_buffer(_ERR)
        F = -1.0 if F_static is None else float(F_static)
        h = self._lib.pl_new(C.byref(params), F, float(working_height_default), self._err, _ERR)
        if not h:
            raise ConfigError(self._err.value.decode())
        self._h = C.c_void_p(h)
        self.n = self._lib.pl_n(self._h)
        self._in, self._out = Inputs(), Outputs()
        self._state = C.create_string_buffer(self._lib.pl_state_size(self._h))

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            self._lib.pl_free(h)
            self._h = None

    def _set_inputs(self, inputs: dict) -> None:
        for name in INPUT_FIELDS:
            setattr(self._in, name, float(inputs.get(name, INPUT_DEFAULTS.get(name, 0.0))))

    def _result(self, rc: int, inputs: dict, t: float) -> dict:
        if rc != PL_OK:
            raise InputError(self._err.value.decode())
        if not math.isfinite(sum(inputs.values())):     # inputs the core does not read
            for name, v in inputs.items():
                if not math.isfinite(v):
                    raise InputError(f"input '{name}' is not finite ({v!r}) at t = {t:.6g} s")
        o = self._out
        return {"z_head": o.z_head, "v_head": o.v_head, "y_head": o.y_head,
                "F_static": o.F_static}

    def initialize(self, t0: float, inputs: dict) -> dict:
        self._set_inputs(inputs)
        rc = self._lib.pl_initialize(self._h, float(t0), C.byref(self._in), C.byref(self._out),
                                     self._err, _ERR)
        return self._result(rc, inputs, t0)

    def step(self, t: float, dt: float, inputs: dict) -> dict:
        self._set_inputs(inputs)
        rc = self._lib.pl_step(self._h, float(t), float(dt), C.byref(self._in),
                               C.byref(self._out), self._err, _ERR)
        return self._result(rc, inputs, t)

    def get_state(self) -> bytes:
        self._lib.pl_state_save(self._h, self._state)
        return self._state.raw

    def set_state(self, state: bytes) -> None:
        if len(state) != len(self._state):
            raise InputError(f"lumped pantograph state of {len(state)} bytes, expected "
                             f"{len(self._state)}")
        self._lib.pl_state_load(self._h, state)

    def interface_jacobian(self, outputs, inputs):
        """Step Jacobian d outputs(t+dt) / d inputs over the last step (n_out x n_in, port
        names; lumped.h pl_step_jacobian, exact): inputs the step does not read (F_em_x, F_em_y,
        the per-component aerodynamic forces) give zero columns."""
        import numpy as np
        J = np.zeros((len(JACOBIAN_OUTPUTS), len(INPUT_FIELDS)))
        if self._lib.pl_step_jacobian(self._h, J.ctypes.data_as(C.POINTER(C.c_double)),
                                      self._err, _ERR) != PL_OK:
            raise InputError(self._err.value.decode())
        return jacobian_entries(J, outputs, inputs)

    def discrete(self, dt: float):
        """(Phi, G_f, G_w, G_s) of a step dt as computed in C (tests)."""
        import numpy as np
        n2 = 2 * self.n
        Phi, Gf, Gw, Gs = np.zeros((n2, n2)), np.zeros(n2), np.zeros(n2), np.zeros(n2)
        ptr = [a.ctypes.data_as(C.POINTER(C.c_double)) for a in (Phi, Gf, Gw, Gs)]
        if self._lib.pl_discrete(self._h, float(dt), *ptr) != PL_OK:
            raise InputError(f"no discrete-time matrices for dt = {dt!r}")
        return Phi, Gf, Gw, Gs


def jacobian_entries(J, outputs, inputs):
    """J[outputs, inputs] of a step Jacobian with rows JACOBIAN_OUTPUTS and columns INPUT_FIELDS;
    a known input the model does not read gives a zero column."""
    import numpy as np
    from ..common.pantograph import COMPONENTS
    unread = {"F_em_x", "F_em_y"} | {f"F_aero_{a}_{c}" for a in "xyz" for c in COMPONENTS}
    rows = {n: i for i, n in enumerate(JACOBIAN_OUTPUTS)}
    cols = {n: i for i, n in enumerate(INPUT_FIELDS)}
    out = np.zeros((len(outputs), len(inputs)))
    for a, name in enumerate(outputs):
        if name not in rows:
            raise InputError(f"lumped pantograph: '{name}' is not an output (outputs: "
                             f"{', '.join(JACOBIAN_OUTPUTS)})")
        for b, inp in enumerate(inputs):
            if inp in cols:
                out[a, b] = J[rows[name], cols[inp]]
            elif inp not in unread:
                raise InputError(f"lumped pantograph: '{inp}' is not a continuous input")
    return out
