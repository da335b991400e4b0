"""Slaves: what the master steps. An FMU through fmpy, or a core in-process, behind one interface.

Call order (both kinds): ``instantiate(t0)`` → ``set_parameters`` → ``enter_init`` →
(``set_real``/``get_real``)* → ``exit_init`` → (``set_real`` → ``do_step`` → ``get_real``)* →
``terminate``. ``get_state``/``set_state`` after ``exit_init`` when ``can_rollback``.

Every failure becomes a :class:`~cosim.errors.SlaveError` naming the component, the call,
the simulation time and carrying the FMU's own log messages; a step the slave refuses but may
take smaller (fmi2Discard, a core's StepFailed) is the status :attr:`Status.DISCARD` returned by
``do_step``, so the master knows who discarded without reading log text.
"""
from __future__ import annotations

import enum
import importlib
import time as _time
from ctypes import c_double, c_uint
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from fmus.runtime import CoreFailure

from .errors import FmuFileError, SlaveError
from .fmu_files import extract_archive


_KEEP_LOADED: list = []  # FMU libraries stay loaded for the life of the process
_LOG_SINKS: dict[int, list[str]] = {}
_LABELS = ["ok", "warning", "discard", "error", "fatal", "pending"]


class Status(enum.Enum):
    """The status of an FMI call (fmi2Status, by value), for every kind of slave.

    True as a condition when the call did what was asked (OK, WARNING): ``if not
    slave.do_step(t, dt)`` reads "if the step was not taken"."""

    OK = 0
    WARNING = 1
    DISCARD = 2
    ERROR = 3
    FATAL = 4
    PENDING = 5

    def __bool__(self) -> bool:
        return self.value <= 1


_STATUS = tuple(Status)


def _log_to_sink(env, instance, status, category, message):
    sink = _LOG_SINKS.get(env or 0)
    if sink is None:
        return
    text = message.decode("utf-8", "replace") if message else ""
    label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
    sink.append(f"[{label}] {text.strip()}")
    del sink[:-200]


def _make_global_logger():
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE
    return fmi2CallbackLoggerTYPE(_log_to_sink)


_GLOBAL_LOGGER = _make_global_logger()
_EXTRACTED: dict = {}


def _extracted(path: Path) -> Path:
    """Extract an FMU once per process and file version.

    A pythonfmu shim cannot be unloaded and loaded again in a live interpreter (its second
    instantiation fails, and a second copy of the library crashes in fmi2Terminate), so every
    instance of one FMU file shares one extracted folder and one loaded library.
    """
    st = path.stat() if path.is_file() else None
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size) if st else None
    if key is None or key not in _EXTRACTED:
        target = extract_archive(path, "modelDescription.xml", "FMU")
        if key is None:
            return target
        _EXTRACTED[key] = target
    return _EXTRACTED[key]


@dataclass(frozen=True)
class VarInfo:
    name: str
    vr: int
    causality: str          # input | output | parameter | local | calculatedParameter
    type: str               # Real | Integer | Boolean | String | Enumeration
    unit: str
    start: Any
    depends: tuple[str, ...] | None  # outputs: inputs with direct feedthrough (None: unknown=all)
    description: str = ""
    min: float = -np.inf             # declared range (Real variables)
    max: float = np.inf
    declared_type: str = ""          # Enumeration: the name of its type (TypeDefinitions)
    shape: tuple = ()                # FMI 3.0 array variable: its dimensions (scalar: ())
    variability: str = "continuous"  # continuous | discrete | fixed | tunable | constant


# The FMI 2.0 types of variables that are not Real, and the fmi2Get/Set function of each
DISCRETE_TYPES = ("Integer", "Enumeration", "Boolean", "String")
FMI2_FUNCTION_TYPE = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer",
                      "Boolean": "Boolean", "String": "String"}


def _bound(value, default: float) -> float:
    return default if value is None or value == "" else float(value)


STEP_JACOBIAN_TOOL = "org.pcosim"   # VendorAnnotations tool of the step-Jacobian marker


def declares_step_jacobian(unzip_dir: Path, md) -> bool:
    """The FMU's directional derivative is the *step Jacobian* of the interface-Jacobian
    contract (docs/master_comparison.md): providesDirectionalDerivative="true" and the marker
    ``<VendorAnnotations><Tool name="org.pcosim"><InterfaceJacobian semantics="step"/>``. FMI
    2.0 defines the co-simulation derivative at a fixed state instead, so an FMU without the
    marker is treated as not providing step Jacobians (finite differences are used)."""
    from xml.etree import ElementTree
    if md.coSimulation is None or not md.coSimulation.providesDirectionalDerivative or \
            not md.fmiVersion.startswith("2"):
        return False
    try:
        root = ElementTree.parse(Path(unzip_dir) / "modelDescription.xml").getroot()
    except (OSError, ElementTree.ParseError):
        return False
    for tool in root.iterfind("VendorAnnotations/Tool"):
        if tool.get("name") == STEP_JACOBIAN_TOOL and any(
                el.get("semantics") == "step" for el in tool.iterfind("InterfaceJacobian")):
            return True
    return False


class Slave(Protocol):
    """What the engine steps: an FMU through fmpy (:class:`FmuSlave`) or a core in-process
    (:class:`CoreSlave`). ``do_step`` returns :class:`Status` ``OK`` or ``DISCARD``; every other
    failure raises :class:`~cosim.errors.SlaveError`."""

    name: str
    variables: dict[str, "VarInfo"]
    can_rollback: bool
    wall_time: float

    def instantiate(self, t0: float) -> None: ...
    def set_parameters(self, values: dict[str, Any]) -> None: ...
    def enter_init(self) -> None: ...
    def exit_init(self) -> None: ...
    def set_real(self, vrs: np.ndarray, values: np.ndarray) -> None: ...
    def get_real(self, vrs: np.ndarray, out: np.ndarray) -> np.ndarray: ...
    def set_discrete(self, kind: str, vrs: list[int], values: list) -> None: ...
    def get_discrete(self, kind: str, vrs: list[int]) -> list: ...
    def do_step(self, t: float, dt: float) -> Status: ...
    def get_state(self) -> Any: ...
    def set_state(self, state: Any) -> None: ...
    def free_state(self, state: Any) -> None: ...
    def terminate(self) -> None: ...
    def real_vrs(self, names) -> np.ndarray: ...
    def outputs(self) -> list[str]: ...
    def calculated_parameters(self) -> dict[str, float]: ...
    # interface-Jacobian contract: the step Jacobian after the last do_step
    provides_step_jacobian: bool
    def directional_derivative(self, unknown_vrs: np.ndarray, known_vrs: np.ndarray,
                               seed: np.ndarray, out: np.ndarray) -> np.ndarray: ...


class SlaveBase:
    """Common bookkeeping of the two slaves: name, variables, time spent."""

    name: str
    variables: dict[str, VarInfo]
    can_rollback: bool = True
    can_serialize: bool = True
    can_vary_step: bool = True         # canHandleVariableCommunicationStepSize
    once_per_process: bool = False     # canBeInstantiatedOnlyOncePerProcess
    needs_execution_tool: bool = False
    separate_process: bool = False     # runs in a worker process of its own

    def __init__(self, name: str):
        self.name = name
        self.wall_time = 0.0
        self.t = None

    def real_vrs(self, names) -> np.ndarray:
        return np.array([self.variables[n].vr for n in names], dtype=np.uint32)

    # -- the hot path: one buffer and one call per direction, made once ------------------------
    def input_port(self, vrs: np.ndarray):
        """(values, push) for the Real inputs ``vrs``: the master writes ``values`` in place and
        ``push()`` passes them to the slave (one set_real). Made once per connection set."""
        values = np.zeros(len(vrs))
        return values, lambda: self.set_real(vrs, values)

    def output_port(self, vrs: np.ndarray):
        """(values, pull) for the Real outputs ``vrs``: ``pull()`` fills ``values`` (one
        get_real)."""
        values = np.zeros(len(vrs))
        return values, lambda: self.get_real(vrs, values)

    def inputs(self) -> list[str]:
        return [n for n, v in self.variables.items() if v.causality == "input"]

    def outputs(self) -> list[str]:
        return [n for n, v in self.variables.items() if v.causality == "output"]

    def calculated_parameters(self) -> dict[str, float]:
        """Real and Integer calculated parameters (after initialization); none by default."""
        return {}

    def set_discrete(self, kind: str, vrs: list[int], values: list) -> None:
        """Integer/Enumeration (int), Boolean (bool) or String (str) values; a slave without
        such variables never gets this call (the connection plan checks the types)."""
        raise SlaveError(self.name, f"set {kind}", self.t, f"'{self.name}' has no {kind} "
                         "variables")

    def get_discrete(self, kind: str, vrs: list[int]) -> list:
        raise SlaveError(self.name, f"get {kind}", self.t, f"'{self.name}' has no {kind} "
                         "variables")

    def _calculated_names(self) -> list[tuple[str, str]]:
        return [(n, v.type) for n, v in self.variables.items()
                if v.causality == "calculatedParameter" and v.type in ("Real", "Integer")]

    provides_step_jacobian = False

    def directional_derivative(self, unknown_vrs, known_vrs, seed, out):
        raise SlaveError(self.name, "fmi2GetDirectionalDerivative", self.t,
                         f"'{self.name}' provides no step Jacobian")


# ------------------------------------------------------------------------------------------------
class FmuSlave(SlaveBase):
    """An FMI 2.0 co-simulation FMU loaded with fmpy."""

    def __init__(self, name: str, path: str | Path):
        super().__init__(name)
        from fmpy import read_model_description
        self.path = Path(path)
        self.unzip_dir = _extracted(self.path)
        try:
            md = read_model_description(str(self.unzip_dir), validate=False)
        except Exception as exc:
            raise FmuFileError(f"{self.path}: cannot read modelDescription.xml: {exc}") from None
        if md.coSimulation is None:
            raise FmuFileError(f"{self.path}: not a co-simulation FMU")
        self.md = md
        self.fmi_version = md.fmiVersion
        fmi3 = md.fmiVersion.startswith("3")
        if fmi3 and type(self) is FmuSlave:
            raise FmuFileError(f"{self.path}: an FMI {md.fmiVersion} FMU (open it with "
                               "cosim.slaves.fmu_slave)")
        self._md_type = {v.name: v.type for v in md.modelVariables}
        self.can_rollback = bool(md.coSimulation.canGetAndSetFMUstate)
        self.can_serialize = bool(md.coSimulation.canSerializeFMUstate)
        cs = md.coSimulation   # capability flags (the plan and open_slave act on them)
        self.can_vary_step = bool(cs.canHandleVariableCommunicationStepSize)
        self.once_per_process = bool(cs.canBeInstantiatedOnlyOncePerProcess)
        self.needs_execution_tool = bool(cs.needsExecutionTool)
        deps = {}
        for u in md.outputs:
            if u.dependencies is None:
                deps[u.variable.name] = None
            else:
                deps[u.variable.name] = tuple(d.name for d in u.dependencies)
        from .slaves_fmi3 import engine_type
        self.variables = {
            v.name: VarInfo(v.name, v.valueReference, v.causality,
                            engine_type(v.type) if fmi3 else v.type,
                            v.unit or (v.declaredType.unit if v.declaredType else "") or "",
                            v.start, deps.get(v.name), v.description or "",
                            _bound(v.min, -np.inf) if v.type == "Real" else -np.inf,
                            _bound(v.max, np.inf) if v.type == "Real" else np.inf,
                            v.declaredType.name if v.declaredType is not None else "",
                            tuple(d.start if d.start is not None else "?"
                                  for d in (getattr(v, "dimensions", None) or [])),
                            v.variability or "continuous")
            for v in md.modelVariables}
        self.log: list[str] = []
        self._fmu = None
        self._dead = False   # a call failed: pythonfmu has released the instance (fmi2Fatal)
        self._buffers: dict[int, tuple] = {}

    # -- logging -----------------------------------------------------------------------------
    def _make_callbacks(self):
        """FMI callbacks whose logger appends to this slave's ``log``.

        fmpy's printf-formatting proxy keeps one global Python logger, so every slave gets the
        same logger function and is told apart by the componentEnvironment pointer.
        """
        from ctypes import byref, c_void_p
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions)
        cb = fmi2CallbackFunctions()
        cb.logger = _GLOBAL_LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        key = len(_LOG_SINKS) + 1
        _LOG_SINKS[key] = self.log
        cb.componentEnvironment = c_void_p(key)
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(byref(cb))
        except Exception:  # pragma: no cover - the proxy only formats printf arguments
            pass
        self._logger_ref = cb
        return cb

    def _call(self, call: str, fn, *args):
        """An FMI call through fmpy's wrapper; a failure takes the one status path below."""
        n_log = len(self.log)
        t0 = _time.perf_counter()
        try:
            return fn(*args)
        except Exception as exc:
            status = getattr(exc, "status", None)   # fmpy's FMICallException carries it
            if not isinstance(status, int):
                self._dead = True
                raise SlaveError(self.name, call, self.t, f"{exc} [{self.path.name}]",
                                 self.log[n_log:] or self.log[-5:]) from None
            raise self._status_error(call, status, n_log) from None
        finally:
            self.wall_time += _time.perf_counter() - t0

    # -- FMI ---------------------------------------------------------------------------------
    def instantiate(self, t0: float) -> None:
        from fmpy.fmi2 import FMU2Slave
        self.t = t0
        self._fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.unzip_dir),
                              modelIdentifier=self.md.coSimulation.modelIdentifier,
                              instanceName=self.name)
        self._callbacks = self._make_callbacks()
        if self.once_per_process:   # the library has had its one instance in this process
            _ONCE[str(self.unzip_dir)] = True
        self._call("fmi2Instantiate", self._fmu.instantiate, False, self._callbacks, True)
        self._t0 = t0
        # the hot calls go straight to the ctypes functions (bench/bench_master.py: FMI overhead)
        funcs = self._fmu._functions
        self._raw_set = funcs["fmi2SetReal"]
        self._raw_get = funcs["fmi2GetReal"]
        self._raw_step = funcs["fmi2DoStep"]

    def set_parameters(self, values: dict[str, Any]) -> None:
        for name, value in values.items():
            v = self.variables[name]
            kind = FMI2_FUNCTION_TYPE[v.type]
            setter = {"Real": self._fmu.setReal, "Integer": self._fmu.setInteger,
                      "Boolean": self._fmu.setBoolean, "String": self._fmu.setString}[kind]
            value = {"Real": float, "Integer": int, "Boolean": bool, "String": str}[kind](value)
            self._call(f"fmi2Set{kind}({name})", setter, [v.vr], [value])

    def enter_init(self) -> None:
        self._call("fmi2SetupExperiment", self._fmu.setupExperiment, None, self._t0)
        self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def exit_init(self) -> None:
        self._call("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)

    def _buffer(self, vrs: np.ndarray):
        key = id(vrs)
        buf = self._buffers.get(key)
        if buf is None or buf[0] is not vrs:
            n = len(vrs)
            cval = (c_double * n)()
            # (the numpy view of the ctypes array copies values in and out without a list)
            buf = (vrs, (c_uint * n)(*vrs.tolist()), cval, n, np.ctypeslib.as_array(cval))
            self._buffers[key] = buf
        return buf

    def _status_error(self, call: str, status: int, n_log: int, t=None):
        """The one status path of every FMI call: a status above warning is a SlaveError
        naming the call and the status; from error on the instance is gone."""
        self._dead = status >= 3
        label = _LABELS[status] if 0 <= status < len(_LABELS) else str(status)
        return SlaveError(self.name, call, self.t if t is None else t,
                          f"{call} failed with status {status} ({label}) [{self.path.name}]",
                          self.log[n_log:] or self.log[-5:])

    def set_real(self, vrs: np.ndarray, values: np.ndarray) -> None:
        _, cvr, cval, n, view = self._buffer(vrs)
        view[:] = values
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = self._raw_set(self._fmu.component, cvr, n, cval)
        self.wall_time += _time.perf_counter() - t0
        if status > 1:
            raise self._status_error("fmi2SetReal", status, n_log)

    def get_real(self, vrs: np.ndarray, out: np.ndarray) -> np.ndarray:
        _, cvr, cval, n, view = self._buffer(vrs)
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = self._raw_get(self._fmu.component, cvr, n, cval)
        self.wall_time += _time.perf_counter() - t0
        if status > 1:
            raise self._status_error("fmi2GetReal", status, n_log)
        out[:] = view
        return out

    def _port(self, vrs: np.ndarray, call: str, raw_name: str):
        """(values, transfer): the numpy view on the ctypes array of ``vrs`` and one bare
        fmi2SetReal/fmi2GetReal on it (no copy, no argument conversion but the instance)."""
        _, cvr, cval, n, view = self._buffer(np.array(vrs, dtype=np.uint32))
        log, perf = self.log, _time.perf_counter

        def transfer():
            n_log = len(log)
            t0 = perf()
            status = getattr(self, raw_name)(self._fmu.component, cvr, n, cval)
            self.wall_time += perf() - t0
            if status > 1:
                raise self._status_error(call, status, n_log)
        return view, transfer

    def input_port(self, vrs: np.ndarray):
        if type(self).set_real is not FmuSlave.set_real:   # (a subclass with its own I/O)
            return super().input_port(vrs)
        return self._port(vrs, "fmi2SetReal", "_raw_set")

    def output_port(self, vrs: np.ndarray):
        if type(self).get_real is not FmuSlave.get_real:
            return super().output_port(vrs)
        return self._port(vrs, "fmi2GetReal", "_raw_get")

    def _discrete_buffer(self, fn: str, vrs: list[int]):
        """(vrs, ctypes value references, ctypes values, n, get, set) of one list of value
        references of one fmi2 type, made once (the hot calls then allocate no ctypes array)."""
        key = (fn, id(vrs))
        buf = self._buffers.get(key)
        if buf is None or buf[0] is not vrs:
            from ctypes import c_char_p, c_int
            n = len(vrs)
            ctype = c_char_p if fn == "String" else c_int   # fmi2Integer, fmi2Boolean: int
            funcs = self._fmu._functions
            buf = (vrs, (c_uint * n)(*vrs), (ctype * n)(), n, funcs[f"fmi2Get{fn}"],
                   funcs[f"fmi2Set{fn}"])
            self._buffers[key] = buf
        return buf

    def set_discrete(self, kind: str, vrs: list[int], values: list) -> None:
        """fmi2SetInteger (Integer, Enumeration), fmi2SetBoolean or fmi2SetString."""
        fn = FMI2_FUNCTION_TYPE[kind]
        _, cvr, cval, n, _, raw_set = self._discrete_buffer(fn, vrs)
        if fn == "String":
            cval[:] = [v.encode("utf-8") for v in values]
        else:
            cval[:] = [int(v) for v in values]
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = raw_set(self._fmu.component, cvr, n, cval)
        self.wall_time += _time.perf_counter() - t0
        if status > 1:
            raise self._status_error(f"fmi2Set{fn}", status, n_log)

    def get_discrete(self, kind: str, vrs: list[int]) -> list:
        """fmi2GetInteger (Integer, Enumeration: int), fmi2GetBoolean (bool) or fmi2GetString
        (str)."""
        fn = FMI2_FUNCTION_TYPE[kind]
        _, cvr, cval, n, raw_get, _ = self._discrete_buffer(fn, vrs)
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = raw_get(self._fmu.component, cvr, n, cval)
        self.wall_time += _time.perf_counter() - t0
        if status > 1:
            raise self._status_error(f"fmi2Get{fn}", status, n_log)
        if fn == "String":   # (the FMU's strings, copied before its next call)
            return [b.decode("utf-8", "replace") if b is not None else "" for b in cval]
        if fn == "Boolean":
            return [b != 0 for b in cval]
        return cval[:]

    def do_step(self, t: float, dt: float) -> Status:
        """Advance; DISCARD if the FMU answered fmi2Discard (the step may be retried smaller)."""
        self.t = t
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = self._raw_step(self._fmu.component, t, dt, 1)
        self.wall_time += _time.perf_counter() - t0
        if status <= 2:  # ok, warning, discard
            return _STATUS[status]
        raise self._status_error("fmi2DoStep", status, n_log, t)

    def calculated_parameters(self) -> dict[str, float]:
        out = {}
        for name, kind in self._calculated_names():
            vr = [self.variables[name].vr]
            if kind == "Real":
                out[name] = float(self._call(f"fmi2GetReal({name})", self._fmu.getReal, vr)[0])
            else:
                out[name] = int(self._call(f"fmi2GetInteger({name})", self._fmu.getInteger,
                                           vr)[0])
        return out

    # -- interface-Jacobian contract (cosim.interface_jacobian) ---------------------------------
    @property
    def provides_step_jacobian(self) -> bool:
        """The FMU declares the step Jacobian (:func:`declares_step_jacobian`)."""
        known = self.__dict__.get("_step_jacobian")
        if known is None:
            known = self.__dict__["_step_jacobian"] = declares_step_jacobian(self.unzip_dir,
                                                                             self.md)
        return known

    def directional_derivative(self, unknown_vrs: np.ndarray, known_vrs: np.ndarray,
                               seed: np.ndarray, out: np.ndarray) -> np.ndarray:
        """fmi2GetDirectionalDerivative: out_i = Σ_j ∂y_i/∂u_j seed_j (buffers made once per
        pair of value-reference arrays, so the call allocates nothing)."""
        key = ("dd", id(unknown_vrs), id(known_vrs))
        buf = self._buffers.get(key)
        if buf is None or buf[0] is not unknown_vrs or buf[1] is not known_vrs:
            nu, nk = len(unknown_vrs), len(known_vrs)
            dz, dv = (c_double * nu)(), (c_double * nk)()
            buf = (unknown_vrs, known_vrs, (c_uint * nu)(*unknown_vrs.tolist()), nu,
                   (c_uint * nk)(*known_vrs.tolist()), nk, dv, dz,
                   np.ctypeslib.as_array(dv), np.ctypeslib.as_array(dz),
                   self._fmu._functions["fmi2GetDirectionalDerivative"])
            self._buffers[key] = buf
        _, _, cu, nu, ck, nk, dv, dz, dv_view, dz_view, raw = buf
        dv_view[:] = seed
        n_log = len(self.log)
        t0 = _time.perf_counter()
        status = raw(self._fmu.component, cu, nu, ck, nk, dv, dz)
        self.wall_time += _time.perf_counter() - t0
        if status > 1:
            raise self._status_error("fmi2GetDirectionalDerivative", status, n_log)
        out[:] = dz_view
        return out

    def get_state(self):
        return self._call("fmi2GetFMUstate", self._fmu.getFMUstate)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state) -> None:
        if self._dead:  # the instance is gone; its states went with it
            return
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state)

    def serialize_state(self, state) -> bytes:
        return bytes(self._call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state))

    def deserialize_state(self, data: bytes):
        return self._call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate, data)

    def terminate(self) -> None:
        if self._fmu is None:
            return
        if self._dead:
            # After fmi2Error/fmi2Fatal pythonfmu has already released the Python instance;
            # FMI 2.0 allows no further call after fmi2Fatal, and fmi2FreeInstance would free it
            # twice. The instance is abandoned (a small leak) instead.
            _KEEP_LOADED.append((self._fmu, self._callbacks, self._logger_ref))
            self._fmu = None
            return
        try:
            self._call("fmi2Terminate", self._fmu.terminate)
        finally:
            try:
                # fmi2FreeInstance only: unloading pythonfmu's shim (dlclose) runs its static
                # destructors inside a live interpreter and crashes the next FMU loaded.
                self._fmu.fmi2FreeInstance(self._fmu.component)
            except Exception:
                pass
            _KEEP_LOADED.append((self._fmu, self._callbacks, self._logger_ref))
            self._fmu = None


# FMUs declaring canBeInstantiatedOnlyOncePerProcess, by extracted folder (one loaded library
# per file): True once instantiated in this process, else a weak reference to the slave that
# will instantiate it (a slave opened only to read its variables releases it when it goes)
_ONCE: dict[str, Any] = {}


def claim_once_per_process(slave: "FmuSlave") -> bool:
    """True if ``slave`` may instantiate its once-per-process FMU in this process (it then
    holds the claim); False if another instance has it or had it."""
    import weakref
    key = str(slave.unzip_dir)
    held = _ONCE.get(key)
    if held is True or (held is not None and held() is not None and held() is not slave):
        return False
    _ONCE[key] = weakref.ref(slave)
    return True


def fmu_slave(name: str, path: str | Path) -> "FmuSlave":
    """The slave of an FMU file: :class:`FmuSlave` (FMI 2.0) or
    :class:`~cosim.slaves_fmi3.Fmu3Slave` (FMI 3.0), by the modelDescription's fmiVersion."""
    from xml.etree import ElementTree
    folder = _extracted(Path(path))
    try:
        version = ElementTree.parse(folder / "modelDescription.xml").getroot().get(
            "fmiVersion", "")
    except (OSError, ElementTree.ParseError):
        version = ""   # FmuSlave names the problem
    if version.startswith("3"):
        from .slaves_fmi3 import Fmu3Slave
        return Fmu3Slave(name, path)
    return FmuSlave(name, path)


# ------------------------------------------------------------------------------------------------
class CoreSlave(SlaveBase):
    """A project core run in-process through its wrapper's port table (no FMI).

    A thin shell over the same runner the FMU's adapter uses (:class:`fmus.runtime.CoreRuntime`):
    same variables, same initialization loop, same feedthrough, same state. For tests and for
    measuring the FMI overhead.
    """

    def __init__(self, name: str, wrapper: str):
        super().__init__(name)
        from fmus.runtime import CoreRuntime
        from fmus.slave_base import sibling_loader
        try:
            module = importlib.import_module(f"fmus.{wrapper}")
        except ModuleNotFoundError:
            raise FmuFileError(f"no in-process core '{wrapper}' (expected fmus/{wrapper}.py)") from None
        self.spec = module.SPEC
        self._rt = CoreRuntime(self.spec, module.make_core, sibling_loader("fmus"), Path("."))
        self.variables = {}
        vr = 0
        for p in self.spec.ports:
            self.variables[p.name] = VarInfo(p.name, vr, p.causality, "Real", p.unit, p.start,
                                             tuple(p.depends) if p.causality == "output" else None,
                                             p.description, _bound(p.min, -np.inf),
                                             _bound(p.max, np.inf))
            vr += 1
        for p in self.spec.parameters:
            self.variables[p.name] = VarInfo(p.name, vr, "parameter", p.kind, p.unit, p.default,
                                             None, p.description)
            vr += 1
        for p in getattr(self.spec, "calculated", ()):
            self.variables[p.name] = VarInfo(p.name, vr, "calculatedParameter", p.kind, p.unit,
                                             None, None, p.description)
            vr += 1
        self._names = list(self.variables)
        self._causality = [self.variables[n].causality for n in self._names]
        self.log: list[str] = []

    def _call(self, fn, *args):
        t0 = _time.perf_counter()
        try:
            return fn(*args)
        except CoreFailure as exc:
            err = exc.error
            raise SlaveError(self.name, exc.call, self.t if exc.t is None else exc.t,
                             f"{type(err).__name__}: {err}") from None
        finally:
            self.wall_time += _time.perf_counter() - t0

    def instantiate(self, t0: float) -> None:
        self.t = t0

    def set_parameters(self, values: dict[str, Any]) -> None:
        for k, v in values.items():
            self._call(self._rt.set_parameter, k, v)

    def enter_init(self) -> None:
        self._rt.setup(self.t)
        self._rt.enter_initialization()

    def exit_init(self) -> None:
        self._call(self._rt.exit_initialization)

    def set_real(self, vrs: np.ndarray, values: np.ndarray) -> None:
        names, rt = self._names, self._rt
        for vr, v in zip(vrs.tolist(), values.tolist()):
            rt.set_input(names[vr], v)

    def get_real(self, vrs: np.ndarray, out: np.ndarray) -> np.ndarray:
        names, causality, rt = self._names, self._causality, self._rt
        for j, vr in enumerate(vrs.tolist()):
            name = names[vr]
            out[j] = self._call(rt.output, name) if causality[vr] == "output" else \
                rt.values[name]
        return out

    def calculated_parameters(self) -> dict[str, float]:
        return {name: self._call(self._rt.calculated, name)
                for name, _ in self._calculated_names()}

    def do_step(self, t: float, dt: float) -> Status:
        self.t = t
        reason = self._call(self._rt.step, t, dt)
        if reason is None:
            return Status.OK
        self.log.append(f"[discard] {reason}")
        return Status.DISCARD

    # -- interface-Jacobian contract: the core's ``interface_jacobian(outputs, inputs)`` --------
    @property
    def provides_step_jacobian(self) -> bool:
        """The core gives the step Jacobian (fmus/runtime.py; known once the core is built:
        after initialization, before it False)."""
        if self._rt.core is None:
            return False
        return bool(self._call(lambda: self._rt.provides_interface_jacobian))

    def directional_derivative(self, unknown_vrs: np.ndarray, known_vrs: np.ndarray,
                               seed: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The core's step Jacobian (n_out × n_in, SI units) times ``seed``."""
        names = self._names
        jac = self._call(self._rt.interface_jacobian, [names[v] for v in unknown_vrs.tolist()],
                         [names[v] for v in known_vrs.tolist()])
        np.dot(np.asarray(jac, dtype=float), seed, out=out)
        return out

    def get_state(self):
        return self._rt.get_state()

    def set_state(self, state) -> None:
        self._rt.set_state(state)

    def free_state(self, state) -> None:
        pass

    def serialize_state(self, state) -> bytes:
        import pickle
        return pickle.dumps(state)

    def deserialize_state(self, data: bytes):
        import pickle
        return pickle.loads(data)

    def terminate(self) -> None:
        self._rt.terminate()
