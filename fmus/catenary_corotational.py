"""FMU `catenary_corotational`: the finite-element catenary in its co-rotational formulation
(pythonfmu, Python inside), with the ports of the native FMU `catenary` (the linear formulation
in C, fmus/native_fmu/catenary_fmu.c), so that one can replace the other.

No physics here: the port table and the factory of models/catenary_fe/model.py. The parameters
are the native FMU's (the one table of fmus/catenary_parameters.py: same names, units, defaults,
meaning; the co-rotational formulation uses every one of them), except that ``formulation``
defaults to 'corotational' here; ``config_file`` may name a data file, whose values the
parameters left at their default take (the wires' axial stiffness, used by this formulation
only, comes from the data file).
"""

from . import catenary_parameters as table
from . import ports
from .catenary import from_file
from .slave_base import FmuSpec

DEFAULTS = {"formulation": "corotational"}      # this FMU's purpose; 'linear' is allowed

SPEC = FmuSpec(
    name="catenary_corotational",
    description="Finite-element catenary (EN 50318:2002 reference by default), co-rotational "
                "beams (large rotations, axial stiffness): tensioned Euler-Bernoulli wires, "
                "tension-only droppers, steady arms, penalty contact; Python (pythonfmu)",
    ports=ports.CATENARY,
    calculated=ports.CATENARY_CALCULATED,
    parameters=table.spec_parameters(DEFAULTS),
    models=("catenary_fe",),
    wrappers=("catenary", "catenary_parameters"),
    default_step=2.0e-4,
)


def make_core(load, params, resources):
    """CatenaryModel from the data file with the parameters not at their default as overrides
    (fmus/catenary_parameters.py); the formulation is always passed (its default here is not
    the data file's)."""
    model = load("catenary_fe.model")
    path = params["config_file"] or model.DEFAULT_FILE

    def make(ov):
        ov.setdefault("numerics.formulation", params["formulation"])
        return model.CatenaryModel.from_file(path, ov)
    return from_file(make, params, DEFAULTS)
