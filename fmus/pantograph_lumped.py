"""FMU `pantograph_lumped`: EN 50318 lumped-mass reference pantograph (two-mass, or the
three-mass variant), with the same ports as `pantograph_mb` (swap one for the other).

No physics here: the shared port table and the factory of models/pantograph_mb/lumped.py.
"""

from .slave_base import FmuSpec, Parameter, ports_from_rows, sibling_loader


def _ports(model: str) -> tuple:
    # the port table lives beside the cores (plain data); the sibling loader finds this FMU's copy
    table = sibling_loader(__package__)("pantograph_mb.ports")
    return ports_from_rows(table.pantograph_port_rows(model), table.INPUT_MINIMA)


SPEC = FmuSpec(
    name="pantograph_lumped",
    description="EN 50318 lumped-mass pantograph (two-mass reference model or a three-mass "
                "variant), exact discrete-time integration; same ports as pantograph_mb",
    ports=_ports("lumped"),
    parameters=(
        Parameter("config_file", "", "Lumped pantograph data file (TOML); empty: built-in file "
                  "of 'variant'"),
        Parameter("variant", "two_mass", "Built-in data set: 'two_mass' (EN 50318) or "
                  "'three_mass'"),
        Parameter("static_force", -1.0, "Static uplift force (< 0: data file value, 120 N [INF] "
                  "for EN 50318)", "N"),
        Parameter("working_height_default", 1.4, "Head height above the mount when z_head_eq "
                  "<= 0", "m"),
    ),
    models=("pantograph_mb",),
    default_step=1.0e-3,
)


def make_core(load, params, resources):
    """LumpedPantographModel from the data file of the chosen variant."""
    lumped = load("pantograph_mb.lumped")
    pmod = load("pantograph_mb.params")
    variant = params["variant"]
    names = {"two_mass": "en50318_two_mass.toml", "three_mass": "three_mass.toml"}
    cfg = params["config_file"]
    if not cfg and variant in names:
        cfg = pmod.DATA / names[variant]
    p = lumped.load_lumped_params(cfg, variant)
    F = float(params["static_force"])
    return lumped.LumpedPantographModel(p, F_static=None if F < 0 else F,
                                        working_height_default=float(
                                            params["working_height_default"]))
