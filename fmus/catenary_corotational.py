"""FMU `catenary_corotational`: the finite-element catenary in its co-rotational formulation
(pythonfmu, Python inside), with the ports of the native FMU `catenary` (the linear formulation
in C, fmus/native_fmu/catenary_fmu.c), so that one can replace the other.

No physics here: the port table and the factory of models/catenary_fe/model.py.
Parameters left at their "from the data file" value (empty string, 0) take the data file's value.
"""

from . import ports
from .catenary import data_file_overrides
from .slave_base import FmuSpec, Parameter

SPEC = FmuSpec(
    name="catenary_corotational",
    description="Finite-element catenary (EN 50318:2002 reference by default), co-rotational "
                "beams (large rotations, axial stiffness): tensioned Euler-Bernoulli wires, "
                "tension-only droppers, steady arms, penalty contact; Python (pythonfmu)",
    ports=ports.CATENARY,
    calculated=ports.CATENARY_CALCULATED,
    parameters=(
        Parameter("config_file", "", "Catenary data file (TOML, section [catenary]); empty: "
                  "built-in EN 50318:2002 reference catenary"),
        Parameter("n_spans", 0, "Number of spans (0: data file value, 10 for EN 50318)"),
        Parameter("k_contact", 0.0, "Penalty contact stiffness (0: data file value, 50 kN/m "
                  "[CODE])", "N/m"),
        Parameter("formulation", "corotational", "'corotational' (this FMU's purpose) or "
                  "'linear' (empty: data file value, 'linear')"),
        Parameter("dt_internal", 0.0, "Largest internal time step; a longer communication step "
                  "is split, inputs interpolated linearly (0: data file value; 0 there = one "
                  "step per communication step)", "s"),
        Parameter("element_length", 0.0, "Target beam element length (0: data file value, "
                  "0.5 m)", "m"),
    ),
    models=("catenary_fe",),
    wrappers=("catenary",),
    default_step=2.0e-4,
)


def make_core(load, params, resources):
    """CatenaryModel from the data file with the non-default parameters as overrides (mapped to
    data-file keys as fmus/catenary.py does)."""
    model = load("catenary_fe.model")
    path = params["config_file"] or model.DEFAULT_FILE
    return model.CatenaryModel.from_file(path, data_file_overrides(params))
