"""Interface-Jacobian coupling: the linearly implicit communication step and the Newton update.

After a step [t, t+h] with held inputs u, the coupling outputs of a component are y(t+h) = Y(u);
its *step Jacobian* D = ∂Y/∂u (the state at t fixed; Sicklinger et al. 2014, "Interface
Jacobian-based Co-Simulation", IJNME 98(6), §3) comes from one of three sources, per component:

- the FMU, through fmi2GetDirectionalDerivative, when its modelDescription declares the step
  semantics (``providesDirectionalDerivative`` and the ``org.pcosim`` ``InterfaceJacobian``
  marker: :func:`cosim.slaves.declares_step_jacobian`);
- an in-process core's ``interface_jacobian(outputs, inputs)``;
- finite differences with rollback: the state at t restored, one extra step per loop input
  with that input perturbed by δ = fd_step·(|u| + max|y|), column = (Y(u + δe) − Y(u)) / δ.

Only the *loop* variables are differentiated: the continuous Real slots that a component of a
coupling cycle (a strongly connected set of components in the connection graph) produces and
another of the same cycle consumes. A slot may feed several inputs; its column is the sum.

Held input and end value of a slot are tied as in the fixed-point iteration of the step
controller: u = w·y(t+h) + (1 − w)·y(t), with w = 1 for zero-order hold (extrapolation 0:
the end value) and w = 1/2 otherwise (the trapezoid); w = 1 also for the inputs of the
components named in ``end_value`` (those that interpolate their inputs over the step
themselves, as the catenary across its sub-steps: their input is the value to reach). With
W = diag(w) the linear system below has I − W D. Linearised about the predictor pass
(inputs s_k as component k received them, outputs y_p), y ≈ y_p + D (u − s), and the coupling
equation becomes the linear system (the interface-Jacobian step of Sicklinger et al., with the
coupling matrix the identity on slots; a direct-feedthrough output enters through its refresh,
D = (I − E)⁻¹ S, :meth:`InterfaceJacobian.evaluate`):

    (I − w D) Δ = w (y_p + D (u_r − s)) + (1 − w) y(t) − u_r,        u* = u_r + Δ

with u_r the held vector the predictor ended with (for Jacobi u_r = s: the middle term
vanishes; for Gauss–Seidel each component saw the newer outputs of those before it). The
corrector repeats the step of the loop components from their saved state with u* (for linear
components this is the converged implicit coupling, to round-off; components outside the loop
keep their single step, so one that consumes a loop output saw the predictor's value).
(A corrector without the repeated step — the states of the predictor kept, the loop outputs
corrected to y_p + D (u* − s) — was measured and left out: on the split oscillator and on the
pantograph–catenary case it is as accurate as the explicit coupling, docs/master_comparison.md.)
With ``iteration.update = "newton"`` the redo is repeated, each time with the residual of the
last pass, until |w y + (1 − w) y(t) − u| ≤ atol + rtol |u| on every loop slot (the Jacobian of
the first pass is kept: a chord Newton iteration).

(I − W D)⁻¹ is formed when the Jacobian is refreshed (every ``refresh_every`` steps and when
the step size changed); a step then costs one matrix–vector product (no matrix is rebuilt).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ScenarioError, SlaveError
from .plan import ConnectionPlan
from .slaves import Status


@dataclass
class JacobianCounters:
    """summary.json ``jacobian``: what the interface-Jacobian coupling cost."""

    evaluations: int = 0          # Jacobians formed (refreshes)
    derivative_calls: int = 0     # fmi2GetDirectionalDerivative / interface_jacobian calls
    fd_steps: int = 0             # extra steps of the finite differences
    redo_steps: int = 0           # corrector steps (redo and Newton passes), per component
    newton_iterations: int = 0    # Newton updates beyond the first
    loop_variables: int = 0       # size of the linear coupling system
    sources: dict | None = None   # component -> "fmu" | "core" | "fd"

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def coupling_cycles(plan: ConnectionPlan) -> list[list[int]]:
    """The strongly connected sets of components (≥ 2 components, or one feeding itself) of
    the connection graph, each as sorted slave indices (transitive closure; systems are small)."""
    n = len(plan.names)
    reach = np.eye(n, dtype=bool)
    edge = np.zeros((n, n), dtype=bool)
    for k in range(n):
        for j in plan.in_src[k].tolist():
            edge[plan.keys[j][0], k] = True
    reach |= edge
    for m in range(n):   # Warshall
        reach |= np.outer(reach[:, m], reach[m, :])
    seen, cycles = set(), []
    for a in range(n):
        if a in seen:
            continue
        members = [b for b in range(n) if reach[a, b] and reach[b, a]]
        seen.update(members)
        if len(members) > 1 or edge[a, a]:
            cycles.append(members)
    return cycles


class InterfaceJacobian:
    """The loop of a system, its step Jacobian D and the linear coupling solve."""

    def __init__(self, coupling, plan: ConnectionPlan, settings, source: str = "<memory>"):
        self.c, self.plan = coupling, plan
        self.settings = settings.jacobian
        w_default = 1.0 if settings.extrapolation == 0 else 0.5
        self.newton = settings.iteration.enabled and settings.iteration.update == "newton"
        self.iteration = settings.iteration
        slaves, names = coupling.slaves, plan.names
        discrete = set(plan.discrete_idx.tolist())
        members = sorted(k for cyc in coupling_cycles(plan) for k in cyc)
        cycle_of = {k: i for i, cyc in enumerate(coupling_cycles(plan)) for k in cyc}
        loop = sorted({j for k in members for j in plan.in_src[k].tolist()
                       if j not in discrete and plan.keys[j][0] in cycle_of
                       and cycle_of[plan.keys[j][0]] == cycle_of[k]})
        if not loop:
            raise ScenarioError(f"{source}: the interface-Jacobian coupling "
                                "('algorithm.jacobian' / 'algorithm.iteration.update' = "
                                "\"newton\") needs a coupling loop of continuous variables; "
                                "this system has none")
        self.loop = np.array(loop, dtype=int)                 # slots of the loop vector
        pos = {j: p for p, j in enumerate(loop)}
        self.slaves = [k for k in members if any(plan.keys[j][0] == k for j in loop)
                       or any(j in pos for j in plan.in_src[k].tolist())]
        for k in self.slaves:
            if k in plan.slow:
                raise ScenarioError(f"{source}: component '{names[k]}' is multi-rate "
                                    "(step_multiple > 1); the interface-Jacobian coupling "
                                    "steps every loop component at every step")
        # per loop component: its rows (outputs) and columns (inputs) in the loop vector
        self.rows, self.cols, self.out_vrs, self.known_vrs, self.seeds = {}, {}, {}, {}, {}
        for k in self.slaves:
            outs = [j for j in loop if plan.keys[j][0] == k]
            ins = sorted({j for j in plan.in_src[k].tolist() if j in pos})
            self.rows[k] = np.array([pos[j] for j in outs], dtype=int)
            self.cols[k] = np.array([pos[j] for j in ins], dtype=int)
            self.out_vrs[k] = slaves[k].real_vrs([plan.keys[j][1] for j in outs])
            fed = [(v, j) for v, j in zip(plan.in_vars[k], plan.in_src[k].tolist()) if j in pos]
            self.known_vrs[k] = slaves[k].real_vrs([v for v, _ in fed])
            # seed of column j: 1 on every input fed by slot j (a slot's column is their sum)
            self.seeds[k] = [np.array([1.0 if jj == j else 0.0 for _, jj in fed])
                             for j in ins]
        n = len(loop)
        # the weight of the end value in each loop slot's held input: 1 (end value) for
        # extrapolation 0 and for the inputs of the components named in end_value (they
        # interpolate their inputs over the step themselves), else 1/2 (the trapezoid)
        end_value = set(self.settings.end_value)
        unknown = end_value - set(names)
        if unknown:
            raise ScenarioError(f"{source}: 'algorithm.jacobian.end_value' names unknown "
                                f"component(s) {', '.join(sorted(unknown))}")
        self.w = np.full(n, w_default)
        for k in self.slaves:
            if names[k] in end_value:
                for j in plan.in_src[k].tolist():
                    if j in pos:
                        self.w[pos[j]] = 1.0
        for j in loop:
            consumers = {names[k] for k in self.slaves if j in plan.in_src[k].tolist()}
            if len(consumers & end_value) not in (0, len(consumers)):
                raise ScenarioError(f"{source}: 'algorithm.jacobian.end_value': slot "
                                    f"'{plan.producer(j)}' feeds {', '.join(sorted(consumers))}"
                                    ", some of them named and some not (one held value per "
                                    "output)")
        self.one_minus_w = 1.0 - self.w
        self.all_end = bool(np.all(self.w == 1.0))
        # each component's block of D (rows × cols) and the loop slots of its rows and columns
        self.blocks = {k: np.zeros((len(self.rows[k]), len(self.cols[k]))) for k in self.slaves}
        self.row_slots = {k: self.loop[self.rows[k]] for k in self.slaves}
        self.col_slots = {k: self.loop[self.cols[k]] for k in self.slaves}
        self.dbuf = {k: (np.zeros(len(self.cols[k])), np.zeros(len(self.cols[k])),
                         np.zeros(len(self.rows[k]))) for k in self.slaves}
        self.eblocks = {k: np.zeros_like(b) for k, b in self.blocks.items()}
        self.feed = frozenset(plan.feed_slaves) if coupling.feedthrough else frozenset()
        self.y0buf = np.zeros(n)
        self.z = np.zeros(n)
        self.z2 = np.zeros(n)
        self.S = np.zeros((n, n))      # step Jacobian, feedthrough inputs held at y(t+h)
        self.E = np.zeros((n, n))      # instantaneous feedthrough Jacobian
        self.Finv = np.eye(n)          # (I − E)⁻¹
        self.has_E = False
        self.D = np.zeros((n, n))      # (I − E)⁻¹ S: the end values' Jacobian
        self.Minv = np.eye(n)
        self.seen = [np.zeros(plan.size) for _ in slaves]     # inputs each slave got (slots)
        self.work = np.zeros(plan.size)
        self.r = np.zeros(n)
        self.delta = np.zeros(n)
        self.u_star = np.zeros(n)
        self.y_p = np.zeros(n)
        self.scale = np.zeros(n)                              # running max |y| of the loop
        self.buf = {k: np.zeros(len(self.rows[k])) for k in self.slaves}
        self.counters = JacobianCounters(loop_variables=n)
        self.sources: dict[int, str] | None = None
        self.dt_D = None                                      # step size D belongs to
        self.since = 0                                        # steps since the last refresh
        self._check_rollback(source)

    # -- sources ---------------------------------------------------------------------------------
    def _check_rollback(self, source: str) -> None:
        """A loop component that cannot roll back is named before the run (the corrector and
        finite differences restore it)."""
        for k in self.slaves:
            s = self.c.slaves[k]
            if s.can_rollback:
                continue
            raise ScenarioError(
                f"{source}: component '{s.name}' of the coupling loop cannot roll back "
                "(canGetAndSetFMUstate = false), but the interface-Jacobian coupling restores "
                "the loop components to repeat their step (and for finite differences): turn "
                "the coupling off for this system")

    def _resolve(self) -> None:
        """The source of each loop component, once the slaves are initialized."""
        from .slaves import CoreSlave
        self.sources = {}
        for k in self.slaves:
            s = self.c.slaves[k]
            provides = bool(getattr(s, "provides_step_jacobian", False))
            if self.settings.source == "fmu" and not provides:
                raise ScenarioError(
                    f"'algorithm.jacobian.source' = \"fmu\": component '{s.name}' provides no "
                    "step Jacobian (an FMU needs providesDirectionalDerivative=\"true\" and the "
                    "org.pcosim InterfaceJacobian marker; an in-process core the method "
                    "interface_jacobian); use source = \"auto\" or \"fd\"")
            if self.settings.source != "fd" and provides:
                self.sources[k] = "core" if isinstance(s, CoreSlave) else "fmu"
            else:
                if not s.can_rollback:
                    raise ScenarioError(f"component '{s.name}' needs finite differences (no "
                                        "step Jacobian) but cannot roll back")
                self.sources[k] = "fd"
        self.counters.sources = {self.plan.names[k]: v for k, v in self.sources.items()}

    # -- what the controller asks --------------------------------------------------------------
    def refresh_due(self, dt: float) -> bool:
        return (self.dt_D is None or self.since >= self.settings.refresh_every
                or abs(dt - self.dt_D) > 1e-12 * dt)

    def save(self):
        slaves = self.c.slaves
        return [(k, slaves[k].get_state()) for k in self.slaves]

    def restore(self, saved) -> None:
        for k, st in saved:
            self.c.slaves[k].set_state(st)

    def free(self, saved) -> None:
        for k, st in saved:
            self.c.slaves[k].free_state(st)

    def evaluate(self, t: float, dt: float, saved) -> None:
        """D at the predictor (``c.y``: its outputs, feedthrough refreshed; ``seen``: the inputs
        each got) from each component's source (FD leaves a component in a perturbed state:
        the corrector restores it) and (I − w D)⁻¹ is formed.

        A direct-feedthrough output is refreshed with the end values y(t+h) of the others
        after the step (:meth:`cosim.coupling.Coupling.refresh_feedthrough`), so the end values
        obey y = y_p + S (u − s) + E (y − y_p): S the step Jacobian with the refreshed inputs
        held at y(t+h), E the instantaneous feedthrough Jacobian at the end state. Hence
        D = (I − E)⁻¹ S (E = 0 without feedthrough in the loop; for a contract Jacobian, whose
        feedthrough outputs used the held inputs, S = D_fmu − E)."""
        if self.sources is None:
            self._resolve()
        ctr, n = self.counters, len(self.loop)
        states0 = dict(saved or ())
        self.E[:] = 0.0
        self.S[:] = 0.0
        for k in self.slaves:
            if not len(self.rows[k]) or not len(self.cols[k]):
                continue
            if self.sources[k] == "fd":
                self._feedthrough_block(k)
                self._fd_block(k, t, dt, states0[k])
            else:
                self._derivative_block(k)
                self._feedthrough_block(k)
                self.blocks[k] -= self.eblocks[k]
            ix = np.ix_(self.rows[k], self.cols[k])
            self.S[ix] = self.blocks[k]
            self.E[ix] = self.eblocks[k]
        eye = np.eye(n)
        self.has_E = bool(self.E.any())
        np.copyto(self.Finv, np.linalg.inv(eye - self.E) if self.has_E else eye)
        np.dot(self.Finv, self.S, out=self.D)
        np.copyto(self.Minv, np.linalg.inv(eye - self.w[:, None] * self.D))
        ctr.evaluations += 1
        self.dt_D, self.since = dt, 0

    def _perturbation(self, p: int, u: float) -> float:
        return self.settings.fd_step * (abs(u) + self.scale[p]) or self.settings.fd_step

    def _derivative_block(self, k: int) -> None:
        """The step Jacobian of component k from the FMU (or core), one column per slot."""
        s, col = self.c.slaves[k], self.buf[k]
        for q, seed in enumerate(self.seeds[k]):
            s.directional_derivative(self.out_vrs[k], self.known_vrs[k], seed, col)
            self.blocks[k][:, q] = col
            self.counters.derivative_calls += 1

    def _feedthrough_block(self, k: int) -> None:
        """E_k: the instantaneous derivative of k's feedthrough outputs at its end state (inputs
        perturbed around y(t+h) and read back; no step, nothing to restore)."""
        c, e = self.c, self.eblocks[k]
        e[:] = 0.0
        if k not in self.feed:
            return
        s, col = c.slaves[k], self.buf[k]
        y_k = c.y[self.row_slots[k]]
        for q, p in enumerate(self.cols[k].tolist()):
            j = self.loop[p]
            h = self._perturbation(p, c.y[j])
            self.work[:] = c.y
            self.work[j] += h
            c.set_inputs(k, self.work)
            s.get_real(self.out_vrs[k], col)
            e[:, q] = (col - y_k) / h
        c.set_inputs(k, c.y)

    def _fd_block(self, k: int, t: float, dt: float, state0) -> None:
        """S_k by finite differences: from the saved state at t, one step per loop input with
        that input perturbed; a feedthrough output read with the inputs at y(t+h)."""
        c, s, col = self.c, self.c.slaves[k], self.buf[k]
        y_k = c.y[self.row_slots[k]]
        feed = k in self.feed
        for q, p in enumerate(self.cols[k].tolist()):
            j = self.loop[p]
            u_j = self.seen[k][j]
            h = self._perturbation(p, u_j)
            s.set_state(state0)
            self.work[:] = self.seen[k]
            self.work[j] = u_j + h
            c.set_inputs(k, self.work)
            if s.do_step(t, dt) is Status.DISCARD:
                raise SlaveError(s.name, "fmi2DoStep", t, "discarded a finite-difference "
                                 f"step of the interface Jacobian (input slot "
                                 f"'{self.plan.producer(j)}' perturbed by {h:.3g})")
            self.counters.fd_steps += 1
            if feed:
                c.set_inputs(k, c.y)
            s.get_real(self.out_vrs[k], col)
            self.blocks[k][:, q] = (col - y_k) / h

    def _offset(self, k: int, u_loop: np.ndarray | None) -> np.ndarray | None:
        """S_k (u − s_k) for component k (u: ``c.u``, or the loop vector ``u_loop``); None if
        it is zero (Jacobi predictor, or a pass with u* given to every component)."""
        rows, cols = self.rows[k], self.cols[k]
        if not len(rows) or not len(cols):
            return None
        d, s_k, out = self.dbuf[k]
        if u_loop is None:
            self.c.u.take(self.col_slots[k], out=d)
        else:
            u_loop.take(cols, out=d)
        self.seen[k].take(self.col_slots[k], out=s_k)
        d -= s_k
        if not d.any():
            return None
        return np.dot(self.blocks[k], d, out=out)

    def _offsets(self, u_loop) -> np.ndarray | None:
        """(I − E)⁻¹ Σ_k S_k (u − s_k) on the loop rows, or None if every term is zero."""
        z, found = self.z, False
        z[:] = 0.0
        for k in self.slaves:
            off = self._offset(k, u_loop)
            if off is not None:
                z[self.rows[k]] += off
                found = True
        if not found:
            return None
        if self.has_E:
            np.dot(self.Finv, z, out=self.z2)
            return self.z2
        return z

    def residual(self, y0: np.ndarray) -> np.ndarray:
        """r = w (y + D (u_r − s)) + (1 − w) y(t) − u_r on the loop (u_r: ``c.u``, s: ``seen``;
        y: ``c.y``, the outputs of the last pass)."""
        c, loop, r = self.c, self.loop, self.r
        c.y.take(loop, out=self.y_p)
        np.abs(self.y_p, out=self.y0buf)
        np.maximum(self.scale, self.y0buf, out=self.scale)
        z = self._offsets(None)   # Gauss–Seidel: each linearised where it was (Jacobi: None)
        if z is not None:
            self.y_p += z
        np.multiply(self.y_p, self.w, out=r)
        if not self.all_end:
            y0.take(loop, out=self.y0buf)
            self.y0buf *= self.one_minus_w
            r += self.y0buf
        c.u.take(loop, out=self.y0buf)
        r -= self.y0buf
        return r

    def apply(self) -> np.ndarray:
        """u* = u_r + (I − w D)⁻¹ r (r: the last :meth:`residual`); returns u* (loop slots)."""
        np.dot(self.Minv, self.r, out=self.delta)
        self.c.u.take(self.loop, out=self.u_star)
        self.u_star += self.delta
        return self.u_star

    def redo(self, t: float, dt: float, saved, sequence) -> int | None:
        """Corrector: the loop components from their saved state with u* on the loop slots;
        the discarding slave, or None."""
        c, loop = self.c, self.loop
        self.restore(saved)
        c.u[loop] = self.u_star
        for k in sequence:
            if k not in self.rows:
                continue
            self.seen[k][loop] = self.u_star
            c.set_inputs(k, self.seen[k])
            if c.step(k, t, dt) is Status.DISCARD:
                return k
            self.counters.redo_steps += 1
        for k in sequence:
            if k in self.rows:
                c.read_outputs(k)
        return None

    def converged(self) -> bool:
        """Newton: the residual of the last pass within the iteration's tolerances."""
        it = self.iteration
        return bool(np.all(np.abs(self.r) <= it.atol + it.rtol * np.abs(self.c.u[self.loop])))
