"""The native FMUs (linux64 binary only) built once per test process, shared by the test files
that run them (tests/compliance/test_native_*.py, tests/crosstool/test_native_hosts.py)."""
from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path


@functools.lru_cache(maxsize=None)
def _folder() -> Path:
    out = Path(tempfile.mkdtemp(prefix="pcosim_test_native_"))
    atexit.register(shutil.rmtree, out, True)
    return out


@functools.lru_cache(maxsize=None)
def native_fmu(name: str) -> Path:
    """fmus/native_build.py's FMU ``name`` with its linux64 binary (zig, or gcc without zig)."""
    from fmus.native_build import build_native_fmu
    return build_native_fmu(name, _folder(), platforms=("linux64",))


def project_fmu(name: str, out_dir: Path) -> Path:
    """FMU ``name`` for a test on this machine: a native FMU from :func:`native_fmu` (linux64, built
    once per test process; the all-platform build is tested in tests/compliance/test_native_fmus.py),
    any other built into ``out_dir`` by fmus/build.py."""
    from fmus.build import build_fmu
    from fmus.native_build import NATIVE_FMUS
    return native_fmu(name) if name in NATIVE_FMUS else build_fmu(name, out_dir)
