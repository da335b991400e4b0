"""Cost of the step Jacobian of the native FMUs (fmi2GetDirectionalDerivative, fmus/README.md
"Step Jacobian") against the cost of a step, measured in one run (ratios only; no absolute
claim holds on another machine):

- step: setReal inputs, fmi2DoStep, getReal outputs (through fmpy);
- first derivative: one fmi2GetDirectionalDerivative call right after a step (the catenary's
  tangent-linear pass runs here: one band solve per sub-step and input direction);
- full Jacobian: every continuous output by every input the step reads (one call per input
  column, the first of which computes it, the others read the cache);
- finite differences: the same Jacobian by one-sided differences with rollback (per input:
  fmi2SetFMUstate, setReal, fmi2DoStep, getReal), what a master does without the derivative.

Cases: `catenary` with one Newmark step per communication step (dt_internal = 0) and with four
sub-steps (dt_internal = 5e-5 s, step 0.2 ms); `catenary_2p`; `pantograph_lumped`.

Run: .venv/bin/python bench/bench_step_jacobian.py [--steps 300]
"""
from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from fmus.native_build import build_native_fmu  # noqa: E402


class Driver:
    def __init__(self, path: Path, **params):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                           modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
        self.s.instantiate()
        for k, v in params.items():
            self.s.setReal([self.vr[k]], [v])


def catenary_case(path: Path, suffixes, dt_internal: float):
    d = Driver(path, dt_internal=dt_internal)
    s, vr = d.s, d.vr
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for k, sfx in enumerate(suffixes):
        s.setReal([vr["x_pantograph" + sfx], vr["F_static" + sfx]], [200.0 + 15.0 * k, 120.0])
    zeq = s.getReal([vr["z_head_eq" + sfx] for sfx in suffixes])
    s.setReal([vr["z_head" + sfx] for sfx in suffixes], zeq)
    s.exitInitializationMode()
    ins = [vr[n + sfx] for sfx in suffixes for n in ("x_pantograph", "z_head")]
    outs = [vr[n + sfx] for sfx in suffixes for n in ("F_contact", "z_wire", "y_contact")] + \
        [vr["uplift_support_1"], vr["uplift_support_2"], vr["uplift_support_3"]]

    def inputs(t):
        vals = []
        for k, z in enumerate(zeq):
            vals += [200.0 + 15.0 * k + 80.0 * t, z + 0.003 * math.sin(30.0 * t)]
        return vals
    return d, ins, outs, inputs, 2e-4


def pantograph_case(path: Path):
    d = Driver(path)
    s, vr = d.s, d.vr
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["z_head_eq"], vr["F_contact"]], [5.3, 120.0])
    s.exitInitializationMode()
    ins = [vr[n] for n in ("F_contact", "z_base", "phi_base", "y_base", "F_aero_z", "F_em_z")]
    outs = [vr[n] for n in ("z_head", "v_head", "y_head")]

    def inputs(t):
        return [120.0 + 30.0 * math.sin(40.0 * t), 3.9 + 0.01 * math.sin(5.0 * t), 0.01, 0.0,
                5.0, 0.0]
    return d, ins, outs, inputs, 1e-3


def measure(case, steps: int) -> dict[str, float]:
    d, ins, outs, inputs, dt = case
    s = d.s
    step_t, first_t, full_t, fd_t = [], [], [], []
    state = None
    t = 0.0
    for i in range(steps):
        u = inputs(t + dt)
        if state is None:
            state = s.getFMUstate()                     # the state at t (for the rollback)
        t0 = time.perf_counter()
        s.setReal(ins, u)
        s.doStep(t, dt)
        s.getReal(outs)
        t1 = time.perf_counter()
        seed = [0.0] * len(ins)
        seed[0] = 1.0
        s.getDirectionalDerivative(outs, ins, seed)
        t2 = time.perf_counter()
        for j in range(1, len(ins)):
            seed = [0.0] * len(ins)
            seed[j] = 1.0
            s.getDirectionalDerivative(outs, ins, seed)
        t3 = time.perf_counter()
        if i % 5 == 0:                                  # one-sided differences with rollback
            saved = s.getFMUstate()
            t4 = time.perf_counter()
            for j in range(len(ins)):
                s.setFMUstate(state)
                up = list(u)
                up[j] += 1e-6
                s.setReal(ins, up)
                s.doStep(t, dt)
                s.getReal(outs)
            t5 = time.perf_counter()
            s.setFMUstate(saved)
            s.freeFMUstate(saved)
            fd_t.append(t5 - t4)
        s.freeFMUstate(state)
        state = s.getFMUstate()                         # the start of the next step
        step_t.append(t1 - t0)
        first_t.append(t2 - t1)
        full_t.append(t2 - t1 + t3 - t2)
        t += dt
    med = statistics.median
    return {"step": med(step_t), "first": med(first_t), "full": med(full_t), "fd": med(fd_t)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    a = ap.parse_args(argv)
    out = Path(tempfile.mkdtemp(prefix="pcosim_bench_jac_"))
    paths = {n: build_native_fmu(n, out, platforms=("linux64",))
             for n in ("catenary", "catenary_2p", "pantograph_lumped")}
    cases = [
        ("catenary, 1 Newmark step per 0.2 ms step", catenary_case(paths["catenary"], ("",), 0.0)),
        ("catenary, 4 sub-steps per 0.2 ms step", catenary_case(paths["catenary"], ("",), 5e-5)),
        ("catenary_2p, 1 Newmark step per step", catenary_case(paths["catenary_2p"], ("", "_2"),
                                                               0.0)),
        ("pantograph_lumped, 1 ms step", pantograph_case(paths["pantograph_lumped"])),
    ]
    print(f"{'case':44s} {'inputs':>6s} {'1st call/step':>14s} {'full J/step':>12s} "
          f"{'FD J/step':>10s} {'FD/full J':>10s}")
    for name, case in cases:
        r = measure(case, a.steps)
        print(f"{name:44s} {len(case[1]):6d} {r['first'] / r['step']:14.2f} "
              f"{r['full'] / r['step']:12.2f} {r['fd'] / r['step']:10.2f} "
              f"{r['fd'] / r['full']:10.2f}")
        case[0].s.terminate()
    print(f"(medians of {a.steps} steps; one step = setReal + doStep + getReal through fmpy)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
