"""fmi2GetDirectionalDerivative of the native FMUs: the declaration and the bad calls.

- the modelDescription declares providesDirectionalDerivative="true" and the step-Jacobian
  marker (VendorAnnotations, Tool org.pcosim, InterfaceJacobian semantics="step"), still passes
  fmpy's validation, the FMI 2.0 XSD and `pcosim validate`, and its ModelStructure is unchanged
  (the outputs have no direct feedthrough in step mode);
- a bad call is fmi2Error with a logged message naming the argument and the variable, has no
  effect (the instance goes on), never crashes: an unknown value reference, an input asked as an
  unknown, an output or a parameter given as a known, a call before initialization is done, a
  call on a failed instance, a call after a state was set and before the next step.
The numbers are checked in tests/verification/test_step_jacobian.py.
"""
from __future__ import annotations

import zipfile

import pytest
from lxml import etree

from tests.compliance.test_native_fmus import Fmu, fmi_error, forcing, init_pantograph

NAMES = ("catenary", "catenary_2p", "pantograph_lumped")


def _path(name):
    from tests.native_fmus import native_fmu
    return native_fmu(name)


@pytest.mark.parametrize("name", NAMES)
def test_model_description_declares_the_step_jacobian(name):
    from cosim.validate import validate
    from fmpy.validation import validate_fmu
    path = _path(name)
    root = etree.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    assert root.find("CoSimulation").get("providesDirectionalDerivative") == "true"
    tools = root.findall("VendorAnnotations/Tool")
    assert [t.get("name") for t in tools] == ["org.pcosim"]
    assert tools[0].find("InterfaceJacobian").get("semantics") == "step"
    # element order of the FMI 2.0 schema: VendorAnnotations before ModelVariables
    tags = [c.tag for c in root]
    assert tags.index("VendorAnnotations") < tags.index("ModelVariables")
    assert [u.get("dependencies") for u in root.findall("ModelStructure/Outputs/Unknown")] == \
        [""] * len(root.findall("ModelStructure/Outputs/Unknown"))
    assert validate_fmu(str(path)) == []
    assert validate(path) == []


def _catenary_ready(fmu: Fmu):
    s = fmu.slave
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    fmu.set(x_pantograph=100.0, F_static=120.0)
    zeq, = fmu.get("z_head_eq")
    fmu.set(z_head=zeq)
    s.exitInitializationMode()
    return zeq


def test_bad_references_are_errors_naming_them_and_leave_the_instance_usable():
    fmu = Fmu(_path("catenary"))
    zeq = _catenary_ready(fmu)
    s, vr = fmu.slave, fmu.vr
    dd = s.getDirectionalDerivative
    fmi_error(fmu, lambda: dd([9999], [vr["z_head"]], [1.0]), "vUnknown_ref[0] = 9999",
              "not a value reference")
    fmi_error(fmu, lambda: dd([vr["z_head"]], [vr["z_head"]], [1.0]), "vUnknown_ref[0]",
              "'z_head'", "input")
    fmi_error(fmu, lambda: dd([vr["F_contact"]], [vr["z_head"], vr["z_wire"]], [1.0, 0.0]),
              "vKnown_ref[1]", "'z_wire'", "output")
    fmi_error(fmu, lambda: dd([vr["F_contact"]], [vr["k_contact"]], [1.0]), "vKnown_ref[0]",
              "'k_contact'", "parameter")
    fmi_error(fmu, lambda: dd([vr["F_contact"]], [vr["n_spans"]], [1.0]), "'n_spans'",
              "Integer")
    fmu.set(x_pantograph=100.01, z_head=zeq)          # refused calls had no effect
    s.doStep(0.0, 2e-4)
    assert dd([vr["F_contact"]], [vr["z_head"]], [2.0])[0] > 0.0
    fmu.free()


def test_calls_before_initialization_is_done_are_errors():
    fmu = Fmu(_path("pantograph_lumped"))
    s, vr = fmu.slave, fmu.vr
    call = lambda: s.getDirectionalDerivative([vr["z_head"]], [vr["F_contact"]], [1.0])  # noqa
    fmi_error(fmu, call, "fmi2GetDirectionalDerivative", "initialization is done",
              "instantiated")
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    fmi_error(fmu, call, "initialization mode")
    fmu.set(**forcing(0))
    s.exitInitializationMode()
    assert call() == [0.0]              # before the first step: no direct feedthrough
    s.doStep(0.0, 1e-3)
    assert call()[0] < 0.0              # pushed down, the head drops
    s.terminate()
    assert call()[0] < 0.0              # still the last step's
    fmu.free()


def test_a_failed_instance_answers_an_error_not_a_crash():
    fmu = Fmu(_path("catenary"))
    zeq = _catenary_ready(fmu)
    from fmpy.fmi1 import FMICallException
    fmu.set(x_pantograph=1.0e6, z_head=zeq)           # off the line: the step fails
    with pytest.raises(FMICallException):
        fmu.slave.doStep(0.0, 2e-4)
    vr = fmu.vr
    fmi_error(fmu, lambda: fmu.slave.getDirectionalDerivative([vr["F_contact"]],
                                                              [vr["z_head"]], [1.0]),
              "fmi2GetDirectionalDerivative", "error", "an earlier call failed")
    fmu.free()


def test_after_a_state_is_set_the_lumped_derivative_waits_for_a_step():
    fmu = Fmu(_path("pantograph_lumped"))
    init_pantograph(fmu, forcing(0))
    s, vr = fmu.slave, fmu.vr
    st = s.getFMUstate()
    s.doStep(0.0, 1e-3)
    before = s.getDirectionalDerivative([vr["v_head"]], [vr["F_contact"]], [1.0])
    s.setFMUstate(st)
    fmi_error(fmu, lambda: s.getDirectionalDerivative([vr["v_head"]], [vr["F_contact"]], [1.0]),
              "no step since the state was set")
    s.doStep(0.0, 1e-3)
    assert s.getDirectionalDerivative([vr["v_head"]], [vr["F_contact"]], [1.0]) == before
    fmu.free()


def test_fmi3_catenary_gives_the_fmi2_step_jacobian(tmp_path):
    """catenary_fmi3: providesDirectionalDerivative and the marker as an FMI 3.0 Annotation;
    fmi3GetDirectionalDerivative is the FMI 2.0 FMU's step Jacobian, bit for bit."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    from fmus.native_build_fmi3 import build_fmi3_fmu
    path3 = build_fmi3_fmu("catenary", tmp_path)
    root = etree.fromstring(zipfile.ZipFile(path3).read("modelDescription.xml"))
    assert root.find("CoSimulation").get("providesDirectionalDerivative") == "true"
    ann = root.findall("Annotations/Annotation")
    assert [a.get("type") for a in ann] == ["org.pcosim"]
    assert ann[0].find("InterfaceJacobian").get("semantics") == "step"
    md = read_model_description(str(path3), validate=True)
    vr3 = {v.name: v.valueReference for v in md.modelVariables}
    s3 = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(path3)),
                   modelIdentifier=md.coSimulation.modelIdentifier, instanceName="j3")
    s3.instantiate()
    s3.enterInitializationMode(startTime=0.0)
    s3.setFloat64([vr3["x_pantograph"], vr3["F_static"]], [150.0, 120.0])
    zeq, = s3.getFloat64([vr3["z_head_eq"]])
    s3.setFloat64([vr3["z_head"]], [zeq + 0.002])
    s3.exitInitializationMode()
    fmu2 = Fmu(_path("catenary"))
    s2 = fmu2.slave
    s2.setupExperiment(startTime=0.0)
    s2.enterInitializationMode()
    fmu2.set(x_pantograph=150.0, F_static=120.0)
    fmu2.set(z_head=fmu2.get("z_head_eq")[0] + 0.002)
    s2.exitInitializationMode()
    outs = ["F_contact", "z_wire", "uplift_support_1"]
    ins = ["x_pantograph", "z_head"]
    for i in range(5):
        t = i * 2e-4
        s3.setFloat64([vr3["x_pantograph"]], [150.0 + 70.0 * (t + 2e-4)])
        fmu2.set(x_pantograph=150.0 + 70.0 * (t + 2e-4))
        s3.doStep(t, 2e-4)
        s2.doStep(t, 2e-4)
    for seed in ([1.0, 0.0], [0.0, 1.0], [0.3, -2.0]):
        j3 = s3.getDirectionalDerivative([vr3[n] for n in outs], [vr3[n] for n in ins], seed)
        j2 = s2.getDirectionalDerivative([fmu2.vr[n] for n in outs], [fmu2.vr[n] for n in ins],
                                         seed)
        assert list(j3) == list(j2) and j3[0] != 0.0
    from fmpy.fmi1 import FMICallException as E3
    with pytest.raises(E3):                      # 'time' is neither input nor output
        s3.getDirectionalDerivative([vr3["F_contact"]], [vr3["time"]], [1.0])
    s3.terminate()
    s3.freeInstance()
    fmu2.free()
