"""The lifecycle of a core, without FMI: the one runner behind every way a core is run.

Both the pythonfmu adapter of an FMU (:mod:`fmus.slave_base`) and the engine's in-process slave
(:class:`cosim.slaves.CoreSlave`) are thin shells over :class:`CoreRuntime`; they only translate
calls and errors. The runtime holds:

- the variable values (inputs at their start values, outputs, parameters at their defaults);
- the mode: ``instantiated`` → ``initialization`` → ``step`` → ``terminated``;
- the core, built from the parameters when first needed (parameters may still change in
  initialization mode, FMI 2.0 ``variability = fixed``: a change rebuilds it);
- the dirty flag: new inputs make the outputs stale. In initialization mode a read of a stale
  output calls ``core.initialize(t0, inputs)`` (so a master can iterate the initialization loop);
  in step mode a read calls ``core.outputs_for(inputs)`` if an output has direct feedthrough;
- ``step``: ``core.step(t, dt, inputs)``; a ``StepFailed`` of the core is a *discard* (the step
  may be retried smaller), any other exception a :class:`CoreFailure`;
- the complete state (values, core state, mode, dirty flag, start time), restorable any number
  of times.

The call order of a core (models/README.md): ``make_core(load, params, resources)`` →
``initialize(t0, inputs)``* → (``step(t, dt, inputs)`` | ``outputs_for(inputs)``)* with
``get_state``/``set_state`` at any point after initialization.
"""
from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Callable


class CoreFailure(Exception):
    """A call of the core failed: ``call`` (what the runtime was doing), ``t`` (simulation time
    or None), ``error`` (the core's exception)."""

    def __init__(self, call: str, t: float | None, error: BaseException):
        self.call, self.t, self.error = call, t, error
        super().__init__(f"{call} failed: {type(error).__name__}: {error}")


def is_step_failed(exc: BaseException) -> bool:
    """By name: the models package may have been re-imported (one copy per FMU build)."""
    return any(c.__name__ == "StepFailed" for c in type(exc).__mro__)


class CoreRuntime:
    """One core through its lifecycle; ``spec`` is the wrapper's FmuSpec."""

    def __init__(self, spec, make_core: Callable, load: Callable[[str], Any],
                 resources: Path | None = None):
        self.spec = spec
        self._make_core = make_core
        self._load = load
        self.resources = resources or Path(".")
        self.inputs = tuple(p.name for p in spec.inputs)
        self.outputs = tuple(p.name for p in spec.outputs)
        self.parameters = tuple(p.name for p in spec.parameters)
        self.feedthrough = any(p.depends for p in spec.outputs)
        self.values: dict[str, Any] = {p.name: float(p.start) for p in spec.inputs}
        self.values.update({n: 0.0 for n in self.outputs})
        self.values.update({p.name: p.default for p in spec.parameters})
        self.core = None
        self.mode = "instantiated"
        self.dirty = True
        self.t0 = 0.0

    # -- variables -----------------------------------------------------------------------------
    def set_input(self, name: str, value: float) -> None:
        self.values[name] = value
        self.dirty = True

    def set_parameter(self, name: str, value: Any) -> None:
        if self.mode not in ("instantiated", "initialization"):
            raise CoreFailure(f"set parameter {name}", None, RuntimeError(
                f"{self.spec.name}: parameter {name} can only be set before initialization "
                "mode ends"))
        self.values[name] = value
        self.core = None  # (re)built with the new value when first needed
        self.dirty = True

    def output(self, name: str) -> float:
        """An output, brought up to date with the inputs set since the last computation."""
        if self.dirty:
            if self.mode == "initialization":
                self._initialize_core()
            elif self.mode == "step" and self.feedthrough:
                self._store(self._call("outputs_for", None, self.core.outputs_for,
                                       self._inputs()))
                self.dirty = False
        return self.values[name]

    def calculated(self, name: str):
        """A calculated parameter of the core (built from the parameters if not yet)."""
        if self.core is None:
            self.build()
        values = self._call("calculated parameters", None, self.core.calculated_parameters)
        return values[name]

    def _inputs(self) -> dict[str, float]:
        values = self.values
        return {n: values[n] for n in self.inputs}

    def _store(self, outputs: dict) -> None:
        values = self.values
        for n in self.outputs:
            values[n] = float(outputs[n])

    def _call(self, call: str, t, fn, *args):
        try:
            return fn(*args)
        except Exception as exc:
            raise CoreFailure(call, t, exc) from None

    # -- lifecycle -----------------------------------------------------------------------------
    def setup(self, start_time: float) -> None:
        self.t0 = float(start_time)

    def enter_initialization(self) -> None:
        self.mode = "initialization"
        self.dirty = True

    def build(self) -> None:
        """The core from the current parameter values (done when first needed)."""
        params = {n: self.values[n] for n in self.parameters}
        self.core = self._call("initialization (building the model from its parameters)", None,
                               self._make_core, self._load, params, self.resources)

    def _initialize_core(self) -> None:
        if self.core is None:
            self.build()
        self._store(self._call("initialization (core.initialize)", self.t0,
                               self.core.initialize, self.t0, self._inputs()))
        self.dirty = False

    def exit_initialization(self) -> None:
        if self.dirty:
            self._initialize_core()
        self.mode = "step"

    def step(self, t: float, dt: float) -> str | None:
        """Advance the core over [t, t+dt]; the reason if it discarded the step, else None."""
        try:
            outputs = self.core.step(t, dt, self._inputs())
        except Exception as exc:
            if is_step_failed(exc):
                return str(exc)
            raise CoreFailure(f"doStep(dt={dt:.6g} s)", t, exc) from None
        self._store(outputs)
        self.dirty = False
        return None

    def terminate(self) -> None:
        self.mode = "terminated"

    # -- step Jacobian -------------------------------------------------------------------------
    @property
    def provides_interface_jacobian(self) -> bool:
        """The core gives the step Jacobian (``interface_jacobian``, fmus/README.md "Step
        Jacobian"); a core may opt out with ``provides_interface_jacobian = False`` (the
        catenary's co-rotational formulation). Builds the core if not yet built."""
        if self.core is None:
            self.build()
        return (callable(getattr(self.core, "interface_jacobian", None))
                and bool(getattr(self.core, "provides_interface_jacobian", True)))

    def interface_jacobian(self, outputs, inputs):
        """d outputs(t+dt) / d inputs over the last step (n_out x n_in ndarray, SI units) from
        the core; a CoreFailure naming the reason if not available."""
        if self.mode not in ("step", "terminated"):
            raise CoreFailure("interface_jacobian", None, RuntimeError(
                f"{self.spec.name}: the step Jacobian is available once initialization is done "
                f"(mode {self.mode})"))
        fn = getattr(self.core, "interface_jacobian", None)
        if fn is None:
            raise CoreFailure("interface_jacobian", None, RuntimeError(
                f"{self.spec.name}: the core provides no step Jacobian"))
        return self._call("interface_jacobian", None, fn, list(outputs), list(inputs))

    # -- state ---------------------------------------------------------------------------------
    def get_state(self) -> dict:
        core_state = self.core.get_state() if self.core is not None else None
        return {"values": dict(self.values), "core": core_state, "mode": self.mode,
                "dirty": self.dirty, "t0": self.t0}

    def set_state(self, state: dict) -> None:
        state = copy.deepcopy(state)  # the master may restore the same state many times
        self.values = state["values"]
        self.mode = state["mode"]
        self.dirty = state["dirty"]
        self.t0 = state["t0"]
        if state["core"] is not None:
            self.core.set_state(state["core"])
