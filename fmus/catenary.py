"""FMU `catenary`: finite-element catenary (EN 50318:2002 reference catenary by default).

No physics here: the port table and the factory of models/catenary_fe/model.py. The parameters
are those of the native FMU `catenary` (fmus/native_fmu/catenary_fmu.c), from the one table of
fmus/catenary_parameters.py: the same names, units, defaults and meaning, so that `fmu =
"catenary"` and `core = "catenary"` take the same ``parameters = {...}``. In process,
``config_file`` may name a data file: the parameters left at their default then take its values;
``formulation`` may also be 'corotational'.
"""

from . import catenary_parameters as table
from . import ports
from .slave_base import FmuSpec

SPEC = FmuSpec(
    name="catenary",
    description="Finite-element catenary (EN 50318:2002 reference by default): tensioned "
                "Euler-Bernoulli wires, tension-only droppers, steady arms, penalty contact, "
                "Newmark with a once-factorised band matrix (linear) or co-rotational beams",
    ports=ports.CATENARY,
    calculated=ports.CATENARY_CALCULATED,
    parameters=table.spec_parameters(),
    models=("catenary_fe",),
    wrappers=("catenary_parameters",),
    default_step=2.0e-4,
)


def make_core(load, params, resources):
    """CatenaryModel from the data file with the parameters not at their default as overrides."""
    model = load("catenary_fe.model")
    path = params["config_file"] or model.DEFAULT_FILE
    return from_file(lambda ov: model.CatenaryModel.from_file(path, ov), params)


def from_file(make, params, defaults=None):
    """``make(overrides)`` with the parameters as data-file overrides; a bad value is a
    ValueError naming the parameter (the core's key mapped back through KEY_TO_PARAM)."""
    overrides = table.data_file_overrides(params, defaults)
    try:
        return make(overrides)
    except ValueError as exc:
        name = table.parameter_of_message(str(exc))
        if name is None:
            raise
        try:
            renamed = type(exc)(f"{exc} (parameter '{name}')")
        except TypeError:
            renamed = ValueError(f"{exc} (parameter '{name}')")
        raise renamed from None


def data_file_overrides(params, defaults=None) -> dict:
    """The parameters not at their default, as data-file keys (fmus/catenary_parameters.py)."""
    return table.data_file_overrides(params, defaults)
