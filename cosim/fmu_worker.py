"""Worker process hosting one FMU for :class:`cosim.remote_slave.RemoteFmuSlave`.

    python -m cosim.fmu_worker --fmu FILE --name NAME --shm FILE --cmd-fd N --reply-fd N
                                      [--parent-pid PID]

The worker loads the FMU with :class:`cosim.slaves.FmuSlave` (fmpy), so in and out of
process run the very same FMI calls, and answers one command at a time:

- commands arrive on the pipe ``--cmd-fd``: a fixed 28-byte header (``COMMAND``: opcode, an
  integer argument, payload length, time, step) and, for the few calls that need one, a payload
  (parameter values as JSON, value references as uint32, a serialised state);
- replies leave on ``--reply-fd``: a fixed 16-byte header (``REPLY``: status, an integer result,
  result length, log length), the result bytes and the FMU's new log lines;
- ``set_real`` is posted: it gets no reply when it succeeds (one round trip less per step); if it
  fails, its error is the reply to the next command, which is then not run;
- Real values never go through the pipe: ``set_real``/``get_real`` read and write them as float64
  in the shared memory file ``--shm`` (an mmap'd file, unlinked by the master once mapped).

The worker exits when the master says so, when the command pipe closes, or when the master
process dies (a watchdog thread, also while the FMU hangs). It never decides anything about the
simulation.
"""
from __future__ import annotations

import argparse
import faulthandler
import json
import mmap
import os
import struct
import sys

COMMAND = struct.Struct("<B3xIIdd")   # op, arg, payload bytes, t, dt
REPLY = struct.Struct("<B3xIII")      # status, value, result bytes, log bytes

# opcodes
(INSTANTIATE, SET_PARAMETERS, ENTER_INIT, EXIT_INIT, REGISTER, SET_REAL, GET_REAL, DO_STEP,
 GET_STATE, SET_STATE, FREE_STATE, SERIALIZE, DESERIALIZE, TERMINATE, EXIT, SET_DISCRETE,
 GET_DISCRETE, DIRECTIONAL_DERIVATIVE) = range(18)
OP_NAMES = ("instantiate", "set_parameters", "enter_init", "exit_init", "register", "set_real",
            "get_real", "do_step", "get_state", "set_state", "free_state", "serialize_state",
            "deserialize_state", "terminate", "exit", "set_discrete", "get_discrete",
            "directional_derivative")

# reply status
OK, FALSE, FAILED, READY = 0, 1, 2, 3


def read_exact(fd: int, n: int) -> bytes:
    """n bytes from fd; EOFError if the other end closed first."""
    chunks, left = [], n
    while left:
        chunk = os.read(fd, left)
        if not chunk:
            raise EOFError
        chunks.append(chunk)
        left -= len(chunk)
    return chunks[0] if len(chunks) == 1 else b"".join(chunks)


def write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _watch_parent(parent: int) -> None:
    """End this process if the master dies, even while the FMU is stuck in a call.

    A daemon thread compares the parent pid twice a second (it runs while the FMU hangs: ctypes
    releases the GIL during a native call, and Python code gives it up every few ms). The
    command pipe's end-of-file covers the idle case at once.
    """
    import threading
    import time

    def watch():
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(70)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


class _EchoedLog(list):
    """The FMU's log: sent to the master with each reply, and echoed on stderr as it comes, so
    that the master still sees the last lines when the FMU crashes within the call."""

    def append(self, line: str) -> None:
        super().append(line)
        try:
            sys.stderr.write(f"FMU: {line}\n")
            sys.stderr.flush()
        except (OSError, ValueError):
            pass


class Worker:
    """Dispatches the commands to one FmuSlave; Real values through the shared memory."""

    def __init__(self, fmu: str, name: str, shm: str, cmd_fd: int, reply_fd: int):
        import numpy as np
        from .slaves import fmu_slave
        self.cmd_fd, self.reply_fd = cmd_fd, reply_fd
        with open(shm, "r+b") as f:
            self._map = mmap.mmap(f.fileno(), 0)
        self.values = np.frombuffer(self._map, dtype=np.float64)
        self.slave = fmu_slave(name, fmu)
        self.slave.log = _EchoedLog()   # (before instantiate: the FMU's logger appends to it)
        self.slots: list = []          # (value references, their values in shared memory)
        self.states: dict[int, object] = {}
        self.pending: bytes | None = None   # the error of a posted set_real, not yet reported
        self._next_state = 1
        self._np = np

    # -- one command ---------------------------------------------------------------------------
    def dispatch(self, op: int, arg: int, payload: bytes, t: float, dt: float):
        """(status, value, result bytes) of one command; FmuSlave raises SlaveError on failure."""
        s = self.slave
        if op == SET_REAL:
            vrs, values = self.slots[arg]
            s.set_real(vrs, values)
        elif op == GET_REAL:
            vrs, values = self.slots[arg]
            s.get_real(vrs, values)
        elif op == DO_STEP:
            return (OK if s.do_step(t, dt) else FALSE), 0, b""
        elif op == REGISTER:   # arg: offset of this slot's values in the shared memory
            vrs = self._np.frombuffer(payload, dtype=self._np.uint32).copy()
            self.slots.append((vrs, self.values[arg:arg + len(vrs)]))
            return OK, len(self.slots) - 1, b""
        elif op == GET_STATE:
            key, self._next_state = self._next_state, self._next_state + 1
            self.states[key] = s.get_state()
            return OK, key, b""
        elif op == SET_STATE:
            s.set_state(self._state(arg))
        elif op == FREE_STATE:
            s.free_state(self.states.pop(arg))
        elif op == SERIALIZE:
            return OK, 0, s.serialize_state(self._state(arg))
        elif op == DESERIALIZE:
            key, self._next_state = self._next_state, self._next_state + 1
            self.states[key] = s.deserialize_state(payload)
            return OK, key, b""
        elif op == SET_DISCRETE:   # Integer, Enumeration, Boolean, String values (JSON)
            kind, vrs, values = json.loads(payload.decode("utf-8"))
            s.set_discrete(kind, vrs, values)
        elif op == GET_DISCRETE:
            kind, vrs = json.loads(payload.decode("utf-8"))
            return OK, 0, json.dumps(s.get_discrete(kind, vrs)).encode("utf-8")
        elif op == DIRECTIONAL_DERIVATIVE:   # arg: n unknowns; payload: vrs, vrs, seed (float64)
            np = self._np
            n_known = (len(payload) - 4 * arg) // 12
            unknown = np.frombuffer(payload, dtype=np.uint32, count=arg)
            known = np.frombuffer(payload, dtype=np.uint32, count=n_known, offset=4 * arg)
            seed = np.frombuffer(payload, dtype=np.float64, count=n_known,
                                 offset=4 * (arg + n_known))
            out = s.directional_derivative(unknown.copy(), known.copy(), seed, np.zeros(arg))
            return OK, 0, out.tobytes()
        elif op == INSTANTIATE:
            s.instantiate(t)
        elif op == SET_PARAMETERS:
            s.set_parameters(json.loads(payload.decode("utf-8")))
        elif op == ENTER_INIT:
            s.enter_init()
        elif op == EXIT_INIT:
            s.exit_init()
        elif op == TERMINATE:
            s.terminate()
        else:
            raise ValueError(f"unknown command {op}")
        return OK, 0, b""

    def _state(self, key: int):
        try:
            return self.states[key]
        except KeyError:
            raise ValueError(f"no FMU state {key} in this worker (freed already?)") from None

    # -- the loop ------------------------------------------------------------------------------
    def reply(self, status: int, value: int, result: bytes) -> None:
        log = b""
        if self.slave.log:   # the FMU's new messages travel with the reply, then are dropped here
            log = "\n".join(self.slave.log).encode("utf-8", "replace")
            self.slave.log.clear()
        write_all(self.reply_fd, REPLY.pack(status, value, len(result), len(log)) + result + log)

    def serve(self) -> None:
        from .errors import SlaveError
        self.reply(READY, os.getpid(), str(self.slave.unzip_dir).encode())
        while True:
            try:
                op, arg, n, t, dt = COMMAND.unpack(read_exact(self.cmd_fd, COMMAND.size))
                payload = read_exact(self.cmd_fd, n) if n else b""
            except EOFError:
                return   # the master closed the pipe (or died)
            if self.pending is not None:   # a posted set_real failed: that is this reply
                self.reply(FAILED, 0, self.pending)
                self.pending = None
                if op == EXIT:
                    return
                continue
            if op == EXIT:
                self.reply(OK, 0, b"")
                return
            try:
                status, value, result = self.dispatch(op, arg, payload, t, dt)
            except SlaveError as exc:
                status, value = FAILED, 0
                result = json.dumps({"call": exc.call, "time": exc.time,
                                     "detail": _detail(exc), "log": exc.log}).encode()
            except Exception as exc:   # a bug or a bad command: named, the worker lives on
                status, value = FAILED, 0
                result = json.dumps({"call": OP_NAMES[op] if op < len(OP_NAMES) else str(op),
                                     "time": self.slave.t,
                                     "detail": f"{type(exc).__name__}: {exc}", "log": []}).encode()
            if op == SET_REAL:   # posted: no reply unless it failed
                if status == FAILED:
                    self.pending = result
                continue
            self.reply(status, value, result)


def _detail(exc) -> str:
    """The detail part of a SlaveError's message (the master rebuilds the rest from its fields;
    the prefix is the one cosim.errors.SlaveError writes)."""
    text = str(exc).split("\nFMU log:", 1)[0]
    when = f" at t={exc.time:.9g} s" if exc.time is not None else ""
    prefix = f"component '{exc.slave}': {exc.call}{when} failed"
    if text.startswith(prefix):
        text = text[len(prefix):]
        text = text[2:] if text.startswith(": ") else text
    return text


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m cosim.fmu_worker",
                                description="Host one FMU for a pcosim master (internal).")
    p.add_argument("--fmu", required=True)
    p.add_argument("--name", required=True)
    p.add_argument("--shm", required=True)
    p.add_argument("--cmd-fd", type=int, required=True)
    p.add_argument("--reply-fd", type=int, required=True)
    p.add_argument("--parent-pid", type=int, default=None)
    args = p.parse_args(argv)
    _watch_parent(args.parent_pid if args.parent_pid is not None else os.getppid())
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # Ctrl-C is the master's to handle
    faulthandler.enable(all_threads=False)   # a crash leaves the stack of the call on stderr
    from .errors import PcosimError
    try:
        worker = Worker(args.fmu, args.name, args.shm, args.cmd_fd, args.reply_fd)
    except PcosimError as exc:   # the FMU file cannot be read: said once, then exit
        detail = json.dumps({"call": "load", "time": None, "detail": str(exc), "log": []})
        write_all(args.reply_fd, REPLY.pack(FAILED, 0, len(detail.encode()), 0) + detail.encode())
        return 1
    worker.serve()
    return 0


if __name__ == "__main__":
    sys.exit(main())
