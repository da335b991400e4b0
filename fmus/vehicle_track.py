"""FMU `vehicle_track`: car body on two bogies over ERRI B176 rail irregularities (no inputs).

Parameters left at their default do not override the values of ``config_file``; with an empty
``config_file`` the built-in study data (models/vehicle_track/data/vehicle_track.toml) is used,
whose values the defaults below repeat.
"""
from . import ports
from .slave_base import FmuSpec, Parameter

#: the train's motion (the speed profile), shared with the rigid vehicle (fmus/vehicle_rigid.py)
MOTION_PARAMETERS = (
    Parameter("speed", 160.0 / 3.6, "Train speed at the start (>= 0)", "m/s"),
    Parameter("acceleration", 0.0, "Constant acceleration of the optional speed ramp "
                                   "(0: constant speed)", "m/s2"),
    Parameter("speed_target", 160.0 / 3.6, "Speed at which the ramp ends", "m/s"),
    Parameter("accel_start", 0.0, "Time after the start when the ramp begins", "s"),
    Parameter("x0", 0.0, "Pantograph position along the track at the start time", "m"),
)

SPEC = FmuSpec(
    name="vehicle_track",
    description="Rail vehicle (car body + 2 bogies, 18 DOF, two-stage suspension) over ERRI B176 "
                "vertical irregularities of both rails; motion of the pantograph frame mount "
                "(exact discrete-time update, step-size independent)",
    ports=ports.VEHICLE_TRACK,
    parameters=(
        Parameter("config_file", "", "Vehicle-track data file (TOML); empty: built-in study data"),
        *MOTION_PARAMETERS,
        Parameter("track_quality", "medium", "ERRI B176 level: good, medium, poor or custom"),
        Parameter("A_custom", 4.1e-7, "Spectrum amplitude A for track_quality = custom", "m.rad"),
        Parameter("seed", 1, "Seed of the random phases (numpy PCG64)"),
        Parameter("lambda_min", 1.0, "Shortest wavelength of the irregularity band", "m"),
        Parameter("lambda_max", 120.0, "Longest wavelength of the irregularity band", "m"),
        Parameter("dx", 0.1, "Sample spacing of the rail profiles (lambda_min >= 2 dx)", "m"),
        Parameter("track_length", 5000.0, "Length of the generated track", "m"),
        Parameter("track_x_start", -100.0, "Track coordinate of the first profile sample", "m"),
        Parameter("cross_level", 0.0, "Cross-level error: constant offset of the left rail "
                                      "(+ = left rail higher)", "m"),
        Parameter("tilt_static", 0.0, "Static car-body roll from uneven load", "rad"),
        Parameter("x_mount", 7.0, "Mount position along the car body from its centre (+ = "
                                  "forward)", "m"),
        Parameter("h_roof", 3.9, "Height of the mount above top of rail", "m"),
        Parameter("c1z", 1.70e5, "Primary vertical damping per axle box (study value, flagged "
                                 "as unusually high)", "N.s/m"),
        Parameter("gravity_stiffness", True, "Include the geometric (gravity) stiffness of the "
                                              "weights carried by the suspension (-M g e)"),
    ),
    models=("vehicle_track",),
    default_step=1.0e-3,
)

KEYS = {
    "speed": "operation.speed_m_per_s",
    "acceleration": "operation.acceleration_m_per_s2",
    "speed_target": "operation.speed_target_m_per_s",
    "accel_start": "operation.accel_start_s",
    "x0": "operation.x0_m",
    "track_quality": "track.quality",
    "A_custom": "track.A_custom_m_rad",
    "seed": "track.seed",
    "lambda_min": "track.lambda_min_m",
    "lambda_max": "track.lambda_max_m",
    "dx": "track.dx_m",
    "track_length": "track.length_m",
    "track_x_start": "track.x_start_m",
    "cross_level": "track.cross_level_m",
    "tilt_static": "operation.tilt_static_rad",
    "x_mount": "vehicle.geometry.mount_x_m",
    "h_roof": "vehicle.geometry.roof_height_m",
    "c1z": "vehicle.suspension.c1z_Ns_per_m",
    "gravity_stiffness": "vehicle.geometry.gravity_stiffness",
}


def overrides(params: dict) -> dict:
    """Dotted-key overrides for the parameters that differ from their default."""
    defaults = {p.name: p.default for p in SPEC.parameters}
    out = {KEYS[n]: v for n, v in params.items() if n in KEYS and v != defaults[n]}
    # a speed ramp needs its target; a constant-speed run keeps target = speed
    if params.get("acceleration", 0.0) == 0.0 and "operation.speed_m_per_s" in out:
        out.setdefault("operation.speed_target_m_per_s", out["operation.speed_m_per_s"])
    return out


def make_core(load, params, resources):
    """Build the VehicleTrackModel from the data file and the changed parameters."""
    model = load("vehicle_track.model")
    path = params["config_file"] or model.DEFAULT_FILE
    p = model.VehicleTrackParams.from_file(path, overrides(params))
    return model.VehicleTrackModel(p)
