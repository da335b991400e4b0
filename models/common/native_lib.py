"""Compile C sources into a shared library cached next to them and load it with ctypes.

``load_library(sources, name)`` builds ``<folder of the first source>/build/<name>-<digest>.so``
(``.dll`` on Windows, ``.dylib`` on macOS; in ``<temp dir>/pcosim-native/`` if that folder is not
writable) unless it exists, and returns a ``ctypes.CDLL``. The
digest covers the sources, the headers next to them, the compiler command and its flags, so an
edited source is rebuilt and an unchanged one is loaded as is. The compiler is ``$CC`` if set,
else ``gcc``, else ``cc``, else zig's C compiler from the ``ziglang`` package (a project
dependency, so a machine without a C compiler, e.g. Windows, still builds the cores); none
found, or a failed compilation, raises ``NativeBuildError`` with the command and the compiler's
message.

Used by the model cores that have a C implementation (catenary_fe.native_core, ...). Stdlib only;
relative imports only (models/ is copied into FMUs under another package name).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Sequence

FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared")
_loaded: dict[str, ctypes.CDLL] = {}


class NativeBuildError(RuntimeError):
    """No C compiler, or the compilation of a native core failed (the message says which)."""


def _suffix() -> str:
    if sys.platform.startswith("win"):
        return ".dll"
    if sys.platform == "darwin":
        return ".dylib"
    return ".so"


# zig cc (clang) only: its superword vectoriser lengthens the band sweeps' dependent chain
# (docs/performance.md); it never changes a result
ZIG_FLAGS = ("-fno-slp-vectorize",)


def zig_compiler() -> list[str] | None:
    """``python -m ziglang cc`` if the ziglang package is installed, else None."""
    import importlib.util
    try:
        found = importlib.util.find_spec("ziglang") is not None
    except (ImportError, ValueError):
        found = False
    return [sys.executable, "-m", "ziglang", "cc", *ZIG_FLAGS] if found else None


def compiler() -> list[str]:
    """The compiler command: ``$CC`` (may hold arguments), else gcc, else cc, else zig cc."""
    env = os.environ.get("CC", "").strip()
    if env:
        cmd = shlex.split(env)
        if not shutil.which(cmd[0]):
            raise NativeBuildError(f"the C compiler $CC = {env!r} was not found")
        return cmd
    for name in ("gcc", "cc"):
        if shutil.which(name):
            return [name]
    zig = zig_compiler()
    if zig:
        return zig
    raise NativeBuildError("no C compiler found (set $CC, install gcc, or install the Python "
                           "package ziglang): the native cores are compiled on first use")


def library_path(sources: Sequence[str | Path], name: str) -> tuple[Path, list[str]]:
    """(cached library path, compiler command) for these sources."""
    srcs = [Path(s).resolve() for s in sources]
    if not srcs:
        raise NativeBuildError(f"{name}: no C sources given")
    for s in srcs:
        if not s.is_file():
            raise NativeBuildError(f"{name}: C source {s} not found")
    cc = compiler()
    h = hashlib.sha256()
    h.update(" ".join(cc + list(FLAGS)).encode())
    headers = sorted({p for s in srcs for p in s.parent.glob("*.h")})
    for f in srcs + headers:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    build = srcs[0].parent / "build"
    return build / f"{name}-{h.hexdigest()[:16]}{_suffix()}", cc


def _writable(path: Path) -> Path:
    """``path`` if its folder can be created and written, else the same name in a folder of the
    temporary directory (sources installed read-only)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if os.access(path.parent, os.W_OK):
            return path
    except OSError:
        pass
    alt = Path(tempfile.gettempdir()) / "pcosim-native" / path.name
    alt.parent.mkdir(parents=True, exist_ok=True)
    return alt


def load_library(sources: Sequence[str | Path], name: str) -> ctypes.CDLL:
    """Build (if needed) and load the shared library of ``sources``; cached per process."""
    path, cc = library_path(sources, name)
    key = str(path)
    lib = _loaded.get(key)
    if lib is not None:
        return lib
    if not path.is_file():
        path = _writable(path)
    if not path.is_file():
        srcs = [str(Path(s).resolve()) for s in sources]
        # compile to a temporary name in the same folder, then rename: concurrent builds of the
        # same library (parallel test workers) never load a half-written file
        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        cmd = cc + list(FLAGS) + ["-o", tmp] + srcs + ["-lm"]
        try:
            res = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            os.unlink(tmp)
            raise NativeBuildError(f"{name}: cannot run the C compiler {cc[0]!r}: {exc}") from None
        if res.returncode != 0:
            os.unlink(tmp)
            raise NativeBuildError(f"{name}: compilation failed ({' '.join(cmd)}):\n"
                                   f"{res.stderr.strip()}")
        os.replace(tmp, path)
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as exc:
        raise NativeBuildError(f"{name}: cannot load {path}: {exc}") from None
    _loaded[key] = lib
    return lib


__all__ = ["NativeBuildError", "load_library", "library_path", "compiler", "zig_compiler"]
