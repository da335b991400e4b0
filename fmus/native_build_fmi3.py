"""FMI 3.0 builds of the native FMUs: the same glue and C core as the FMI 2.0 build
(fmus/native_build.py), with fmus/native_fmu/fmi3_cs.c, the FMI 3.0 co-simulation side over the
FMI 2.0 framework, compiled into the same library.

    python -m fmus.native_build_fmi3 OUT_DIR [catenary ...]

writes ``OUT_DIR/<name>_fmi3.fmu`` for this machine (gcc or $CC; ``binaries/x86_64-linux`` on
Linux). The modelDescription.xml is the FMI 2.0 one, read from the same variable table and
written as FMI 3.0: Real -> Float64, Integer -> Int32, Boolean, String (start values as FMI 3.0
writes them), the independent variable ``time`` (value reference = number of table variables),
ModelStructure by value reference.
"""
from __future__ import annotations

import hashlib
import platform
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

from lxml import etree

from . import native_build as nb

FMI3_FMUS = {"catenary_fmi3": "catenary"}   # project FMU (fmus/build/<key>.fmu) -> native FMU
FMI3_HEADERS = nb.ROOT / "fmus" / "native" / "fmi3"
FMI3_SHELL = nb.FRAMEWORK_DIR / "fmi3_cs.c"
TYPE3 = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def fmi3_platform() -> str:
    machine = {"AMD64": "x86_64", "arm64": "aarch64"}.get(platform.machine(), platform.machine())
    system = {"Darwin": "darwin", "Windows": "windows"}.get(platform.system(), "linux")
    return f"{machine}-{system}"


def _sources(fmu: nb.NativeFmu) -> list[Path]:
    framework, glue, *core = fmu.sources()
    return [framework, FMI3_SHELL, glue, *core]


def instantiation_token(fmu: nb.NativeFmu) -> str:
    """From everything compiled (the FMI 2.0 build's GUID inputs, the FMI 3.0 shell, headers)."""
    h = hashlib.sha256(nb.content_guid(fmu).encode() + b"\0fmi3\0")
    for f in [FMI3_SHELL] + sorted(FMI3_HEADERS.glob("*.h")):
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


def compile_fmi3(fmu: nb.NativeFmu, out: Path, token: str, cc: str | None = None) -> Path:
    """The library for this machine: $CC, else gcc, else zig's clang (package ziglang)."""
    import os
    import shutil
    cc = cc or os.environ.get("CC")
    compiler = [cc] if cc else ["gcc"] if shutil.which("gcc") else \
        [*nb.zig_command(), "cc"] if nb.zig_command() else ["gcc"]
    cc = " ".join(compiler[-2:])
    includes = fmu.includes() + [FMI3_HEADERS]
    cmd = [*compiler, *nb.COMMON_FLAGS, "-fPIC", "-shared", *nb._defines(token),
           *[f"-I{d}" for d in includes], "-o", str(out), *[str(s) for s in _sources(fmu)],
           "-lm"]
    nb._run(cmd, f"native FMU {fmu.name} (FMI 3.0, host, {cc})")
    return out


def model_description_fmi3(table: nb.ModelTable) -> bytes:
    """The FMI 2.0 modelDescription of the table (checked there), written as FMI 3.0."""
    md2 = etree.fromstring(nb.model_description(table))
    root = etree.Element("fmiModelDescription", fmiVersion="3.0", modelName=table.identifier,
                         instantiationToken=table.guid, description=table.description,
                         author="pcosim developers", version=table.version,
                         generationTool="pcosim native build (FMI 3.0)",
                         variableNamingConvention="flat")
    etree.SubElement(root, "CoSimulation", modelIdentifier=table.identifier,
                     canHandleVariableCommunicationStepSize="true",
                     canGetAndSetFMUState="true", canSerializeFMUState="true",
                     hasEventMode="false", canReturnEarlyAfterIntermediateUpdate="false",
                     providesIntermediateUpdate="false", needsExecutionTool="false",
                     canBeInstantiatedOnlyOncePerProcess="false",
                     providesDirectionalDerivative="true" if table.step_jacobian else "false")
    for tag in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        el = md2.find(tag)
        if el is not None:
            root.append(el)
    mv = etree.SubElement(root, "ModelVariables")
    n = len(table.variables)
    etree.SubElement(mv, "Float64", name="time", valueReference=str(n),
                     causality="independent", variability="continuous", unit="s",
                     description="Simulation time")
    for vr, (v, sv) in enumerate(zip(table.variables, md2.find("ModelVariables"))):
        typed = sv[0]
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality, "variability": sv.get("variability")}
        if sv.get("initial"):
            attrs["initial"] = sv.get("initial")
        for key in ("unit", "min", "max"):
            if typed.get(key) is not None:
                attrs[key] = typed.get(key)
        start = typed.get("start")
        if start is not None and v.type != "String":
            attrs["start"] = start
        el = etree.SubElement(mv, TYPE3[v.type], **attrs)
        if start is not None and v.type == "String":   # FMI 3.0: <Start value=.../>
            etree.SubElement(el, "Start", value=start)
    ms = etree.SubElement(root, "ModelStructure")
    vr_of = {v.name: vr for vr, v in enumerate(table.variables)}

    def deps(text):
        return " ".join(str(vr_of[d]) for d in sorted(text.split(), key=vr_of.get))
    for v in table.variables:
        if v.causality == "output":
            attrs = {"valueReference": str(vr_of[v.name])}
            if v.depends is not None:
                attrs["dependencies"] = deps(v.depends)
            etree.SubElement(ms, "Output", **attrs)
    for v in table.variables:
        if v.causality in ("output", "calculatedParameter"):
            attrs = {"valueReference": str(vr_of[v.name])}
            if v.initial_depends is not None:
                attrs["dependencies"] = deps(v.initial_depends)
            etree.SubElement(ms, "InitialUnknown", **attrs)
    if table.step_jacobian:          # the marker of the step semantics (fmus/README.md)
        ann = etree.SubElement(etree.SubElement(root, "Annotations"), "Annotation",
                               type=nb.STEP_JACOBIAN_TOOL)
        etree.SubElement(ann, "InterfaceJacobian", semantics="step")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _token_of(fmu: Path) -> str | None:
    try:
        with zipfile.ZipFile(fmu) as zf:
            return etree.fromstring(zf.read("modelDescription.xml")).get("instantiationToken")
    except (OSError, KeyError, zipfile.BadZipFile, etree.XMLSyntaxError):
        return None


def build_fmi3_fmu(name: str, out_dir: str | Path) -> Path:
    """``out_dir/<name>_fmi3.fmu``: the native FMU ``name`` as FMI 3.0, for this machine."""
    if name not in nb.NATIVE_FMUS:
        raise nb.NativeBuildError(f"no native FMU '{name}' (known: "
                                  f"{', '.join(sorted(nb.NATIVE_FMUS))})")
    fmu = nb.NATIVE_FMUS[name]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    token = instantiation_token(fmu)
    suffix = {"windows": ".dll", "darwin": ".dylib"}.get(fmi3_platform().split("-")[1], ".so")
    target = out_dir / f"{name}_fmi3.fmu"
    if _token_of(target) == token:   # built from these very sources already
        return target
    with tempfile.TemporaryDirectory() as tmp:
        lib = compile_fmi3(fmu, Path(tmp) / f"{name}{suffix}", token)
        table = nb.read_table(lib)
        md = model_description_fmi3(table)
        partial = target.with_name(f".{target.name}.partial")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", md)
            zf.write(lib, f"binaries/{fmi3_platform()}/{table.identifier}{suffix}")
        from fmpy.validation import validate_fmu
        problems = validate_fmu(str(partial))
        if problems:
            partial.unlink()
            raise nb.NativeBuildError(f"native FMU {name} (FMI 3.0): fmpy finds "
                                      f"{'; '.join(map(str, problems[:5]))}")
        partial.replace(target)
    return target


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args:
        print(__doc__.strip().splitlines()[3].strip(), file=sys.stderr)
        return 2
    try:
        for name in args[1:] or ["catenary"]:
            print(f"built {build_fmi3_fmu(name, args[0])}")
    except nb.NativeBuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
