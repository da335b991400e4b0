"""Every FMU's port table (the FMI-facing contract of docs/port_contract.md), in one place.

A wrapper (``fmus/<name>.py``) takes its ports from here and adds its parameters and factory;
two FMUs that must be swappable share one table (``PANTOGRAPH`` for ``pantograph_mb`` and
``pantograph_lumped``, ``CATENARY`` for ``catenary`` and ``catenary_corotational``; the native
C FMUs are checked against these tables, tests/compliance/test_native_fmus.py). Order matters:
value references are given in table order and are append-only.

No physics here; the pantograph's components come from the one list beside the models
(``models/common/pantograph.py``), through the sibling loader (this module is copied into every
FMU under the FMU's own package name).
"""
from dataclasses import replace

from .slave_base import Calculated, Port, sibling_loader

#: the pantograph's components that carry aerodynamic forces (models/common/pantograph.py)
COMPONENTS = sibling_loader(__package__)("common.pantograph").COMPONENTS
_AERO_AXES = {"x": "+x direction of travel (drag is negative)", "y": "+y lateral (left)",
              "z": "+z up (lift)"}

AERO = (
    Port("v_train", "input", "m/s", "Train speed along +x", start=160.0 / 3.6),
    Port("v_wind_x", "input", "m/s",
         "Headwind: wind speed against the direction of travel (air moving towards -x)",
         start=0.0),
    Port("v_wind_y", "input", "m/s", "Crosswind: wind speed towards +y (left)", start=0.0),
    *(Port(f"F_aero_{ax}_{c}", "output", "N",
           f"Aerodynamic force on the {c.replace('_', ' ')}, {_AERO_AXES[ax]}")
      for c in COMPONENTS for ax in "xyz"),
    Port("F_aero_z", "output", "N",
         "Equivalent vertical aerodynamic force at the head for the lumped pantograph "
         "(virtual work at the reference working height)"),
)

EM = (
    Port("x_pantograph", "input", "m", "Pantograph position along the track", start=30.0),
    Port("y_contact", "input", "m",
         "Contact point on the strip, lateral offset from the strip centre (+y left)",
         start=0.0),
    Port("I_train1", "input", "A", "Current drawn by train 1 (through this pantograph)",
         start=3500.0),
    Port("I_train2", "input", "A",
         "Current drawn by train 2 (same feeding section, beyond the contact point)",
         start=3500.0),
    Port("F_em_x", "output", "N",
         "Electromagnetic force on the strip, +x direction of travel"),
    Port("F_em_y", "output", "N",
         "Electromagnetic force on the strip, +y lateral (zero: straight lateral strip)"),
    Port("F_em_z", "output", "N", "Electromagnetic force on the strip, +z up"),
)

VEHICLE_TRACK = (
    Port("x_pantograph", "output", "m", "Position of the pantograph along the track"),
    Port("v_train", "output", "m/s", "Train speed"),
    Port("z_base", "output", "m", "Height of the pantograph frame mount above top of rail "
                                  "(roof height + bounce, pitch and roll contributions)"),
    Port("phi_base", "output", "rad", "Roll tilt of the car body at the mount (about +x, "
                                      "right-hand: + lifts the left side)"),
    Port("y_base", "output", "m", "Lateral displacement of the mount (+y = left), from "
                                  "car-body lateral, yaw and roll"),
    Port("z_irr_left", "output", "m", "Left rail height under the leading wheelset "
                                      "(irregularity + cross-level offset)"),
    Port("z_irr_right", "output", "m", "Right rail height under the leading wheelset"),
)

#: the rigid vehicle on a perfect track (native FMU vehicle_rigid): vehicle_track's outputs, same
#: names, order and units (a scenario swaps one for the other), described as what they are there
_RIGID = {
    "z_base": "Height of the pantograph frame mount above top of rail (h_roof: rigid vehicle "
              "on a perfect track)",
    "phi_base": "Roll tilt of the car body at the mount (0: rigid vehicle on a perfect track)",
    "y_base": "Lateral displacement of the mount (0: rigid vehicle on a perfect track)",
    "z_irr_left": "Left rail height under the leading wheelset (0: perfect track)",
    "z_irr_right": "Right rail height under the leading wheelset (0: perfect track)",
}
VEHICLE_RIGID = tuple(replace(p, description=_RIGID.get(p.name, p.description))
                      for p in VEHICLE_TRACK)

OSCILLATOR_MASS = (
    Port("Fc", "input", "N", "Coupling force acting on mass 1", start=0.0),
    Port("x1", "output", "m", "Displacement of mass 1"),
    Port("v1", "output", "m/s", "Velocity of mass 1"),
)

OSCILLATOR_COUPLING = (
    Port("x1", "input", "m", "Displacement of mass 1", start=0.1),
    Port("v1", "input", "m/s", "Velocity of mass 1", start=0.0),
    Port("Fc", "output", "N", "Coupling force on mass 1: kc (x2 - x1) + cc (v2 - v1)",
         depends=("x1", "v1")),
)

CATENARY = (
    Port("x_pantograph", "input", "m", "Pantograph position along the track, from the first "
         "support of the modelled line", start=0.0),
    Port("z_head", "input", "m", "Absolute height of the pantograph head (collector strip) "
         "above top of rail", start=0.0),
    Port("v_head", "input", "m/s", "Vertical velocity of the head (accepted; the "
         "spring-only contact does not use it)", start=0.0),
    Port("y_head", "input", "m", "Lateral position of the strip centre", start=0.0),
    Port("F_static", "input", "N", "Static uplift force of the pantograph (initialization "
         "only)", start=0.0, min=0.0),
    Port("F_contact", "output", "N", "Contact force magnitude >= 0 (the wire pushes the head "
         "down); 0 on loss of contact"),
    Port("z_wire", "output", "m", "Contact-wire height at the contact point"),
    Port("y_contact", "output", "m", "Lateral contact position on the strip (wire stagger "
         "position minus y_head)"),
    Port("z_head_eq", "output", "m", "Head height of the static equilibrium under F_static "
         "(initialization)", init_depends=("x_pantograph", "F_static")),
    Port("uplift_support_1", "output", "m", "Steady-arm uplift at the first support of the "
         "analysis section (two central spans; support 4 at 240 m for 10 spans)"),
    Port("uplift_support_2", "output", "m", "Steady-arm uplift at the middle support of the "
         "analysis section (support 5 at 300 m for 10 spans)"),
    Port("uplift_support_3", "output", "m", "Steady-arm uplift at the last support of the "
         "analysis section (support 6 at 360 m for 10 spans)"),
    Port("uplift_max_analysis", "output", "m", "Largest of the three steady-arm uplifts of "
         "the analysis section at this instant"),
)

_PANTOGRAPH_AXES = {"x": "+x direction of travel", "y": "+y lateral (left)", "z": "+z up"}


def _pantograph_rows(model: str) -> tuple:
    """(name, causality, unit, description, start) rows; ``model`` is "mb" or "lumped"
    (only the descriptions differ)."""
    mb = model == "mb"
    aero_note = ("applied at the member midpoint (head, wings: at the strip)" if mb else
                 "ignored by the lumped model (uses F_aero_z)")
    return (
        ("F_contact", "input", "N",
         "Contact force magnitude (>= 0): the wire pushes the head down", 0.0),
        ("z_base", "input", "m",
         "Height of the frame mount above top of rail (moves with the roof)", 3.9),
        ("phi_base", "input", "rad", "Roll tilt of the car body at the mount (about +x)", 0.0),
        ("y_base", "input", "m", "Lateral displacement of the mount", 0.0),
        ("F_em_x", "input", "N", "Electromagnetic force on the strip, +x"
         + ("" if mb else " (ignored by the lumped model)"), 0.0),
        ("F_em_y", "input", "N", "Electromagnetic force on the strip, +y (ignored: vertical / "
         "planar x-z model)", 0.0),
        ("F_em_z", "input", "N", "Electromagnetic force on the strip, +z", 0.0),
        *((f"F_aero_{ax}_{c}", "input", "N",
           f"Aerodynamic force on the {c.replace('_', ' ')}, {_PANTOGRAPH_AXES[ax]}; "
           + ("ignored (planar x-z model)" if (ax == "y" and mb) else aero_note), 0.0)
          for c in COMPONENTS for ax in "xyz"),
        ("F_aero_z", "input", "N", "Equivalent aerodynamic uplift at the head"
         + (" (ignored by the multibody model: it uses the per-component forces)" if mb
            else " (applied at the head)"), 0.0),
        ("z_head_eq", "input", "m",
         "Initialization only: head height of the static equilibrium on the wire "
         "(<= 0: default working height)", 0.0),
        ("z_head", "output", "m", "Height of the contact strip above top of rail", 0.0),
        ("v_head", "output", "m/s", "Vertical velocity of the contact strip", 0.0),
        ("y_head", "output", "m", "Lateral position of the strip centre (mount rotated by "
         "phi_base)", 0.0),
        ("F_static", "output", "N", "Static uplift force (constant; initialization port)", 0.0),
    )


# declared lower bounds of inputs: F_contact is a magnitude (check_inputs refuses < 0; a master
# keeps what it extrapolates inside the declared range)
INPUT_MINIMA = {"F_contact": 0.0}


# inputs of each output in initialization mode (initialize: the head is placed at z_head_eq on
# the mount at z_base, rolled by phi_base; F_static is a parameter): not F_contact, so a master
# ordering initialization by these sees no loop through the catenary's z_head_eq
_PLACED = ("z_head_eq", "z_base", "phi_base")
INIT_DEPENDS = {"z_head": _PLACED, "v_head": _PLACED, "y_head": _PLACED + ("y_base",),
                "F_static": ()}


def pantograph(model: str) -> tuple[Port, ...]:
    """The pantograph's ports (``model``: "mb" or "lumped"; same names, units and order)."""
    return tuple(Port(n, c, u, d, start=st, min=INPUT_MINIMA.get(n),
                      init_depends=INIT_DEPENDS.get(n))
                 for n, c, u, d, st in _pantograph_rows(model))

#: what the catenary computes from its parameters, for the post-processing (the native FMU
#: declares the same names): the analysis section is the two central spans
CATENARY_CALCULATED = (
    Calculated("analysis_section_start", "Start of the analysis section: first of the three "
               "monitored supports (240 m for 10 spans)", "m"),
    Calculated("analysis_section_end", "End of the analysis section: last of the three "
               "monitored supports (360 m for 10 spans)", "m"),
    Calculated("span_length_effective", "Span length of the model", "m"),
    Calculated("n_spans_effective", "Number of spans of the model", kind="Integer"),
)



def _second(port: Port) -> Port:
    """``port`` of the second pantograph: the name suffixed ``_2``, the description prefixed."""
    return Port(port.name + "_2", port.causality, port.unit,
                "Second pantograph: " + port.description[0].lower() + port.description[1:],
                start=port.start, min=port.min)


def _coupled(port: Port) -> Port:
    """An output of CATENARY_2P: in initialization it depends on both pantographs' inputs
    (one static equilibrium of the line under both static forces)."""
    if port.init_depends is None:
        return port
    deps = port.init_depends + tuple(d + "_2" for d in port.init_depends)
    return replace(port, init_depends=deps)


#: two pantographs on one catenary (FMU catenary_2p): the first keeps the single-pantograph
#: ports (CATENARY), the second has the contact ports suffixed ``_2``, appended
CATENARY_2P = tuple(_coupled(p) for p in CATENARY) + tuple(
    replace(_second(p), init_depends=_coupled(p).init_depends) for p in CATENARY
    if not p.name.startswith("uplift"))
