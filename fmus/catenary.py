"""FMU `catenary`: finite-element catenary (EN 50318:2002 reference catenary by default).

No physics here: the port table and the factory of models/catenary_fe/model.py.
Parameters left at their "from the data file" value (empty string, 0) take the data file's value.
"""

import math

from . import ports
from .slave_base import FmuSpec, Parameter

SPEC = FmuSpec(
    name="catenary",
    description="Finite-element catenary (EN 50318:2002 reference by default): tensioned "
                "Euler-Bernoulli wires, tension-only droppers, steady arms, penalty contact, "
                "Newmark with a once-factorised band matrix (linear) or co-rotational beams",
    ports=ports.CATENARY,
    calculated=ports.CATENARY_CALCULATED,
    parameters=(
        Parameter("config_file", "", "Catenary data file (TOML, section [catenary]); empty: "
                  "built-in EN 50318:2002 reference catenary"),
        Parameter("n_spans", 0, "Number of spans (0: data file value, 10 for EN 50318)"),
        Parameter("k_contact", 0.0, "Penalty contact stiffness (0: data file value, 50 kN/m "
                  "[CODE])", "N/m"),
        Parameter("formulation", "", "'linear' or 'corotational' (empty: data file value, "
                  "'linear')"),
        Parameter("dt_internal", 0.0, "Largest internal time step; a longer communication step "
                  "is split, inputs interpolated linearly (0: data file value; 0 there = one "
                  "step per communication step)", "s"),
        Parameter("element_length", 0.0, "Target beam element length (0: data file value, "
                  "0.5 m)", "m"),
        Parameter("presag", math.nan, "Mid-span pre-sag of the contact wire, parabolic; the "
                  "shape-finding sets the dropper lengths for it (NaN: data file value, 0 for "
                  "EN 50318; as the native FMU's parameter of the same name)", "m"),
    ),
    models=("catenary_fe",),
    default_step=2.0e-4,
)


def make_core(load, params, resources):
    """CatenaryModel from the data file with the non-default parameters as overrides."""
    model = load("catenary_fe.model")
    path = params["config_file"] or model.DEFAULT_FILE
    return model.CatenaryModel.from_file(path, data_file_overrides(params))


def data_file_overrides(params) -> dict:
    """The parameters not left at their "from the data file" value, as data-file keys."""
    ov = {}
    if int(params["n_spans"]) != 0:
        ov["n_spans"] = int(params["n_spans"])
    if float(params["k_contact"]) != 0.0:
        ov["contact_stiffness_N_per_m"] = float(params["k_contact"])
    if params["formulation"]:
        ov["numerics.formulation"] = params["formulation"]
    if float(params["dt_internal"]) != 0.0:
        ov["numerics.time_step_s"] = float(params["dt_internal"])
    if float(params["element_length"]) != 0.0:
        ov["numerics.element_length_m"] = float(params["element_length"])
    if not math.isnan(float(params.get("presag", math.nan))):
        ov["presag_m"] = float(params["presag"])
    return ov
