"""FMU `catenary_2p`: the linear finite-element catenary with two pantographs (two contact points).

No physics here: the port table (fmus/ports.py CATENARY_2P: the first pantograph keeps the ports
of `catenary`, the second has them suffixed `_2`) and the factory of models/catenary_fe/multi.py.
`pcosim build` makes the native FMU (fmus/native_fmu/catenary_fmu.c compiled with two contact
points, fmus/native_build.py); this wrapper is also the in-process core (`core = "catenary_2p"`).
The parameters are those of `catenary` (the one table of fmus/catenary_parameters.py).
"""

from . import ports
from .catenary import SPEC as _SINGLE
from .catenary import from_file
from .slave_base import FmuSpec

SPEC = FmuSpec(
    name="catenary_2p",
    description="Two pantographs (contact points x_pantograph and x_pantograph_2) on one "
                "finite-element catenary (EN 50318:2002 reference by default), linear "
                "formulation",
    ports=ports.CATENARY_2P,
    calculated=ports.CATENARY_CALCULATED,
    parameters=_SINGLE.parameters,
    models=("catenary_fe",),
    wrappers=("catenary", "catenary_parameters"),
    default_step=2.0e-4,
)


def make_core(load, params, resources):
    """MultiContactCatenary (two contact points) from the data file with the non-default
    parameters as overrides (those of fmus/catenary.py)."""
    multi = load("catenary_fe.multi")
    return from_file(lambda ov: multi.MultiContactCatenary.from_file(
        2, params["config_file"] or None, ov), params)
