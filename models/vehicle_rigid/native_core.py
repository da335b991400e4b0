"""ctypes binding of the rigid-vehicle C core (``native/rigid.h``).

``NativeRigidVehicle(params)`` follows the core protocol of models/README.md with the ports of
``fmus/ports.py`` ``VEHICLE_TRACK`` (no inputs): the in-process slave and the native FMU
``vehicle_rigid`` run the same C code, so their numbers are the same bits. The library is
compiled on first use by ``common.native_lib`` into ``native/build/``.
"""
from __future__ import annotations

import ctypes as C
from pathlib import Path

from ..common.errors import InputError
from ..common.native_lib import load_library
from ..common.params import ConfigError

NATIVE_DIR = Path(__file__).parent / "native"
SOURCES = (NATIVE_DIR / "rigid.c",)
RV_OK = 0
_ERR = 512
PARAMETERS = ("speed", "acceleration", "speed_target", "accel_start", "x0", "h_roof")
OUTPUTS = ("x_pantograph", "v_train", "z_base", "phi_base", "y_base", "z_irr_left",
           "z_irr_right")


class Params(C.Structure):
    _fields_ = [(n, C.c_double) for n in PARAMETERS]


class Outputs(C.Structure):
    _fields_ = [(n, C.c_double) for n in OUTPUTS]


_lib = None


def library() -> C.CDLL:
    """The compiled core (built on first use) with the argument types of rigid.h."""
    global _lib
    if _lib is None:
        lib = load_library(SOURCES, "pcosim_rigid_vehicle")
        P, D, I, S, dp = C.c_void_p, C.c_double, C.c_int, C.c_size_t, C.POINTER(C.c_double)
        for name, res, args in (
                ("rv_default_params", Params, []),
                ("rv_new", P, [C.POINTER(Params), C.c_char_p, S]),
                ("rv_free", None, [P]),
                ("rv_initialize", I, [P, D, C.POINTER(Outputs), C.c_char_p, S]),
                ("rv_step", I, [P, D, D, C.POINTER(Outputs), C.c_char_p, S]),
                ("rv_motion", None, [P, D, dp, dp]),
                ("rv_state_size", S, []), ("rv_state_save", None, [P, C.c_char_p]),
                ("rv_state_load", None, [P, C.c_char_p])):
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        _lib = lib
    return _lib


class NativeRigidVehicle:
    """The C core behind the vehicle port contract (core protocol of models/README.md)."""

    def __init__(self, **params: float):
        self._lib = library()
        self._err = C.create_string_buffer(_ERR)
        p = self._lib.rv_default_params()
        for name, value in params.items():
            if name not in PARAMETERS:
                raise ConfigError(f"rigid vehicle: unknown parameter {name!r} (parameters: "
                                  f"{', '.join(PARAMETERS)})")
            setattr(p, name, float(value))
        h = self._lib.rv_new(C.byref(p), self._err, _ERR)
        if not h:
            raise ConfigError(f"rigid vehicle: {self._err.value.decode()}")
        self._h = C.c_void_p(h)
        self._out = Outputs()
        self._state = C.create_string_buffer(self._lib.rv_state_size())

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            self._lib.rv_free(h)
            self._h = None

    def _result(self, rc: int) -> dict[str, float]:
        if rc != RV_OK:
            raise InputError(f"rigid vehicle: {self._err.value.decode()}")
        o = self._out
        return {n: getattr(o, n) for n in OUTPUTS}

    def initialize(self, t0: float, inputs: dict) -> dict[str, float]:
        return self._result(self._lib.rv_initialize(self._h, float(t0), C.byref(self._out),
                                                    self._err, _ERR))

    def step(self, t: float, dt: float, inputs: dict) -> dict[str, float]:
        return self._result(self._lib.rv_step(self._h, float(t), float(dt),
                                              C.byref(self._out), self._err, _ERR))

    def motion(self, tau: float) -> tuple[float, float]:
        """(X [m], v [m/s]) at tau = t - t0 [s]."""
        X, v = C.c_double(), C.c_double()
        self._lib.rv_motion(self._h, float(tau), C.byref(X), C.byref(v))
        return X.value, v.value

    def get_state(self) -> bytes:
        self._lib.rv_state_save(self._h, self._state)
        return self._state.raw

    def set_state(self, state: bytes) -> None:
        if len(state) != len(self._state):
            raise InputError(f"rigid vehicle state of {len(state)} bytes, expected "
                             f"{len(self._state)}")
        self._lib.rv_state_load(self._h, state)
