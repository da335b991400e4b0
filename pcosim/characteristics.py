"""Characteristics measured through the FMU interface, as a test rig would measure them.

- :func:`static_characteristic`: the EN 50206-1 style static test of a pantograph FMU. A rig
  "wire" (a stiff spring, contact only in compression) is moved slowly down to the lowest working
  height, up to the highest and back down; the force it carries against the head height above
  the frame gives the raising and lowering branches (their difference is the friction
  hysteresis). Optionally with a constant EM force on the strip, to see how the mechanism turns
  it into contact force over the working height.
- :func:`em_characteristic`: the EM force of an EM FMU against the lateral contact position.

Only FMI calls (through the slave interface): any pantograph / EM FMU with the port names of
the contract can be measured.

Both are cached (they take seconds; the report of every run draws them): a result is stored
under a key made of the FMU file's SHA-256, the component's parameters, the measurement's
options and this module's source, so any difference recomputes it. The cache folder is
``$PCOSIM_CACHE_DIR`` if set (empty: no cache), else ``$XDG_CACHE_HOME/pcosim/characteristics``
or ``~/.cache/pcosim/characteristics``. In-process components (``core = ...``) are not cached.
An unreadable or damaged cache file is recomputed and rewritten.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from cosim.execution import open_slave

CACHE_FORMAT = 1


def cache_dir() -> Path | None:
    """The folder of the cached characteristics (None: caching off)."""
    env = os.environ.get("PCOSIM_CACHE_DIR")
    if env is not None:
        return Path(env) if env else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pcosim" / "characteristics"


def _file_sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def cache_key(kind: str, comp, options: dict) -> str | None:
    """The content key of one measurement, or None if it is not cached (in-process core, no
    FMU file)."""
    if getattr(comp, "core", None) is not None or getattr(comp, "fmu", None) is None:
        return None
    path = Path(comp.fmu)
    if not path.is_file():
        return None
    ident = {"format": CACHE_FORMAT, "kind": kind, "fmu_sha256": _file_sha256(path),
             "parameters": comp.parameters, "options": options,
             "code": hashlib.sha256(Path(__file__).read_bytes()).hexdigest()}
    text = json.dumps(ident, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


def _cached(kind: str, comp, options: dict, compute) -> dict:
    """``compute()``'s result from the cache if its key is there, else computed and stored."""
    key, folder = cache_key(kind, comp, options), cache_dir()
    if folder is None:
        return compute()
    if key is None:   # an in-process core, or an FMU the measurement itself builds first
        result = compute()
        key = cache_key(kind, comp, options)
        if key is None:
            return result
        path = folder / f"{kind}_{key[:40]}.npz"
    else:
        path = folder / f"{kind}_{key[:40]}.npz"
        try:
            with np.load(path, allow_pickle=False) as z:
                if str(z["__key__"]) == key:
                    return {k: (float(z[k]) if z[k].ndim == 0 else z[k].copy())
                            for k in z.files if k != "__key__"}
        except (OSError, ValueError, KeyError, EOFError):
            pass   # not cached yet, or damaged: computed again below
        result = compute()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, __key__=np.array(key), **{k: np.asarray(v) for k, v in result.items()})
        tmp.replace(path)
    except OSError:
        pass   # a read-only cache folder costs the time, not the result
    return result


def _started(comp, inputs: dict[str, float]):
    s = open_slave(comp)
    s.instantiate(0.0)
    s.set_parameters(comp.parameters)
    s.enter_init()
    names = [n for n in inputs if n in s.variables]
    if names:
        s.set_real(s.real_vrs(names), np.array([inputs[n] for n in names]))
    s.exit_init()
    return s


def static_characteristic(comp, h_range=(1.0, 2.2), z_base: float = 3.9,
                          speed: float = 0.1, dt: float = 1e-3, k_rig: float = 5.0e3,
                          c_rig: float = 200.0, em_force: tuple[float, float] = (0.0, 0.0),
                          cache: bool = True) -> dict[str, np.ndarray]:
    """Raising and lowering branches: ``h_up``, ``F_up``, ``h_down``, ``F_down`` [m, N]
    (cached, see the module docstring, unless ``cache`` is false).

    The head starts at its default working height (where the drive is calibrated), the rig moves
    at ``speed`` [m/s] (quasi-static: the frame's inertia force m a is zero at constant speed).
    The rig is a spring ``k_rig`` [N/m] and damper ``c_rig`` [N s/m] (a rigid rig coupled with a
    one-step lag would chatter against the sticking joint). ``em_force`` = (F_em_x, F_em_z) [N]
    held on the strip during the test. Measured with 5 kN/m, 200 N s/m at 0.05 vs 0.1 m/s, the
    branch means differ by < 0.5 N; the ripple (head mode) is about ±3 N at 0.1 m/s.
    """
    options = {"h_range": list(map(float, h_range)), "z_base": z_base, "speed": speed,
               "dt": dt, "k_rig": k_rig, "c_rig": c_rig, "em_force": list(map(float, em_force))}
    run = lambda: _static_characteristic(comp, h_range, z_base, speed, dt, k_rig, c_rig,  # noqa: E731
                                         em_force)
    return _cached("static", comp, options, run) if cache else run()


def _static_characteristic(comp, h_range, z_base, speed, dt, k_rig, c_rig, em_force):
    s = _started(comp, {"z_base": z_base, "z_head_eq": 0.0, "F_em_x": em_force[0],
                        "F_em_z": em_force[1]})
    try:
        out = s.real_vrs(["z_head", "F_static", "v_head"])
        y = s.get_real(out, np.zeros(3))
        z0, f_static = float(y[0]), float(y[1])
        h0 = z0 - z_base
        z_rig = z0 - f_static / k_rig            # the rig spring carries the static force
        inputs = [n for n in ("F_contact", "z_base", "F_em_x", "F_em_z") if n in s.variables]
        vin = s.real_vrs(inputs)
        u = np.array([f_static, z_base, em_force[0], em_force[1]][:len(inputs)])
        legs = [(h0, h_range[0], None), (h_range[0], h_range[1], "up"),
                (h_range[1], h_range[0], "down")]
        branches = {"up": ([], []), "down": ([], [])}
        t, buf = 0.0, np.zeros(3)
        for h_from, h_to, name in legs:
            n = max(1, int(round(abs(h_to - h_from) / (speed * dt))))
            dz = (h_to - h_from) / n
            for _ in range(n):
                z_rig += dz
                z_head, _, v_head = s.get_real(out, buf)
                u[0] = max(0.0, k_rig * (z_head - z_rig) + c_rig * (v_head - dz / dt))
                s.set_real(vin, u)
                s.do_step(t, dt)
                t += dt
                if name is not None:
                    branches[name][0].append(z_head - z_base)
                    branches[name][1].append(u[0])
    finally:
        s.terminate()
    return {"h_up": np.array(branches["up"][0]), "F_up": np.array(branches["up"][1]),
            "h_down": np.array(branches["down"][0]), "F_down": np.array(branches["down"][1]),
            "h_calibration": h0, "F_static": f_static}


def em_characteristic(comp, y_range=(-0.55, 0.55), n: int = 45, x: float = 30.0,
                      currents: tuple[float, float] | None = None,
                      cache: bool = True) -> dict[str, np.ndarray]:
    """EM force components [N] against the lateral contact position on the strip [m] (cached
    unless ``cache`` is false)."""
    options = {"y_range": list(map(float, y_range)), "n": n, "x": x,
               "currents": None if currents is None else list(map(float, currents))}
    run = lambda: _em_characteristic(comp, y_range, n, x, currents)  # noqa: E731
    return _cached("em", comp, options, run) if cache else run()


def _em_characteristic(comp, y_range, n, x, currents):
    s = _started(comp, {"x_pantograph": x})
    try:
        names = ["x_pantograph", "y_contact"] + (["I_train1", "I_train2"] if currents else [])
        vin = s.real_vrs(names)
        vout = s.real_vrs(["F_em_x", "F_em_y", "F_em_z"])
        ys = np.linspace(y_range[0], y_range[1], n)
        F = np.zeros((n, 3))
        for i, y in enumerate(ys):
            s.set_real(vin, np.array([x, y, *(currents or ())]))
            s.do_step(i * 1e-3, 1e-3)
            s.get_real(vout, F[i])
    finally:
        s.terminate()
    return {"y_contact": ys, "F_em_x": F[:, 0], "F_em_y": F[:, 1], "F_em_z": F[:, 2]}
