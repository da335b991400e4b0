"""The step Jacobian in process: ``CoreRuntime.interface_jacobian`` forwards the core's
``interface_jacobian`` (port names, SI units), and it is the native FMU's
fmi2GetDirectionalDerivative bit for bit (the same C core, through ctypes instead of FMI);
calls out of order and unknown names are errors naming them; the co-rotational catenary opts
out (provides_interface_jacobian False)."""
from __future__ import annotations

import importlib
import math

import numpy as np
import pytest

from tests.compliance.test_native_fmus import Fmu, forcing, init_pantograph


def _runtime(wrapper: str, **params):
    from fmus.runtime import CoreRuntime
    from fmus.slave_base import sibling_loader
    mod = importlib.import_module(f"fmus.{wrapper}")
    rt = CoreRuntime(mod.SPEC, mod.make_core, sibling_loader("fmus"))
    for k, v in params.items():
        rt.set_parameter(k, v)
    return rt


def _fmu_jacobian(fmu: Fmu, outputs, inputs) -> np.ndarray:
    unk, kn = [fmu.vr[n] for n in outputs], [fmu.vr[n] for n in inputs]
    return np.array([fmu.slave.getDirectionalDerivative(unk, kn, list(np.eye(len(inputs))[j]))
                     for j in range(len(inputs))]).T


PANTO_OUT = ["z_head", "v_head", "y_head", "F_static"]
PANTO_IN = ["F_contact", "z_base", "phi_base", "y_base", "F_aero_z", "F_em_z", "z_head_eq",
            "F_em_y"]


def test_lumped_pantograph_runtime_jacobian_is_the_fmus_bit_for_bit():
    from tests.native_fmus import native_fmu
    fmu = Fmu(native_fmu("pantograph_lumped"))
    init_pantograph(fmu, forcing(0))
    rt = _runtime("pantograph_lumped")
    rt.setup(0.0)
    rt.enter_initialization()
    for k, v in forcing(0).items():
        rt.set_input(k, v)
    rt.exit_initialization()
    assert rt.provides_interface_jacobian
    assert np.array_equal(rt.interface_jacobian(PANTO_OUT, PANTO_IN),
                          _fmu_jacobian(fmu, PANTO_OUT, PANTO_IN))       # instantaneous
    dt = 1e-3
    for i in range(1, 30):
        fmu.set(**forcing(i))
        fmu.slave.doStep((i - 1) * dt, dt)
        for k, v in forcing(i).items():
            rt.set_input(k, v)
        rt.step((i - 1) * dt, dt)
    J = rt.interface_jacobian(PANTO_OUT, PANTO_IN)
    assert np.array_equal(J, _fmu_jacobian(fmu, PANTO_OUT, PANTO_IN))
    assert J[1, 0] < 0.0 and not J[:, -1].any()         # F_em_y: not read by the model
    fmu.free()


@pytest.mark.parametrize("wrapper", ["catenary", "catenary_2p"])
def test_catenary_runtime_jacobian_is_the_fmus_bit_for_bit(wrapper):
    from tests.native_fmus import native_fmu
    fmu = Fmu(native_fmu(wrapper))
    rt = _runtime(wrapper)
    sfx = ("",) if wrapper == "catenary" else ("", "_2")
    s = fmu.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    rt.setup(0.0)
    rt.enter_initialization()
    for k, x in zip(sfx, (120.0, 135.0)):
        fmu.set(**{"x_pantograph" + k: x, "F_static" + k: 120.0})
        rt.set_input("x_pantograph" + k, x)
        rt.set_input("F_static" + k, 120.0)
    zeq = fmu.get(*["z_head_eq" + k for k in sfx])
    assert zeq == [rt.output("z_head_eq" + k) for k in sfx]
    for k, z in zip(sfx, zeq):
        fmu.set(**{"z_head" + k: z})
        rt.set_input("z_head" + k, z)
    s.exitInitializationMode()
    rt.exit_initialization()
    outputs = [n + k for k in sfx for n in ("F_contact", "z_wire", "y_contact", "z_head_eq")] + \
        ["uplift_support_1", "uplift_support_2", "uplift_support_3", "uplift_max_analysis"]
    inputs = [n + k for k in sfx for n in ("x_pantograph", "z_head", "v_head", "y_head",
                                          "F_static")]
    assert np.array_equal(rt.interface_jacobian(outputs, inputs),
                          _fmu_jacobian(fmu, outputs, inputs))
    dt = 2e-4
    for i in range(25):
        t = i * dt
        for k, x, z in zip(sfx, (120.0, 135.0), zeq):
            vals = {"x_pantograph" + k: x + 70.0 * (t + dt),
                    "z_head" + k: z + 0.003 * math.sin(30.0 * (t + dt))}
            fmu.set(**vals)
            for n, v in vals.items():
                rt.set_input(n, v)
        s.doStep(t, dt)
        rt.step(t, dt)
    J = rt.interface_jacobian(outputs, inputs)
    assert np.array_equal(J, _fmu_jacobian(fmu, outputs, inputs))
    assert J[0, 1] > 0.0
    fmu.free()


def test_runtime_errors_name_the_reason():
    from fmus.runtime import CoreFailure
    rt = _runtime("pantograph_lumped")
    rt.setup(0.0)
    with pytest.raises(CoreFailure, match="once initialization is done"):
        rt.interface_jacobian(["z_head"], ["F_contact"])
    rt.enter_initialization()
    rt.exit_initialization()
    with pytest.raises(CoreFailure, match="'F_wind' is not a continuous input"):
        rt.interface_jacobian(["z_head"], ["F_wind"])
    with pytest.raises(CoreFailure, match="'z_base' is not an output"):
        rt.interface_jacobian(["z_base"], ["F_contact"])
    st = rt.get_state()
    rt.step(0.0, 1e-3)
    rt.set_state(st)
    with pytest.raises(CoreFailure, match="no step since the state was set"):
        rt.interface_jacobian(["z_head"], ["F_contact"])


def test_corotational_catenary_opts_out():
    rt = _runtime("catenary", formulation="corotational", n_spans=2)
    assert not rt.provides_interface_jacobian
    assert not callable(getattr(rt.core, "interface_jacobian", None))
    lin = _runtime("catenary")
    assert lin.provides_interface_jacobian and callable(lin.core.interface_jacobian)
