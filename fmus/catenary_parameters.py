"""The one parameter table of the catenary: the native FMUs `catenary` / `catenary_2p`
(fmus/native_fmu/catenary_fmu.c), the in-process cores (`core = "catenary"`, fmus/catenary.py;
`core = "catenary_2p"`) and the co-rotational FMU `catenary_corotational` take their parameters
(names, types, units, EN 50318:2002 defaults, ranges, descriptions) from PARAMETERS here, so that
the same ``parameters = {...}`` means the same thing in each of them.

- The C glue includes fmus/native_fmu/catenary_fmu_params.h, written from this table by
  ``python -m fmus.catenary_parameters`` (a test checks it is up to date): its parameter
  variables, their value-reference enum (``VR_<NAME>``) and KEY_TO_PARAM, the correspondence of
  the core's data-file keys to the parameters that its error messages name.
- The Python cores read a data file (built-in EN 50318:2002 one, or ``config_file``);
  ``data_file_overrides`` turns the parameters into that file's keys with the same
  correspondence (KEY_TO_PARAM below), so the core is given the same values as the C glue gives
  the C core.

No physics and no FMI here: names, units, defaults and keys. No import of the build tools
either: the co-rotational FMU (Python inside) carries this file.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

HEADER = Path(__file__).resolve().parent / "native_fmu" / "catenary_fmu_params.h"
N_DROPPER_POSITIONS = 16          # dropper_position_1..16; the first n_droppers are used
DROPPER_KEY = "dropper_positions_m"


@dataclass(frozen=True)
class CatenaryParameter:
    """One parameter: ``key`` is its data-file key (dotted below [catenary]); None: none."""

    name: str
    default: float | int | str
    unit: str
    key: str | None
    description: str
    min: int | None = None         # Integer parameters: declared range
    max: int | None = None

    @property
    def kind(self) -> str:
        return {int: "Integer", float: "Real", str: "String"}[type(self.default)]


P = CatenaryParameter
# Order = value-reference order of the native FMU (append-only).
PARAMETERS: tuple[CatenaryParameter, ...] = (
    P("config_file", "", "", None,
      "Catenary data file (TOML, section [catenary]) whose values the parameters left at their "
      "default take; empty: the built-in EN 50318:2002 file (the defaults below). The native "
      "FMU reads no file: it must be empty there"),
    P("n_spans", 10, "", "n_spans", "Number of spans [SEED]", 1, 10000),
    P("k_contact", 50000.0, "N/m", "contact_stiffness_N_per_m",
      "Penalty contact stiffness [CODE]"),
    P("formulation", "linear", "", "numerics.formulation",
      "'linear' (constant tension, small slopes) or 'corotational' (large rotations, axial "
      "stiffness: the in-process core and the FMU catenary_corotational; the native FMU is "
      "linear only)"),
    P("dt_internal", 0.0, "s", "numerics.time_step_s",
      "Largest internal time step; a longer communication step is split, inputs interpolated "
      "linearly (0: one step per communication step) [NUM]"),
    P("element_length", 0.5, "m", "numerics.element_length_m",
      "Target beam element length (nodes also at every dropper and support) [NUM]"),
    P("span_length", 60.0, "m", "span_length_m", "Span length [SEED]"),
    P("encumbrance", 1.2, "m", "encumbrance_m",
      "System height at the supports (messenger above contact wire) [SEED]"),
    P("stagger", 0.2, "m", "stagger_m",
      "Stagger: +/- alternating at successive supports, linear in between [SEED]"),
    P("contact_wire_height", 5.3, "m", "contact_wire_height_m",
      "Contact-wire height at the supports above top of rail [TYP]"),
    P("presag", 0.0, "m", "presag_m",
      "Mid-span pre-sag of the contact wire, parabolic over each span [INF]"),
    P("n_droppers", 9, "", DROPPER_KEY,
      "Number of droppers per span (dropper_position_1..n_droppers) [SEED]", 1,
      N_DROPPER_POSITIONS),
    *(P(f"dropper_position_{i}", x, "m", DROPPER_KEY,
        f"Position of dropper {i} from its span's first support (used if i <= n_droppers) "
        "[CODE]")
      for i, x in enumerate((5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0)
                            + (0.0,) * (N_DROPPER_POSITIONS - 9), start=1)),
    P("dropper_stiffness", 100000.0, "N/m", "dropper_stiffness_tension_N_per_m",
      "Dropper stiffness in tension; zero in compression [CODE]"),
    P("dropper_clamp_mass_messenger", 0.0, "kg", "dropper_clamp_mass_messenger_kg",
      "Dropper clamp mass on the messenger [INF]"),
    P("dropper_clamp_mass_contact", 0.0, "kg", "dropper_clamp_mass_contact_kg",
      "Dropper clamp mass on the contact wire [INF]"),
    P("dropper_linear_mass", 0.0, "kg/m", "dropper_linear_mass_kg_per_m",
      "Dropper linear mass [INF]"),
    P("steady_arm_mass", 1.0, "kg", "steady_arm_mass_kg", "Steady-arm mass [TYP]"),
    P("steady_arm_stiffness", 300.0, "N/m", "steady_arm_vertical_stiffness_N_per_m",
      "Steady-arm vertical stiffness [CODE]"),
    P("messenger_support", "rigid", "", "messenger_support",
      "Messenger at the supports: 'rigid' (fixed to the poles) [SEED] or 'spring'"),
    P("messenger_support_stiffness", 50000.0, "N/m", "messenger_support_stiffness_N_per_m",
      "Messenger support stiffness (messenger_support = 'spring') [CODE]"),
    P("rayleigh_alpha", 0.0125, "1/s", "rayleigh_alpha_per_s",
      "Rayleigh damping C = alpha M + beta K: alpha [TYP]"),
    P("rayleigh_beta", 0.0001, "s", "rayleigh_beta_s", "Rayleigh damping: beta [TYP]"),
    P("gravity", 9.81, "m/s2", "gravity_m_per_s2", "Gravitational acceleration [TYP]"),
    P("contact_wire_tension", 20000.0, "N", "contact_wire.tension_N",
      "Contact-wire tension [SEED]"),
    P("contact_wire_linear_mass", 1.35, "kg/m", "contact_wire.linear_mass_kg_per_m",
      "Contact-wire linear mass [CODE]"),
    P("contact_wire_bending_stiffness", 195.0, "N.m2", "contact_wire.bending_stiffness_Nm2",
      "Contact-wire bending stiffness EI [CODE]"),
    P("messenger_wire_tension", 16000.0, "N", "messenger_wire.tension_N",
      "Messenger-wire tension [SEED]"),
    P("messenger_wire_linear_mass", 1.07, "kg/m", "messenger_wire.linear_mass_kg_per_m",
      "Messenger-wire linear mass [CODE]"),
    P("messenger_wire_bending_stiffness", 131.7, "N.m2", "messenger_wire.bending_stiffness_Nm2",
      "Messenger-wire bending stiffness EI [CODE]"),
)
del P
BY_NAME = {p.name: p for p in PARAMETERS}


def _core_key(key: str) -> str:
    """The key the core names in its messages: the data-file key, [numerics] keys bare."""
    return key.removeprefix("numerics.")


# core key (as its messages name it) -> parameter name(s): the C glue's KEY_TO_PARAM
KEY_TO_PARAM: dict[str, str] = {}
for _p in PARAMETERS:
    if _p.key is not None and _core_key(_p.key) not in KEY_TO_PARAM:
        KEY_TO_PARAM[_core_key(_p.key)] = ("dropper_position_i / n_droppers"
                                           if _p.key == DROPPER_KEY else _p.name)
del _p


def spec_parameters(defaults: dict | None = None):
    """The table as fmus.slave_base.Parameter entries (``defaults``: name -> another default,
    e.g. the co-rotational FMU's formulation)."""
    from .slave_base import Parameter
    defaults = defaults or {}
    unknown = sorted(set(defaults) - set(BY_NAME))
    if unknown:
        raise ValueError(f"catenary parameter table: no parameter {unknown}")
    return tuple(Parameter(p.name, defaults.get(p.name, p.default), p.description, p.unit)
                 for p in PARAMETERS)


def data_file_overrides(params, defaults: dict | None = None) -> dict:
    """The parameters not at their default as data-file overrides (keys of KEY_TO_PARAM's
    correspondence); a parameter at its default takes the data file's value (the default itself
    with the built-in file). The dropper positions: ``dropper_positions_m`` = the first
    n_droppers of dropper_position_1..16 when any of them or n_droppers is not at its default.
    A value of the wrong type or out of its range is a ValueError naming the parameter."""
    defaults = {p.name: p.default for p in PARAMETERS} | (defaults or {})
    ov: dict = {}
    droppers_changed = False
    for p in PARAMETERS:
        value = params.get(p.name, defaults[p.name])
        value = _checked(p, value)
        if value == defaults[p.name]:
            continue
        if p.key == DROPPER_KEY:
            droppers_changed = True
        elif p.key is not None:
            ov[p.key] = value
    if droppers_changed:
        n = _checked(BY_NAME["n_droppers"], params.get("n_droppers", defaults["n_droppers"]))
        ov[DROPPER_KEY] = [float(params.get(f"dropper_position_{i}",
                                            defaults[f"dropper_position_{i}"]))
                           for i in range(1, n + 1)]
    return ov


def _checked(p: CatenaryParameter, value):
    if p.kind == "Integer":
        if isinstance(value, bool) or not isinstance(value, int) and not (
                isinstance(value, float) and value.is_integer()):
            raise ValueError(f"parameter '{p.name}' = {value!r}: an integer is required")
        value = int(value)
        if not p.min <= value <= p.max:
            raise ValueError(f"parameter '{p.name}' = {value} is outside [{p.min}, {p.max}]")
        return value
    if p.kind == "Real":
        if isinstance(value, (bool, str)):
            raise ValueError(f"parameter '{p.name}' = {value!r}: a number in {p.unit} is "
                             "required")
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"parameter '{p.name}' = {value!r}: a string is required")
    return value


def parameter_of_message(message: str) -> str | None:
    """The parameter a core message names (the longest quoted core key in it), as the C glue
    does with KEY_TO_PARAM; None if it names none."""
    best = None
    for key, name in KEY_TO_PARAM.items():
        for quoted in (f"'{key}", f"'numerics.{key}", f"'catenary.{key}",
                       f"'catenary.numerics.{key}"):
            if quoted in message and (best is None or len(quoted) > best[0]):
                best = (len(quoted), name)
    return best[1] if best else None


# -- the C header ---------------------------------------------------------------------------------

def _c_string(s: str) -> str:
    if not s.isascii() or '"' in s or "\\" in s:
        raise ValueError(f"catenary parameter table: {s!r} is not a plain ASCII C string")
    return f'"{s}"'


def _c_number(x: float) -> str:
    return repr(float(x))


def c_header() -> str:
    """fmus/native_fmu/catenary_fmu_params.h: the parameter block of the glue's enum and
    variable table, and KEY_TO_PARAM (the glue defines PREAL, PINT, PSTR)."""
    lines = ["/* Generated by `python -m fmus.catenary_parameters` from "
             "fmus/catenary_parameters.py",
             " * (the one parameter table of the catenary): do not edit;",
             " * tests/compliance/test_catenary_parameter_table.py checks it. */",
             "#ifndef CATENARY_FMU_PARAMS_H", "#define CATENARY_FMU_PARAMS_H", "",
             f"#define PC_CATENARY_N_PARAMETERS {len(PARAMETERS)}",
             f"#define PC_CATENARY_N_DROPPER_POSITIONS {N_DROPPER_POSITIONS}", "",
             "/* value references of the parameters, in table order */",
             "#define PC_CATENARY_PARAMETER_ENUM \\"]
    lines += [f"    VR_{p.name.upper()}, \\" for p in PARAMETERS]
    lines[-1] = lines[-1][:-3]
    lines += ["", "/* their variables: PREAL(name, unit, start, description), PINT(name, start, "
              "min, max, description),", " * PSTR(name, start, description) */",
              "#define PC_CATENARY_PARAMETER_VARS \\"]
    for p in PARAMETERS:
        name, desc = _c_string(p.name), _c_string(p.description)
        if p.kind == "Real":
            entry = f"PREAL({name}, {_c_string(p.unit)}, {_c_number(p.default)}, {desc})"
        elif p.kind == "Integer":
            entry = f"PINT({name}, {p.default}, {p.min}, {p.max}, {desc})"
        else:
            entry = f"PSTR({name}, {_c_string(p.default)}, {desc})"
        lines.append(f"    [VR_{p.name.upper()}] = {entry}, \\")
    lines[-1] = lines[-1][:-3]
    lines += ["", "/* core key (as the core's messages name it) -> parameter */",
              "#define PC_CATENARY_KEY_TO_PARAM \\"]
    lines += [f"    {{{_c_string(k)}, {_c_string(v)}}}, \\" for k, v in KEY_TO_PARAM.items()]
    lines[-1] = lines[-1][:-3]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args not in ([], ["--check"]):
        print("usage: python -m fmus.catenary_parameters [--check]", file=sys.stderr)
        return 2
    text = c_header()
    if args == ["--check"]:
        if not HEADER.is_file() or HEADER.read_text() != text:
            print(f"{HEADER} is not the table's: run python -m fmus.catenary_parameters",
                  file=sys.stderr)
            return 1
        return 0
    HEADER.write_text(text)
    print(f"wrote {HEADER}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
