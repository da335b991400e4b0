"""An FMU in its own process: :class:`RemoteFmuSlave`, a drop-in for :class:`FmuSlave`.

The master side of ``cosim.fmu_worker``. Same methods, same call order, same results
(the worker runs an ``FmuSlave`` on the same FMU file: the same FMI calls with the same values,
so the outputs are bit-identical), with the FMU's crash kept out of the master:

- one worker process per instance, started by ``instantiate`` and ended by ``terminate``;
- each call is one round trip on a pipe (fixed-size header, payload only for parameters, value
  references once, serialised states); Real values go through a shared memory file;
  ``set_real`` is posted (no reply; its command leaves with the next one, in the same write): a
  failure of fmi2SetReal is raised by the next call, as the same SlaveError (call
  ``fmi2SetReal``, its time) FmuSlave raises at once — so a step costs two round trips
  (do_step, get_real);
- a segmentation fault, abort or exit of the worker, or no answer within ``timeout`` seconds
  (the worker is then killed), raises :class:`WorkerDied`, a
  :class:`~cosim.errors.SlaveError` naming the component, the call, the simulation time
  and the signal, with the FMU's last log lines and the stack of the call that crashed;
- the worker is cleaned up in every case (terminate, error, garbage collection, master exit).

See docs/out_of_process.md.
"""
from __future__ import annotations

import json
import mmap
import os
import select
import signal
import subprocess
import sys
import tempfile
import time as _time
import weakref
from pathlib import Path
from typing import Any

import numpy as np

from . import fmu_worker as W
from .errors import SlaveError
from .slaves import SlaveBase, Status, fmu_slave

DEFAULT_TIMEOUT = 60.0      # s, any call (instantiation and initialization included)
START_TIMEOUT = 60.0        # s, for the worker to start and load the FMU


class WorkerDied(SlaveError):
    """The worker process of a component crashed or hung and was killed.

    ``signal`` is the name of the signal that ended it (``SIGSEGV``, ``SIGABRT``, ``SIGKILL``
    after a timeout, ...) or None if it exited with ``exit_code``.
    """

    def __init__(self, slave, call, time, detail, log, signal_name, exit_code):
        self.signal, self.exit_code = signal_name, exit_code
        super().__init__(slave, call, time, detail, log)


def _shm_folder() -> str | None:
    return "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None


def _cleanup(proc: subprocess.Popen | None, fds: list[int], files: list[str], folders: list[str]):
    """End the worker (killed if still running) and release its pipes, files and folders."""
    if proc is not None and proc.poll() is None:
        proc.kill()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL cannot be ignored
            pass
    for fd in fds:
        try:
            os.close(fd)
        except OSError:
            pass
    fds.clear()
    for f in files:
        try:
            os.unlink(f)
        except OSError:
            pass
    files.clear()
    import shutil
    for d in folders:
        shutil.rmtree(d, ignore_errors=True)
    folders.clear()


class RemoteFmuSlave(SlaveBase):
    """An FMI 2.0 co-simulation FMU hosted by a worker process (``cosim.fmu_worker``)."""

    def __init__(self, name: str, path: str | Path, timeout: float = DEFAULT_TIMEOUT,
                 start_timeout: float = START_TIMEOUT):
        super().__init__(name)
        # the model description is read here (no FMU code is loaded in the master)
        meta = fmu_slave(name, path)
        self.path = meta.path
        self.md = meta.md
        self.variables = meta.variables
        self.can_rollback = meta.can_rollback
        self.can_serialize = meta.can_serialize
        self.can_vary_step = meta.can_vary_step
        self.once_per_process = meta.once_per_process
        self.needs_execution_tool = meta.needs_execution_tool
        self.provides_step_jacobian = meta.provides_step_jacobian
        self.separate_process = True
        self.timeout = float(timeout)
        self.start_timeout = float(start_timeout)
        self.log: list[str] = []
        self._proc: subprocess.Popen | None = None
        self._fds: list[int] = []
        self._files: list[str] = []
        self._folders: list[str] = []
        self._stderr = None
        self._slots: dict[int, tuple] = {}
        self._dead = False
        self._posted: str | None = None   # a call sent without reply since the last reply
        self._finalizer = None
        # float64 values in shared memory: a region per distinct value-reference list
        self._capacity = max(4096, 8 * len(self.variables))
        self._used = 0
        self._regions: dict[bytes, tuple] = {}
        self._head = bytearray(W.COMMAND.size)
        self._queued = bytearray()   # posted set_real commands not yet written
        self._buf = bytearray(4096)

    # -- the worker ----------------------------------------------------------------------------
    def _start(self) -> None:
        try:
            self._spawn()
        except OSError as exc:   # no memory, no file descriptors, /dev/shm full, ...
            self._dead = True
            self._release()
            raise SlaveError(self.name, "start the worker", self.t,
                             f"cannot start the worker process: {exc} [{self.path.name}]") from None
        status, pid, result = self._receive("start the worker", self.start_timeout)
        if status == W.FAILED:
            self._dead = True
            self._release()
            self._fail_from(result)
        self._folders.append(result.decode())   # the worker's extracted FMU, removed at the end
        os.unlink(self._files[0])               # both sides have it mapped: no file left behind
        self._files.clear()

    def _spawn(self) -> None:
        self._dead, self._posted = False, None
        self._queued.clear()
        self._slots, self._regions, self._used = {}, {}, 0   # a new worker knows no slot
        fd, shm = tempfile.mkstemp(prefix=f"pcosim_{self.name}_", suffix=".shm", dir=_shm_folder())
        self._files.append(shm)
        if self._finalizer is None or not self._finalizer.alive:   # until the worker exists,
            # the file alone is cleaned up
            self._finalizer = weakref.finalize(self, _cleanup, None, self._fds, self._files,
                                               self._folders)
        os.ftruncate(fd, 8 * self._capacity)
        self._map = mmap.mmap(fd, 8 * self._capacity)
        os.close(fd)
        self._values = np.frombuffer(self._map, dtype=np.float64)
        cmd_r, cmd_w = os.pipe()
        rep_r, rep_w = os.pipe()
        self._stderr = tempfile.TemporaryFile(prefix="pcosim_worker_")
        argv = [sys.executable, "-m", "cosim.fmu_worker", "--fmu", str(self.path.resolve()),
                "--name", self.name, "--shm", shm, "--cmd-fd", str(cmd_r),
                "--reply-fd", str(rep_w), "--parent-pid", str(os.getpid())]
        try:
            self._proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=self._stderr,
                                          stderr=self._stderr, pass_fds=(cmd_r, rep_w),
                                          cwd=str(Path(__file__).resolve().parent.parent))
        finally:
            os.close(cmd_r)
            os.close(rep_w)
        self._cmd, self._rep = cmd_w, rep_r
        self._fds += [cmd_w, rep_r]
        self._poller = select.poll()
        self._poller.register(rep_r, select.POLLIN | select.POLLHUP | select.POLLERR)
        self._finalizer.detach()
        self._finalizer = weakref.finalize(self, _cleanup, self._proc, self._fds, self._files,
                                           self._folders)

    def _receive(self, call: str, timeout: float):
        """(status, value, result) of the next reply; WorkerDied if the worker dies or hangs."""
        status, value, n_result, n_log = W.REPLY.unpack(self._read(W.REPLY.size, call, timeout))
        result = bytes(self._read(n_result, call, timeout)) if n_result else b""
        if n_log:
            self.log.extend(bytes(self._read(n_log, call, timeout)).decode("utf-8", "replace")
                            .split("\n"))
            del self.log[:-200]
        return status, value, result

    def _read(self, n: int, call: str, timeout: float) -> memoryview:
        """n bytes of the reply pipe (a view of a reused buffer: the hot path allocates nothing
        but the view); WorkerDied on EOF (the worker ended) or past the deadline."""
        if n > len(self._buf):
            self._buf = bytearray(n)
        view = memoryview(self._buf)[:n]
        got = 0
        deadline = _time.monotonic() + timeout
        while got < n:
            wait = deadline - _time.monotonic()
            if wait <= 0 or not self._poller.poll(max(1, int(wait * 1000) + 1)):
                self._died(call, timeout_s=timeout)
            try:
                k = os.readv(self._rep, [view[got:]])
            except OSError:
                k = 0
            if k == 0:
                self._died(call)
            got += k
        return view

    def _died(self, call: str, timeout_s: float | None = None):
        """Raise WorkerDied for the worker's end (crash, exit, or killed after a timeout)."""
        self._dead = True
        proc = self._proc
        if timeout_s is not None and proc.poll() is None:
            proc.kill()
        try:
            rc = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:  # pragma: no cover
            rc = None
        if rc is not None and rc < 0:
            sig = signal.Signals(-rc).name
            what = signal.strsignal(-rc) or sig
        else:
            sig, what = None, None
        if timeout_s is not None:
            detail = (f"no answer within {timeout_s:g} s (infinite loop or deadlock in the FMU?); "
                      f"the worker process was killed ({sig or 'exit ' + str(rc)})")
        elif sig is not None:
            detail = f"the worker process hosting the FMU died: signal {sig} ({what})"
        else:
            detail = f"the worker process hosting the FMU exited with code {rc}"
        if self._posted is not None:
            detail += f" (during {call} or the {self._posted} before it)"
        tail = self._stderr_tail()
        self._release()
        raise WorkerDied(self.name, call, self.t, f"{detail} [{self.path.name}]",
                         self.log[-5:] + tail, sig if timeout_s is None else "SIGKILL",
                         rc) from None

    def _stderr_tail(self, lines: int = 6) -> list[str]:
        """What the worker wrote last on stderr: the FMU's last log lines (echoed there as they
        came, also those of the call that crashed) and the start of Python's fault report (the
        stack at the crash), else the last lines."""
        if self._stderr is None:
            return []
        try:
            size = self._stderr.seek(0, os.SEEK_END)
            self._stderr.seek(max(0, size - 8000))
            text = self._stderr.read().decode("utf-8", "replace")
        except (OSError, ValueError):
            return []
        all_lines = [ln for ln in text.splitlines() if ln.strip()]
        fmu = [ln[5:] for ln in all_lines if ln.startswith("FMU: ")]
        other = [ln for ln in all_lines if not ln.startswith("FMU: ")]
        new = [ln for ln in fmu[-5:] if ln not in self.log[-5:]]
        fault = next((i for i, ln in enumerate(other) if ln.startswith("Fatal Python error")), None)
        other = other[fault:fault + lines] if fault is not None else other[-lines:]
        return new + [f"(worker) {ln}" for ln in other]

    def _release(self) -> None:
        if self._finalizer is not None:
            self._finalizer()
        if self._stderr is not None:
            self._stderr.close()
            self._stderr = None

    def _fail_from(self, result: bytes):
        info = json.loads(result.decode("utf-8"))
        raise SlaveError(self.name, info["call"], info["time"], info["detail"],
                         info["log"]) from None

    def _send(self, op: int, call: str, arg: int = 0, payload: bytes = b"", t: float = 0.0,
              dt: float = 0.0) -> None:
        if self._dead:
            raise SlaveError(self.name, call, self.t,
                             f"the worker process of this FMU has already ended [{self.path.name}]")
        W.COMMAND.pack_into(self._head, 0, op, arg, len(payload), t, dt)
        if self._queued:   # posted set_real commands leave with this one, in one write
            self._queued += self._head
            data = self._queued + payload if payload else self._queued
        else:
            data = self._head + payload if payload else self._head
        try:
            W.write_all(self._cmd, data)
        except OSError:   # EPIPE: the worker has ended
            self._died(call)
        finally:
            self._queued.clear()

    def _request(self, op: int, call: str, arg: int = 0, payload: bytes = b"", t: float = 0.0,
                 dt: float = 0.0, timeout: float | None = None):
        """One round trip; returns (status, value, result). The caller's time is self.t."""
        t0 = _time.perf_counter()
        try:
            self._send(op, call, arg, payload, t, dt)
            status, value, result = self._receive(call, timeout or self.timeout)
            self._posted = None
        finally:
            self.wall_time += _time.perf_counter() - t0
        if status == W.FAILED:
            self._fail_from(result)
        return status, value, result

    # -- FMI (as FmuSlave) ---------------------------------------------------------------------
    def instantiate(self, t0: float) -> None:
        self.t = t0
        if self._proc is None:
            self._start()
        self._request(W.INSTANTIATE, "fmi2Instantiate", t=t0)

    def set_parameters(self, values: dict[str, Any]) -> None:
        for name in values:
            if name not in self.variables:
                raise SlaveError(self.name, "set parameters", self.t,
                                 f"no variable '{name}' [{self.path.name}]")
        self._request(W.SET_PARAMETERS, "set parameters",
                      payload=json.dumps(values, default=_plain).encode("utf-8"))

    def enter_init(self) -> None:
        self._request(W.ENTER_INIT, "fmi2EnterInitializationMode")

    def exit_init(self) -> None:
        self._request(W.EXIT_INIT, "fmi2ExitInitializationMode")

    def _slot(self, vrs: np.ndarray) -> tuple:
        """(vrs, slot index, its values in shared memory, its set_real command) of a
        value-reference array.

        Each distinct list of value references gets its own region of the shared memory, so a
        posted set_real is never overwritten by the next call before the worker has read it.
        """
        slot = self._slots.get(id(vrs))
        if slot is None or slot[0] is not vrs:
            key = np.asarray(vrs, dtype=np.uint32).tobytes()
            known = self._regions.get(key)
            if known is None:
                n = len(vrs)
                if self._used + n > self._capacity:
                    raise SlaveError(self.name, "register value references", self.t,
                                     f"more than the {self._capacity} values the shared memory "
                                     f"holds [{self.path.name}]")
                _, index, _ = self._request(W.REGISTER, "register value references",
                                            arg=self._used, payload=key)
                known = (index, self._values[self._used:self._used + n],
                         W.COMMAND.pack(W.SET_REAL, index, 0, 0.0, 0.0))
                self._used += n
                self._regions[key] = known
            slot = (vrs,) + known
            self._slots[id(vrs)] = slot
        return slot

    def set_real(self, vrs: np.ndarray, values: np.ndarray) -> None:
        """Posted: the worker answers only a failure, with the reply to the next call."""
        _, _, region, command = self._slot(vrs)
        if self._dead:
            raise SlaveError(self.name, "fmi2SetReal", self.t,
                             f"the worker process of this FMU has already ended [{self.path.name}]")
        region[:] = values
        # queued: sent with the next command in the same write (no wake-up of its own)
        self._queued += command
        self._posted = "fmi2SetReal"

    def get_real(self, vrs: np.ndarray, out: np.ndarray) -> np.ndarray:
        _, index, region, _ = self._slot(vrs)
        self._request(W.GET_REAL, "fmi2GetReal", index)
        out[:] = region
        return out

    def set_discrete(self, kind: str, vrs: list[int], values: list) -> None:
        """Integer, Enumeration, Boolean or String values: one round trip, JSON payload (small:
        discrete variables are few; Real values keep the shared memory)."""
        self._request(W.SET_DISCRETE, f"fmi2Set{kind}",
                      payload=json.dumps([kind, vrs, values]).encode("utf-8"))

    def get_discrete(self, kind: str, vrs: list[int]) -> list:
        result = self._request(W.GET_DISCRETE, f"fmi2Get{kind}",
                               payload=json.dumps([kind, vrs]).encode("utf-8"))[2]
        return json.loads(result.decode("utf-8"))

    def calculated_parameters(self) -> dict:
        """Real and integer calculated parameters (after initialization), as FmuSlave."""
        out = {}
        for name, v in self.variables.items():
            if v.causality != "calculatedParameter" or v.shape:
                continue
            if v.type == "Real":
                vrs = np.array([v.vr], dtype=np.uint32)
                out[name] = float(self.get_real(vrs, np.zeros(1))[0])
            elif v.type in ("Integer", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32",
                            "Int64", "UInt64"):
                out[name] = int(self.get_discrete(v.type, [int(v.vr)])[0])
        return out

    def do_step(self, t: float, dt: float) -> Status:
        """Advance; DISCARD if the FMU answered fmi2Discard (the step may be retried smaller)."""
        self.t = t
        status, _, _ = self._request(W.DO_STEP, "fmi2DoStep", t=t, dt=dt)
        return Status.OK if status == W.OK else Status.DISCARD

    def directional_derivative(self, unknown_vrs: np.ndarray, known_vrs: np.ndarray,
                               seed: np.ndarray, out: np.ndarray) -> np.ndarray:
        """fmi2GetDirectionalDerivative in the worker (value references and seed in the payload,
        the derivatives in the result)."""
        payload = (np.asarray(unknown_vrs, dtype=np.uint32).tobytes()
                   + np.asarray(known_vrs, dtype=np.uint32).tobytes()
                   + np.asarray(seed, dtype=np.float64).tobytes())
        result = self._request(W.DIRECTIONAL_DERIVATIVE, "fmi2GetDirectionalDerivative",
                               len(unknown_vrs), payload)[2]
        out[:] = np.frombuffer(result, dtype=np.float64)
        return out

    def get_state(self):
        return self._request(W.GET_STATE, "fmi2GetFMUstate")[1]

    def set_state(self, state) -> None:
        self._request(W.SET_STATE, "fmi2SetFMUstate", int(state))

    def free_state(self, state) -> None:
        if self._dead:   # the worker is gone; its states went with it
            return
        self._request(W.FREE_STATE, "fmi2FreeFMUstate", int(state))

    def serialize_state(self, state) -> bytes:
        return self._request(W.SERIALIZE, "fmi2SerializeFMUstate", int(state))[2]

    def deserialize_state(self, data: bytes):
        return self._request(W.DESERIALIZE, "fmi2DeSerializeFMUstate", payload=bytes(data))[1]

    def terminate(self) -> None:
        """fmi2Terminate in the worker, then the worker ends; cleaned up whatever happens."""
        if self._proc is None:
            return
        try:
            if not self._dead:
                try:
                    self._request(W.TERMINATE, "fmi2Terminate")
                finally:
                    if not self._dead:
                        try:
                            self._request(W.EXIT, "end of the worker", timeout=10.0)
                            self._proc.wait(timeout=10)
                        except (SlaveError, subprocess.TimeoutExpired):
                            pass
        finally:
            self._dead = True
            self._release()
            self._proc = None

    @property
    def pid(self) -> int | None:
        """Process id of the worker (None before instantiate / after terminate)."""
        return None if self._proc is None else self._proc.pid


def _plain(value):
    """numpy scalars (and paths) as JSON values for set_parameters."""
    if hasattr(value, "item"):
        return value.item()
    return str(value)
