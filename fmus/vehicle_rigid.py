"""FMU `vehicle_rigid`: rigid vehicle on a perfect track, the carrier of the EN 50318 reference
case (the pantograph mount moves along the line with the train, at a fixed height, without roll
or lateral motion), with the outputs of `vehicle_track` (swap one for the other).

``pcosim build`` makes this FMU natively (C, no Python inside: fmus/native_fmu/
vehicle_rigid_fmu.c, whose variable table matches this one); this module is the in-process
wrapper of the same C core (models/vehicle_rigid/native_core.py, ctypes), so both give the same
bits. No physics here: the port table and a factory.
"""
from . import ports
from .slave_base import FmuSpec, Parameter
from .vehicle_track import MOTION_PARAMETERS

SPEC = FmuSpec(
    name="vehicle_rigid",
    description="Rigid vehicle on a perfect track: the pantograph mount moves along the line "
                "with the train (constant speed or one constant-acceleration ramp) at a fixed "
                "height, without roll or lateral motion (the EN 50318 reference case's carrier); "
                "same outputs as vehicle_track",
    ports=ports.VEHICLE_RIGID,
    parameters=(
        *MOTION_PARAMETERS,
        Parameter("h_roof", 3.9, "Height of the mount above top of rail (> 0)", "m"),
    ),
    models=("vehicle_rigid",),
    wrappers=("vehicle_track",),
    default_step=1.0e-3,
)


def make_core(load, params, resources):
    """The C core (ctypes) with the FMU's parameters."""
    native = load("vehicle_rigid.native_core")
    return native.NativeRigidVehicle(**{p.name: float(params[p.name]) for p in SPEC.parameters})
