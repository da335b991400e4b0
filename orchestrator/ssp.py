"""SSP 1.0 packages (.ssp with SystemStructure.ssd): import and export.

Parsed and written with lxml and validated against the SSP 1.0 XSDs that ship with fmpy.
Export copies each component's FMU into ``resources/`` and writes parameter values inline
(ssd:ParameterBindings/ssd:ParameterValues/ssv:ParameterSet), the start and stop time in
ssd:DefaultExperiment, and the master-algorithm settings in an annotation of type
``org.pcosim.algorithm`` (other tools ignore it; libcosim is given the step on its own API),
with the stop condition (``simulation.stop_when``) as a ``StopWhen`` child of it.
"""
from __future__ import annotations

import zipfile
from dataclasses import replace
from pathlib import Path

from lxml import etree

from .errors import FmuFileError, ScenarioError
from .fmu_files import extract_archive, parse_xml_safely
from .system import (Algorithm, Component, Connection, Iteration, Rejection, Simulation,
                     SystemDescription)

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
ANNOTATION = "org.pcosim.algorithm"
COMPONENT_ANNOTATION = "org.pcosim.component"   # multi-rate step multiple of a component


def _schema_dir() -> Path:
    import fmpy
    return Path(fmpy.__file__).parent / "ssp" / "schema"


_SCHEMA = None


def ssd_schema() -> etree.XMLSchema:
    global _SCHEMA
    if _SCHEMA is None:
        parser = etree.XMLParser(resolve_entities=False, no_network=True)
        doc = etree.parse(str(_schema_dir() / "SystemStructureDescription.xsd"), parser)
        _SCHEMA = etree.XMLSchema(doc)
    return _SCHEMA


def validate_ssd(root: etree._Element, where: str) -> None:
    schema = ssd_schema()
    if not schema.validate(root.getroottree()):
        errors = "; ".join(f"line {e.line}: {e.message}" for e in list(schema.error_log)[:5])
        raise ScenarioError(f"{where}: SystemStructure.ssd does not validate against SSP 1.0: "
                            f"{errors}")


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _typed_value(parent, value) -> None:
    if isinstance(value, bool):
        etree.SubElement(parent, _q("ssv", "Boolean"), value=str(value).lower())
    elif isinstance(value, int):
        etree.SubElement(parent, _q("ssv", "Integer"), value=str(value))
    elif isinstance(value, float):
        etree.SubElement(parent, _q("ssv", "Real"), value=repr(value))
    else:
        etree.SubElement(parent, _q("ssv", "String"), value=str(value))


def export_ssp(system: SystemDescription, out: str | Path) -> Path:
    """Write ``system`` as an SSP 1.0 package. Components must be FMUs (not in-process cores)."""
    from .slaves import FmuSlave
    out = Path(out)
    root = etree.Element(_q("ssd", "SystemStructureDescription"), nsmap=NS, version="1.0",
                         name=system.name)
    sysel = etree.SubElement(root, _q("ssd", "System"), name=system.name)
    elements = etree.SubElement(sysel, _q("ssd", "Elements"))
    used: dict[str, set[str]] = {c.name: set() for c in system.components}
    for c in system.connections:
        used[c.src].add(c.src_var)
        used[c.dst].add(c.dst_var)
    resources: dict[str, Path] = {}
    for comp in system.components:
        if comp.fmu is None:
            raise ScenarioError(f"{system.source}: component '{comp.name}' is an in-process core; "
                                "SSP export needs FMUs (use fmu = ... in the scenario)")
        fmu_path = Path(comp.fmu)
        if not fmu_path.is_file():
            from .execution import open_slave
            open_slave(comp).terminate()  # builds a missing project FMU
        res_name = f"resources/{fmu_path.name}"
        resources[res_name] = fmu_path
        slave = FmuSlave(comp.name, fmu_path)
        el = etree.SubElement(elements, _q("ssd", "Component"), name=comp.name,
                              type="application/x-fmu-sharedlibrary", source=res_name)
        conns = etree.SubElement(el, _q("ssd", "Connectors"))
        for name, v in slave.variables.items():
            if v.causality not in ("input", "output", "parameter"):
                continue
            kind = v.causality
            ce = etree.SubElement(conns, _q("ssd", "Connector"), name=name, kind=kind)
            attrs = {"unit": v.unit} if v.type == "Real" and v.unit else {}
            etree.SubElement(ce, _q("ssc", v.type), **attrs)
        if comp.parameters:
            pb = etree.SubElement(el, _q("ssd", "ParameterBindings"))
            binding = etree.SubElement(pb, _q("ssd", "ParameterBinding"))
            pv = etree.SubElement(binding, _q("ssd", "ParameterValues"))
            pset = etree.SubElement(pv, _q("ssv", "ParameterSet"), version="1.0",
                                    name=f"{comp.name}_parameters")
            params = etree.SubElement(pset, _q("ssv", "Parameters"))
            for pname, value in comp.parameters.items():
                pe = etree.SubElement(params, _q("ssv", "Parameter"), name=pname)
                vtype = slave.variables[pname].type if pname in slave.variables else None
                if vtype == "Real":
                    value = float(value)
                _typed_value(pe, value)
        if comp.step_multiple > 1:
            anns = etree.SubElement(el, _q("ssd", "Annotations"))
            ann = etree.SubElement(anns, _q("ssc", "Annotation"), type=COMPONENT_ANNOTATION)
            etree.SubElement(ann, "Component", stepMultiple=str(comp.step_multiple))
    connections = etree.SubElement(sysel, _q("ssd", "Connections"))
    for c in system.connections:
        etree.SubElement(connections, _q("ssd", "Connection"), startElement=c.src,
                         startConnector=c.src_var, endElement=c.dst, endConnector=c.dst_var)
    sim, alg = system.simulation, system.algorithm
    de = etree.SubElement(root, _q("ssd", "DefaultExperiment"), startTime=repr(sim.start_time),
                          stopTime=repr(sim.stop_time))
    ann = etree.SubElement(etree.SubElement(de, _q("ssd", "Annotations")), _q("ssc", "Annotation"),
                           type=ANNOTATION)
    alg_el = etree.SubElement(ann, "Algorithm", name=alg.name, stepSize=repr(sim.dt),
                     extrapolation=str(alg.extrapolation), order=" ".join(alg.order),
                     rejection=str(alg.rejection.enabled).lower(),
                     rejectionRtol=repr(alg.rejection.rtol), rejectionAtol=repr(alg.rejection.atol),
                     maxHalvings=str(alg.rejection.max_halvings),
                     iteration=str(alg.iteration.enabled).lower(),
                     feedthrough=str(alg.feedthrough).lower(),
                     dtFromTimePoints=str(alg.dt_from_time_points).lower(),
                     maxIterations=str(alg.iteration.max_iterations))
    if sim.stop_variable:   # simulation.stop_when (libcosim ignores it and runs to stopTime)
        side = ("above", sim.stop_above) if sim.stop_above is not None else ("below",
                                                                             sim.stop_below)
        etree.SubElement(alg_el, "StopWhen", variable=sim.stop_variable,
                         **{side[0]: repr(side[1])})
    validate_ssd(root, str(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(out.name + ".partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd",
                    etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True))
        for arc, path in resources.items():
            zf.write(path, arc)
    partial.replace(out)
    return out


def _value(el) -> object:
    for tag, conv in (("Real", float), ("Integer", int), ("Boolean", lambda s: s == "true"),
                      ("String", str)):
        child = el.find(_q("ssv", tag))
        if child is not None:
            return conv(child.get("value"))
    raise ScenarioError(f"parameter {el.get('name')}: no typed value")


def _float_or_none(text):
    return None if text is None else float(text)


def load_ssp(path: str | Path) -> SystemDescription:
    """Read an SSP package (or a folder with SystemStructure.ssd) into a SystemDescription."""
    path = Path(path)
    if path.is_dir():
        folder = path
        data = (folder / "SystemStructure.ssd").read_bytes()
    else:
        try:
            folder = extract_archive(path, "SystemStructure.ssd", "SSP")
        except FmuFileError as exc:
            raise ScenarioError(str(exc)) from None
        data = (folder / "SystemStructure.ssd").read_bytes()
    try:
        root = parse_xml_safely(data, f"{path}!SystemStructure.ssd")
    except FmuFileError as exc:
        raise ScenarioError(str(exc)) from None
    validate_ssd(root, str(path))
    sysel = root.find(_q("ssd", "System"))
    comps = []
    for el in sysel.iterfind(f"{_q('ssd', 'Elements')}/{_q('ssd', 'Component')}"):
        params = {}
        for p in el.iterfind(".//" + _q("ssv", "Parameter")):
            params[p.get("name")] = _value(p)
        src = el.get("source")
        fmu = (folder / src).resolve()
        if folder.resolve() not in fmu.parents:
            raise ScenarioError(f"{path}: component '{el.get('name')}' source '{src}' points "
                                "outside the package")
        multiple = 1
        for ann in el.iterfind(f"{_q('ssd', 'Annotations')}/{_q('ssc', 'Annotation')}"):
            if ann.get("type") == COMPONENT_ANNOTATION and ann.find("Component") is not None:
                multiple = int(ann.find("Component").get("stepMultiple", 1))
        comps.append(Component(name=el.get("name"), fmu=fmu, parameters=params,
                               step_multiple=multiple))
    conns = tuple(Connection(c.get("startElement"), c.get("startConnector"),
                             c.get("endElement"), c.get("endConnector"))
                  for c in sysel.iterfind(f"{_q('ssd', 'Connections')}/{_q('ssd', 'Connection')}"))
    sim = Simulation()
    alg = Algorithm()
    de = root.find(_q("ssd", "DefaultExperiment"))
    if de is not None:
        start = float(de.get("startTime", 0.0))
        stop = float(de.get("stopTime", start + 1.0))
        sim = Simulation(start_time=start, stop_time=stop)
        for ann in de.iterfind(f".//{_q('ssc', 'Annotation')}"):
            if ann.get("type") == ANNOTATION:
                a = ann.find("Algorithm")
                sim = Simulation(start_time=start, stop_time=stop, dt=float(a.get("stepSize")))
                alg = Algorithm(
                    name=a.get("name"), order=tuple(a.get("order", "").split()),
                    extrapolation=int(a.get("extrapolation", 0)),
                    feedthrough=a.get("feedthrough", "true") == "true",
                    dt_from_time_points=a.get("dtFromTimePoints", "false") == "true",
                    rejection=Rejection(enabled=a.get("rejection") == "true",
                                        rtol=float(a.get("rejectionRtol", 1e-3)),
                                        atol=float(a.get("rejectionAtol", 1e-6)),
                                        max_halvings=int(a.get("maxHalvings", 6))),
                    iteration=Iteration(enabled=a.get("iteration") == "true",
                                        max_iterations=int(a.get("maxIterations", 10))))
                stop = a.find("StopWhen")
                if stop is not None:
                    sim = replace(sim, stop_variable=stop.get("variable", ""),
                                  stop_above=_float_or_none(stop.get("above")),
                                  stop_below=_float_or_none(stop.get("below")))
    return SystemDescription(name=root.get("name", path.stem), components=tuple(comps),
                             connections=conns, simulation=sim, algorithm=alg, source=str(path))
