"""Build the native FMUs: C models behind the FMI framework of fmus/native_fmu/, no Python inside.

A native FMU is one shared library per platform compiled from ``fmus/native_fmu/fmi2_cs.c``
(all of FMI 2.0 co-simulation), the FMU's glue file ``fmus/native_fmu/<name>_fmu.c`` (its
variable table and the calls into the core) and the C sources of its model core under
``models/``. ``build_native_fmu`` makes:

- ``binaries/linux64/<name>.so``: ``zig cc -target x86_64-linux-gnu.2.17`` (loads on glibc >=
  2.17); gcc for the host when zig is not installed (then the glibc of the build machine),
- ``binaries/win64/<name>.dll``: ``zig cc -target x86_64-windows-gnu``,
- ``binaries/darwin64/<name>.dylib``: ``x86_64-macos`` and ``aarch64-macos`` joined into one
  universal (fat) Mach-O file written here (``fat_macho``),

and the modelDescription.xml written from the variable table of a host build of the same sources
(read through ``pcfmu_model_info``): units with their base units, descriptions, ranges, start
values, ModelStructure (Outputs with their step-mode dependencies, InitialUnknowns),
DefaultExperiment, capabilities; the archive is checked with ``fmpy.validation.validate_fmu``
(FMI 2.0 XSD included) before it replaces the previous one. The GUID is a hash of everything
compiled (sources, headers,
flags), so the same sources always give the same GUID and any change gives another one. Every
binary is checked after linking: it exports every FMI 2.0 co-simulation function (ELF dynamic
symbols, PE export table, Mach-O symbol table of each slice), and the Linux one needs only libc
and libm with GLIBC symbol versions <= 2.17. The archive holds no .py file.

Windows and macOS binaries are cross-compiled and checked statically here; they cannot be run on
the build machine (docs/fmu_use_from_other_tools.md).
"""
from __future__ import annotations

import ctypes
import hashlib
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from .units import base_units

ROOT = Path(__file__).resolve().parent.parent
FRAMEWORK_DIR = ROOT / "fmus" / "native_fmu"
FMI2_HEADERS = ROOT / "fmus" / "native" / "fmi2"
FRAMEWORK_VERSION = "1"

FMI2_CS_FUNCTIONS = (
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
)
LINUX_ALLOWED_LIBS = {"libc.so.6", "libm.so.6"}
STEP_JACOBIAN_TOOL = "org.pcosim"     # VendorAnnotations Tool of the step-Jacobian marker
GLIBC_MAX = (2, 17)


class NativeBuildError(RuntimeError):
    """A native FMU could not be built or failed a check; the message says which and why."""


@dataclass(frozen=True)
class NativeFmu:
    """Sources of one native FMU (paths relative to the repository root)."""

    name: str
    glue: str                       # fmus/native_fmu/<name>_fmu.c
    core_sources: tuple[str, ...]   # model core .c files
    include_dirs: tuple[str, ...]   # folders of the core's headers
    defines: tuple[str, ...] = ()   # NAME=VALUE macros of this build (one glue, several FMUs)

    def sources(self) -> list[Path]:
        return [FRAMEWORK_DIR / "fmi2_cs.c", ROOT / self.glue] + [ROOT / s for s in
                                                                 self.core_sources]

    def headers(self) -> list[Path]:
        out = [FRAMEWORK_DIR / "fmi2_cs.h"] + sorted(FMI2_HEADERS.glob("*.h"))
        out += sorted(FRAMEWORK_DIR.glob(Path(self.glue).stem + "_*.h"))   # the glue's own
        for d in self.include_dirs:
            out += sorted((ROOT / d).glob("*.h"))
        return out

    def includes(self) -> list[Path]:
        return [FRAMEWORK_DIR, FMI2_HEADERS] + [ROOT / d for d in self.include_dirs]


def _catenary_sources() -> tuple[str, ...]:
    folder = ROOT / "models" / "catenary_fe" / "native"
    return tuple(str(p.relative_to(ROOT)) for p in sorted(folder.glob("*.c"))
                 if not p.name.startswith("test"))


NATIVE_FMUS = {
    "pantograph_lumped": NativeFmu(
        "pantograph_lumped", "fmus/native_fmu/pantograph_lumped_fmu.c",
        ("models/pantograph_lumped/native/lumped.c",), ("models/pantograph_lumped/native",)),
    "vehicle_rigid": NativeFmu(
        "vehicle_rigid", "fmus/native_fmu/vehicle_rigid_fmu.c",
        ("models/vehicle_rigid/native/rigid.c",), ("models/vehicle_rigid/native",)),
}
if (ROOT / "fmus" / "native_fmu" / "catenary_fmu.c").is_file():
    NATIVE_FMUS["catenary"] = NativeFmu(
        "catenary", "fmus/native_fmu/catenary_fmu.c", _catenary_sources(),
        ("models/catenary_fe/native",))
    # the same glue for two contact points (two pantographs on one line; FMI 2.0 cannot change
    # the number of variables with a parameter)
    NATIVE_FMUS["catenary_2p"] = NativeFmu(
        "catenary_2p", "fmus/native_fmu/catenary_fmu.c", _catenary_sources(),
        ("models/catenary_fe/native",), ("PCFMU_N_CONTACTS=2",))

# platform folder -> (zig targets, library suffix); darwin64 joins its targets into one file
PLATFORMS = {
    "linux64": (("x86_64-linux-gnu.2.17",), ".so"),
    "win64": (("x86_64-windows-gnu",), ".dll"),
    "darwin64": (("x86_64-macos", "aarch64-macos"), ".dylib"),
}
COMMON_FLAGS = ("-std=c99", "-O2", "-g0", "-fvisibility=hidden", "-Wall", "-Wextra",
                "-Wno-unused-parameter")
# zig cc (clang) only: its superword-level-parallelism vectoriser packs the scalar recurrences of
# the catenary's band sweeps and right-hand side into vectors and lengthens their dependent chain
# (the in-situ step took 1.5x the gcc build's time with it, the same as gcc without it:
# docs/performance.md); it never changes a result (no reassociation). The target CPU stays
# each platform's baseline (x86-64: SSE2), no -march=native in a shipped binary.
ZIG_FLAGS = ("-fno-slp-vectorize",)


# -- compilers ------------------------------------------------------------------------------------

def zig_command() -> list[str] | None:
    """``python -m ziglang`` if the ziglang package is installed (a pyproject dependency)."""
    try:
        import ziglang  # noqa: F401
    except ImportError:
        return None
    return [sys.executable, "-m", "ziglang"]


def _run(cmd: list[str], what: str) -> None:
    env = dict(os.environ)
    uid = os.getuid() if hasattr(os, "getuid") else 0
    cache = Path(tempfile.gettempdir()) / f"pcosim_zig_cache_{uid}"
    env.setdefault("ZIG_GLOBAL_CACHE_DIR", str(cache))
    env.setdefault("ZIG_LOCAL_CACHE_DIR", str(cache / "local"))
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=1800)
    except FileNotFoundError as exc:
        raise NativeBuildError(f"{what}: compiler not found ({exc.filename}); install gcc or "
                               "the Python package ziglang") from None
    except subprocess.TimeoutExpired:
        raise NativeBuildError(f"{what}: the compiler did not finish in 1800 s (a first zig build "
                               "compiles the C runtime of each target: minutes)") from None
    if res.returncode != 0:
        raise NativeBuildError(f"{what}: compilation failed:\n{res.stderr.strip()[-4000:]}")


def _defines(guid: str, fmu: NativeFmu | None = None) -> list[str]:
    return [f'-DPCFMU_GUID="{guid}"'] + [f"-D{d}" for d in (fmu.defines if fmu else ())]


def compile_host(fmu: NativeFmu, out: Path, guid: str, cc: str | None = None) -> Path:
    """The library for this machine with gcc (or $CC): the build reads its table, tests run it."""
    cc = cc or os.environ.get("CC", "gcc")
    cmd = [cc, *COMMON_FLAGS, "-fPIC", "-shared", *_defines(guid, fmu),
           *[f"-I{d}" for d in fmu.includes()], "-o", str(out),
           *[str(s) for s in fmu.sources()], "-lm"]
    _run(cmd, f"native FMU {fmu.name} (host, {cc})")
    return out


def compile_zig(fmu: NativeFmu, target: str, out: Path, guid: str) -> Path:
    zig = zig_command()
    if zig is None:
        raise NativeBuildError("cross-compiling needs the Python package ziglang (pip install "
                               "ziglang)")
    flags = [*COMMON_FLAGS, *ZIG_FLAGS, "-shared", *_defines(guid, fmu)]
    if "linux" in target:
        flags += ["-fPIC", "-Wl,--no-undefined"]
    libs = [] if "windows" in target else ["-lm"]
    cmd = [*zig, "cc", "-target", target, *flags, *[f"-I{d}" for d in fmu.includes()],
           "-o", str(out), *[str(s) for s in fmu.sources()], *libs]
    _run(cmd, f"native FMU {fmu.name} ({target})")
    for junk in out.parent.glob(out.stem + ".lib"):      # import library of the .dll
        junk.unlink()
    for junk in out.parent.glob(out.stem + ".pdb"):
        junk.unlink()
    return out


# -- GUID -----------------------------------------------------------------------------------------

def content_guid(fmu: NativeFmu) -> str:
    """GUID from everything compiled: the same sources give the same GUID."""
    h = hashlib.sha256()
    h.update(f"pcosim native FMU {fmu.name} framework {FRAMEWORK_VERSION}\n".encode())
    h.update(" ".join(COMMON_FLAGS + ZIG_FLAGS + fmu.defines).encode())
    for f in fmu.sources() + fmu.headers():
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


# -- the variable table, read from a host build ------------------------------------------------

class _Var(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("type", ctypes.c_int), ("causality", ctypes.c_int),
                ("unit", ctypes.c_char_p), ("description", ctypes.c_char_p),
                ("start", ctypes.c_double), ("start_string", ctypes.c_char_p),
                ("min", ctypes.c_double), ("max", ctypes.c_double),
                ("depends", ctypes.c_char_p), ("initial_depends", ctypes.c_char_p)]


class _Model(ctypes.Structure):
    _fields_ = [("identifier", ctypes.c_char_p), ("description", ctypes.c_char_p),
                ("version", ctypes.c_char_p), ("default_step", ctypes.c_double),
                ("default_stop", ctypes.c_double), ("vars", ctypes.POINTER(_Var)),
                ("n_vars", ctypes.c_int), ("create", ctypes.c_void_p),
                ("initialize", ctypes.c_void_p), ("step", ctypes.c_void_p),
                ("state_size", ctypes.c_void_p), ("state_save", ctypes.c_void_p),
                ("state_load", ctypes.c_void_p), ("destroy", ctypes.c_void_p),
                ("directional_derivative", ctypes.c_void_p)]


TYPES = ("Real", "Integer", "Boolean", "String")
CAUSALITIES = ("parameter", "calculatedParameter", "input", "output")


@dataclass(frozen=True)
class Variable:
    name: str
    type: str
    causality: str
    unit: str
    description: str
    start: float
    start_string: str | None
    min: float
    max: float
    depends: str | None
    initial_depends: str | None


@dataclass(frozen=True)
class ModelTable:
    identifier: str
    description: str
    version: str
    default_step: float
    default_stop: float
    guid: str
    variables: tuple[Variable, ...]
    step_jacobian: bool = False     # the model gives directional_derivative (the step Jacobian)


def read_table(lib_path: Path) -> ModelTable:
    """The model table of a host-built native FMU library (ctypes, not FMI)."""
    lib = ctypes.CDLL(str(lib_path))
    lib.pcfmu_model_info.restype = ctypes.POINTER(_Model)
    lib.pcfmu_guid.restype = ctypes.c_char_p
    md = lib.pcfmu_model_info().contents

    def s(b):
        return None if b is None else b.decode()

    variables = tuple(Variable(s(v.name), TYPES[v.type], CAUSALITIES[v.causality], s(v.unit) or "",
                               s(v.description), v.start, s(v.start_string), v.min, v.max,
                               s(v.depends), s(v.initial_depends))
                      for v in (md.vars[i] for i in range(md.n_vars)))
    return ModelTable(s(md.identifier), s(md.description), s(md.version), md.default_step,
                      md.default_stop, lib.pcfmu_guid().decode(), variables,
                      bool(md.directional_derivative))


def _num(x: float) -> str:
    return repr(float(x))


def model_description(table: ModelTable, source_files: tuple[str, ...] = ()) -> bytes:
    """modelDescription.xml (FMI 2.0 co-simulation) from the table alone (and the names of the
    C files under sources/, listed as SourceFiles)."""
    t = table
    problems = []
    names = [v.name for v in t.variables]
    for v in t.variables:
        if not v.description:
            problems.append(f"variable {v.name}: no description")
        if v.type == "Real" and not v.unit:
            problems.append(f"variable {v.name}: a Real needs a unit ('1' if dimensionless)")
        for dep in (v.depends or "").split() + (v.initial_depends or "").split():
            if dep not in names:
                problems.append(f"variable {v.name}: dependency '{dep}' is not a variable")
    if len(set(names)) != len(names):
        problems.append("duplicate variable names")
    if problems:
        raise NativeBuildError(f"native FMU {t.identifier}: " + "; ".join(problems))

    root = etree.Element("fmiModelDescription", fmiVersion="2.0", modelName=t.identifier,
                         guid=t.guid, description=t.description, author="pcosim developers",
                         version=t.version, generationTool="pcosim native build",
                         variableNamingConvention="flat",
                         numberOfEventIndicators="0")
    cs = etree.SubElement(root, "CoSimulation", modelIdentifier=t.identifier,
                     needsExecutionTool="false", canHandleVariableCommunicationStepSize="true",
                     canInterpolateInputs="false", maxOutputDerivativeOrder="0",
                     canRunAsynchronuously="false", canBeInstantiatedOnlyOncePerProcess="false",
                     canNotUseMemoryManagementFunctions="false", canGetAndSetFMUstate="true",
                     canSerializeFMUstate="true",
                     providesDirectionalDerivative="true" if t.step_jacobian else "false")
    if source_files:
        files = etree.SubElement(cs, "SourceFiles")
        for f in source_files:
            etree.SubElement(files, "File", name=f)
    units = etree.SubElement(root, "UnitDefinitions")
    for unit in sorted({v.unit for v in t.variables if v.type == "Real"}):
        u = etree.SubElement(units, "Unit", name=unit)
        try:
            exps = base_units(unit)
        except ValueError as exc:
            raise NativeBuildError(f"native FMU {t.identifier}: {exc}") from None
        if exps:
            etree.SubElement(u, "BaseUnit", **{k: str(e) for k, e in exps.items()})
    cats = etree.SubElement(root, "LogCategories")
    for name, desc in (("logEvents", "Information"), ("logStatusWarning", "Warnings"),
                       ("logStatusDiscard", "Discarded steps"),
                       ("logStatusError", "Errors (always reported)")):
        etree.SubElement(cats, "Category", name=name, description=desc)
    de = {"startTime": "0.0", "stepSize": _num(t.default_step)}
    if t.default_stop > 0:
        de["stopTime"] = _num(t.default_stop)
    etree.SubElement(root, "DefaultExperiment", **de)
    if t.step_jacobian:
        # the directional derivative is the step Jacobian, not FMI 2.0's derivative at the
        # communication point (fmus/README.md "Step Jacobian"): the marker masters look for
        va = etree.SubElement(root, "VendorAnnotations")
        tool = etree.SubElement(va, "Tool", name=STEP_JACOBIAN_TOOL)
        etree.SubElement(tool, "InterfaceJacobian", semantics="step")
    mv = etree.SubElement(root, "ModelVariables")
    index = {}
    for vr, v in enumerate(t.variables):
        index[v.name] = vr + 1
        attrs = {"name": v.name, "valueReference": str(vr), "description": v.description,
                 "causality": v.causality}
        if v.causality == "parameter":
            attrs.update(variability="fixed", initial="exact")
        elif v.causality == "calculatedParameter":
            attrs.update(variability="fixed", initial="calculated")
        elif v.causality == "input":
            attrs["variability"] = "continuous" if v.type == "Real" else "discrete"
        else:
            attrs.update(variability="continuous" if v.type == "Real" else "discrete",
                         initial="calculated")
        sv = etree.SubElement(mv, "ScalarVariable", **attrs)
        typed = {}
        if v.type == "Real":
            typed["unit"] = v.unit
        if v.type in ("Real", "Integer"):
            if math.isfinite(v.min):
                typed["min"] = _num(v.min) if v.type == "Real" else str(int(v.min))
            if math.isfinite(v.max):
                typed["max"] = _num(v.max) if v.type == "Real" else str(int(v.max))
        if v.causality in ("parameter", "input"):
            if v.type == "Real":
                typed["start"] = _num(v.start)
            elif v.type == "Integer":
                typed["start"] = str(int(v.start))
            elif v.type == "Boolean":
                typed["start"] = "true" if v.start else "false"
            else:
                typed["start"] = v.start_string or ""
        etree.SubElement(sv, v.type, **typed)
    ms = etree.SubElement(root, "ModelStructure")
    outputs = [v for v in t.variables if v.causality == "output"]
    if outputs:
        outs = etree.SubElement(ms, "Outputs")
        for v in outputs:
            attrs = {"index": str(index[v.name])}
            if v.depends is not None:
                attrs["dependencies"] = " ".join(str(index[d]) for d in
                                                 sorted(v.depends.split(), key=index.get))
            etree.SubElement(outs, "Unknown", **attrs)
    initial = [v for v in t.variables if v.causality in ("output", "calculatedParameter")]
    if initial:
        inits = etree.SubElement(ms, "InitialUnknowns")
        for v in initial:
            attrs = {"index": str(index[v.name])}
            if v.initial_depends is not None:
                attrs["dependencies"] = " ".join(str(index[d]) for d in
                                                 sorted(v.initial_depends.split(),
                                                        key=index.get))
            etree.SubElement(inits, "Unknown", **attrs)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


# -- binary checks ----------------------------------------------------------------------------

def elf_needed_and_versions(path: Path) -> tuple[set[str], set[str], set[str]]:
    """(DT_NEEDED libraries, GLIBC_x.y versions required, exported dynamic symbols) via readelf."""
    dyn = subprocess.run(["readelf", "-dW", str(path)], capture_output=True, text=True,
                         check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dyn))
    syms = subprocess.run(["readelf", "--dyn-syms", "-W", str(path)], capture_output=True,
                          text=True, check=True).stdout
    versions = set(re.findall(r"@(GLIBC_[0-9.]+)", syms))
    exported = set()
    for line in syms.splitlines():
        parts = line.split()
        if len(parts) >= 8 and parts[3] == "FUNC" and parts[4] == "GLOBAL" and parts[6] != "UND":
            exported.add(parts[7].split("@")[0])
    return needed, versions, exported


def pe_exports(path: Path) -> set[str]:
    """Names in the export table of a PE/COFF DLL (read here, no tool needed)."""
    data = path.read_bytes()
    if data[:2] != b"MZ":
        raise NativeBuildError(f"{path.name}: not a PE file")
    pe = struct.unpack_from("<I", data, 0x3C)[0]
    if data[pe:pe + 4] != b"PE\0\0":
        raise NativeBuildError(f"{path.name}: no PE signature")
    machine, n_sections = struct.unpack_from("<HH", data, pe + 4)
    opt_size, = struct.unpack_from("<H", data, pe + 20)
    opt = pe + 24
    magic, = struct.unpack_from("<H", data, opt)
    if machine != 0x8664 or magic != 0x20B:
        raise NativeBuildError(f"{path.name}: not a PE32+ x86-64 image (machine {machine:#x}, "
                               f"optional header magic {magic:#x})")
    dirs = opt + 112
    export_rva, _ = struct.unpack_from("<II", data, dirs)
    sections = []
    for i in range(n_sections):
        off = opt + opt_size + 40 * i
        vsize, vaddr, rsize, raddr = struct.unpack_from("<IIII", data, off + 8)
        sections.append((vaddr, max(vsize, rsize), raddr))

    def at(rva):
        for vaddr, size, raddr in sections:
            if vaddr <= rva < vaddr + size:
                return rva - vaddr + raddr
        raise NativeBuildError(f"{path.name}: RVA {rva:#x} outside every section")

    if export_rva == 0:
        return set()
    ed = at(export_rva)
    n_names, = struct.unpack_from("<I", data, ed + 24)
    names_rva, = struct.unpack_from("<I", data, ed + 32)
    out = set()
    for i in range(n_names):
        name_rva, = struct.unpack_from("<I", data, at(names_rva) + 4 * i)
        start = at(name_rva)
        out.add(data[start:data.index(b"\0", start)].decode())
    return out


MACHO_CPU = {0x01000007: "x86_64", 0x0100000C: "arm64"}


def macho_exports(path: Path) -> dict[str, set[str]]:
    """Exported (external, defined) symbols of each slice of a Mach-O file, by architecture
    (LC_SYMTAB nlist_64 entries; the leading '_' of C names removed)."""
    data = path.read_bytes()
    magic, = struct.unpack_from(">I", data, 0)
    slices = []
    if magic == 0xCAFEBABE:
        n, = struct.unpack_from(">I", data, 4)
        for i in range(n):
            cpu, _sub, off, size, _align = struct.unpack_from(">iiIII", data, 8 + 20 * i)
            slices.append((off, size))
    else:
        slices.append((0, len(data)))
    out = {}
    for off, size in slices:
        mh = data[off:off + size]
        m, cpu, _sub, filetype, ncmds, _sz, _flags = struct.unpack_from("<IiiIIII", mh, 0)
        if m != 0xFEEDFACF:
            raise NativeBuildError(f"{path.name}: slice at {off} is not a 64-bit Mach-O")
        if filetype != 6:
            raise NativeBuildError(f"{path.name}: slice is not a dynamic library (MH_DYLIB)")
        p = 32
        names = set()
        for _ in range(ncmds):
            cmd, cmdsize = struct.unpack_from("<II", mh, p)
            if cmd == 0x2:                                   # LC_SYMTAB
                symoff, nsyms, stroff, _strsize = struct.unpack_from("<IIII", mh, p + 8)
                for k in range(nsyms):
                    strx, ntype, _sect, _desc, _val = struct.unpack_from("<IBBHQ", mh,
                                                                         symoff + 16 * k)
                    if ntype & 0x01 and (ntype & 0x0E) == 0x0E:   # N_EXT and N_SECT
                        s = mh[stroff + strx:mh.index(b"\0", stroff + strx)].decode()
                        names.add(s[1:] if s.startswith("_") else s)
            p += cmdsize
        out[MACHO_CPU.get(cpu, hex(cpu & 0xFFFFFFFF))] = names
    return out


def fat_macho(slices: list[Path], out: Path) -> Path:
    """Join thin 64-bit Mach-O files into one universal binary (fat_header, fat_arch, slices
    aligned to 2^14 bytes; <mach-o/fat.h> layout, big-endian)."""
    align = 14
    blobs = [s.read_bytes() for s in slices]
    header = struct.pack(">II", 0xCAFEBABE, len(blobs))
    offset = len(header) + 20 * len(blobs)
    archs, body, pos = b"", [], offset
    for b in blobs:
        cpu, sub = struct.unpack_from("<ii", b, 4)
        pos = (pos + (1 << align) - 1) // (1 << align) * (1 << align)
        archs += struct.pack(">iiIII", cpu, sub & 0x00FFFFFF, pos, len(b), align)
        body.append((pos, b))
        pos += len(b)
    buf = bytearray(pos)
    buf[:len(header)] = header
    buf[len(header):len(header) + len(archs)] = archs
    for p, b in body:
        buf[p:p + len(b)] = b
    out.write_bytes(bytes(buf))
    return out


def check_binary(platform: str, path: Path) -> None:
    """Every FMI 2.0 co-simulation function exported; Linux: libc/libm only, GLIBC <= 2.17."""
    name = path.name
    if platform == "linux64":
        needed, versions, exported = elf_needed_and_versions(path)
        extra = needed - LINUX_ALLOWED_LIBS
        if extra:
            raise NativeBuildError(f"{name}: needs {sorted(extra)} beyond libc and libm")
        too_new = [v for v in versions
                   if tuple(int(x) for x in v[6:].split(".")) > GLIBC_MAX]
        if too_new:
            raise NativeBuildError(f"{name}: needs {sorted(too_new)} (> GLIBC_2.17)")
        exports = {"linux64": exported}
    elif platform == "win64":
        exports = {"win64": pe_exports(path)}
    else:
        exports = macho_exports(path)
        if set(exports) != {"x86_64", "arm64"}:
            raise NativeBuildError(f"{name}: Mach-O slices {sorted(exports)}, expected x86_64 "
                                   "and arm64")
    for arch, names in exports.items():
        missing = [f for f in FMI2_CS_FUNCTIONS if f not in names]
        if missing:
            raise NativeBuildError(f"{name} ({arch}): does not export {missing}")


# -- the FMU --------------------------------------------------------------------------------------

def build_platform_binaries(fmu: NativeFmu, guid: str, work: Path,
                            platforms: tuple[str, ...] | None = None) -> dict[str, Path]:
    """platform folder -> checked binary. Without zig only linux64 (gcc, host glibc)."""
    zig = zig_command()
    out = {}
    if zig is None:
        lib = compile_host(fmu, work / f"{fmu.name}.so", guid)
        check_binary_linux_exports_only(lib)
        out["linux64"] = lib
        return out
    for platform in platforms or tuple(PLATFORMS):
        targets, suffix = PLATFORMS[platform]
        if platform == "linux64" and os.environ.get("PCOSIM_NATIVE_LINUX_CC") == "host":
            # the host compiler's build instead of zig's (faster code for the catenary, see
            # fmus/README.md); still refused if it needs more than libc/libm or GLIBC > 2.17
            lib = compile_host(fmu, work / f"{fmu.name}{suffix}", guid)
            check_binary(platform, lib)
            out[platform] = lib
            continue
        thin = []
        for target in targets:
            d = work / target
            d.mkdir(exist_ok=True)
            thin.append(compile_zig(fmu, target, d / f"{fmu.name}{suffix}", guid))
        lib = thin[0] if len(thin) == 1 else fat_macho(thin, work / f"{fmu.name}{suffix}")
        check_binary(platform, lib)
        out[platform] = lib
    return out


def check_binary_linux_exports_only(path: Path) -> None:
    _, _, exported = elf_needed_and_versions(path)
    missing = [f for f in FMI2_CS_FUNCTIONS if f not in exported]
    if missing:
        raise NativeBuildError(f"{path.name}: does not export {missing}")


def is_current(fmu_file: Path, identity: str, platforms) -> bool:
    """True if ``fmu_file`` is the build of today's sources — its identity (FMI 2.0 ``guid``,
    FMI 3.0 ``instantiationToken``: the digest of the sources and flags) is ``identity`` — with
    a binary folder for every one of ``platforms``. A missing or unreadable file is not."""
    try:
        with zipfile.ZipFile(fmu_file) as zf:
            root = etree.fromstring(zf.read("modelDescription.xml"))
            have = {n.split("/")[1] for n in zf.namelist()
                    if n.startswith("binaries/") and n.count("/") >= 2}
    except (OSError, KeyError, zipfile.BadZipFile, etree.XMLSyntaxError):
        return False
    built = root.get("guid") or root.get("instantiationToken")
    return built == identity and set(platforms) <= have


def build_native_fmu(name: str, out_dir: Path, platforms: tuple[str, ...] | None = None) -> Path:
    """Build the native FMU ``name`` into ``out_dir/<name>.fmu``; return its path. An FMU there
    built from these very sources with every platform's binary is kept (zig builds only: without
    zig, or with the host compiler for linux64, it is always rebuilt)."""
    if name not in NATIVE_FMUS:
        raise NativeBuildError(f"no native FMU named {name!r} (known: {sorted(NATIVE_FMUS)})")
    fmu = NATIVE_FMUS[name]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    guid = content_guid(fmu)
    if (zig_command() is not None and os.environ.get("PCOSIM_NATIVE_LINUX_CC") != "host"
            and is_current(out_dir / f"{name}.fmu", guid, platforms or tuple(PLATFORMS))):
        return out_dir / f"{name}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"pcosim_native_{name}_") as tmpd:
        tmp = Path(tmpd)
        host = compile_host(fmu, tmp / f"host_{name}.so", guid)
        table = read_table(host)
        if table.identifier != name or table.guid != guid:
            raise NativeBuildError(f"native FMU {name}: the library says it is "
                                   f"{table.identifier!r} with GUID {table.guid}")
        sources = fmu_sources(fmu, guid)
        xml = model_description(table, tuple(n for n in sources if n.endswith(".c")))
        binaries = build_platform_binaries(fmu, guid, tmp, platforms)
        target = out_dir / f"{name}.fmu"
        partial = out_dir / f".{name}.fmu.partial"
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr("modelDescription.xml", xml)
            for platform, lib in sorted(binaries.items()):
                zf.write(lib, f"binaries/{platform}/{name}{PLATFORMS[platform][1]}")
            zf.writestr("documentation/index.html", _documentation(table))
            for arcname, data in sources.items():
                zf.writestr(f"sources/{arcname}", data)
        from fmpy.validation import validate_fmu       # XSD, names, ModelStructure, units
        problems = validate_fmu(str(partial))
        if problems:
            partial.unlink()
            raise NativeBuildError(f"native FMU {name}: fmpy's validation found "
                                   + "; ".join(problems))
        partial.replace(target)
    return target


def fmu_sources(fmu: NativeFmu, guid: str) -> dict[str, bytes]:
    """sources/ of the FMU, flat: every .c and .h compiled (FMI 2.0 headers included) and
    pcfmu_guid.h with the GUID, so that ``cc -shared -fPIC -Isources sources/*.c -lm`` (or an
    FMI tool that compiles SourceFiles) rebuilds the binary on any platform."""
    out: dict[str, bytes] = {}
    for f in fmu.sources() + fmu.headers():
        if f.name in out:
            raise NativeBuildError(f"native FMU {fmu.name}: two sources named {f.name}")
        out[f.name] = f.read_bytes()
    out["pcfmu_guid.h"] = (f"/* GUID of this FMU's modelDescription.xml (pcosim native build) */\n"
                           f'#define PCFMU_GUID "{guid}"\n'
                           + "".join("#define {} {}\n".format(*d.split("=", 1))
                                     for d in fmu.defines)).encode()
    return out


def _documentation(t: ModelTable) -> str:
    rows = "\n".join(f"<tr><td>{v.name}</td><td>{v.causality}</td><td>{v.type}</td>"
                     f"<td>{v.unit}</td><td>{_html(v.description)}</td></tr>"
                     for v in t.variables)
    return (f"<html><head><meta charset='utf-8'><title>{t.identifier}</title></head><body>"
            f"<h1>{t.identifier}</h1><p>{_html(t.description)}</p><p>Native FMI 2.0 "
            "co-simulation FMU built by pcosim (C, no Python inside).</p>"
            "<table><tr><th>name</th><th>causality</th><th>type</th><th>unit</th>"
            f"<th>description</th></tr>\n{rows}\n</table></body></html>\n")


def _html(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def host_library(name: str, out_dir: Path | None = None) -> Path:
    """A host (gcc) build of the native FMU ``name``, for tests and benches; cached by GUID."""
    fmu = NATIVE_FMUS[name]
    guid = content_guid(fmu)
    out_dir = Path(out_dir or Path(tempfile.gettempdir()) / "pcosim_native_host")
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / f"{name}_{guid[1:9]}.so"
    if not lib.is_file():
        tmp = lib.with_suffix(f".{os.getpid()}.tmp")
        compile_host(fmu, tmp, guid)
        tmp.replace(lib)
    return lib


def main(argv: list[str] | None = None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description="build the native FMUs")
    ap.add_argument("names", nargs="*")
    ap.add_argument("--out", default=str(ROOT / "fmus" / "build"))
    ap.add_argument("--platforms", default="", help="comma-separated subset of "
                    + ",".join(PLATFORMS))
    a = ap.parse_args(argv)
    platforms = tuple(p for p in a.platforms.split(",") if p) or None
    for n in a.names or sorted(NATIVE_FMUS):
        try:
            print(build_native_fmu(n, Path(a.out), platforms))
        except NativeBuildError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
