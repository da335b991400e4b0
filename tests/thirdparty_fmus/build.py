"""Build the third-party test FMUs from their C sources (not with the project's toolchain).

Each FMU ``<id>`` is a folder ``tests/thirdparty_fmus/<id>/`` with a hand-written
``modelDescription.xml`` and a ``model.c``; FMI 2.0 models are linked with the shared frame
``fmi2_frame.c`` (headers ``fmus/native/fmi2/``), the FMI 3.0 one is self-contained (headers
``fmus/native/fmi3/``, the standard's, verbatim). gcc compiles each into
``binaries/linux64/<id>.so`` (FMI 3.0: ``binaries/x86_64-linux/``) and the archive is written
as ``<out>/<id>.fmu``.

    python -m tests.thirdparty_fmus.build OUT_DIR [ID ...]
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
FMI2_HEADERS = ROOT / "fmus" / "native" / "fmi2"
FMI3_HEADERS = ROOT / "fmus" / "native" / "fmi3"
FMUS = ("types2", "fixedstep2", "stateless2", "once2", "crash2", "types3", "jacobian2", "nomarker2")


class BuildError(Exception):
    """A test FMU could not be built (the message names the FMU and the compiler's output)."""


def fmi_version(fmu_id: str) -> str:
    """fmiVersion of the FMU's hand-written modelDescription.xml."""
    xml = HERE / fmu_id / "modelDescription.xml"
    if not xml.is_file():
        raise BuildError(f"{fmu_id}: no {xml}")
    return ElementTree.parse(xml).getroot().get("fmiVersion", "")


def _platform(fmu_id: str) -> str:
    """Binary folder name: ``linux64`` in FMI 2.0, the platform tuple ``x86_64-linux`` in 3.0."""
    return "x86_64-linux" if fmi_version(fmu_id).startswith("3.") else "linux64"


def _compile(fmu_id: str, library: Path) -> None:
    gcc = shutil.which("gcc")
    if gcc is None:
        raise BuildError(f"{fmu_id}: gcc not found on PATH (needed to build the test FMUs)")
    version = fmi_version(fmu_id)
    sources = [HERE / fmu_id / "model.c"]
    if version.startswith("2."):
        sources.append(HERE / "fmi2_frame.c")
        includes = [FMI2_HEADERS, HERE]
    elif version.startswith("3."):
        includes = [FMI3_HEADERS]
    else:
        raise BuildError(f"{fmu_id}: unsupported fmiVersion '{version}'")
    cmd = [gcc, "-shared", "-fPIC", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror",
           "-fvisibility=hidden", "-Wl,-Bsymbolic", "-o", str(library)]
    cmd += [f"-I{p}" for p in includes] + [str(s) for s in sources] + ["-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BuildError(f"{fmu_id}: gcc failed ({proc.returncode}):\n{proc.stderr.strip()}")


def build_fmu(fmu_id: str, out_dir: str | Path) -> Path:
    """Compile and zip one test FMU into ``out_dir/<fmu_id>.fmu``; returns its path."""
    if fmu_id not in FMUS:
        raise BuildError(f"no test FMU '{fmu_id}' (known: {', '.join(FMUS)})")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{fmu_id}.fmu"
    with tempfile.TemporaryDirectory(prefix=f"{fmu_id}_") as tmp:
        library = Path(tmp) / f"{fmu_id}.so"
        _compile(fmu_id, library)
        partial = target.with_suffix(".fmu.part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(HERE / fmu_id / "modelDescription.xml", "modelDescription.xml")
            z.write(library, f"binaries/{_platform(fmu_id)}/{fmu_id}.so")
        partial.replace(target)
    return target


def build_all(out_dir: str | Path) -> dict[str, Path]:
    """Every test FMU into ``out_dir``; {id: path}."""
    return {fmu_id: build_fmu(fmu_id, out_dir) for fmu_id in FMUS}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(__doc__.strip().splitlines()[-1].strip(), file=sys.stderr)
        return 2
    try:
        for fmu_id in argv[1:] or FMUS:
            print(build_fmu(fmu_id, argv[0]))
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
