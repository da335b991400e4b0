"""common/native_lib: C sources compiled into a cached shared library, rebuilt when they change,
clear errors without a compiler or with a broken source."""
from __future__ import annotations

import ctypes

import pytest

from models.common.native_lib import NativeBuildError, library_path, load_library


def _source(tmp_path, body: str):
    src = tmp_path / "twice.c"
    src.write_text(f"double twice(double x) {{ return {body}; }}\n")
    return src


def test_builds_caches_and_rebuilds_on_change(tmp_path):
    src = _source(tmp_path, "2.0 * x")
    lib = load_library([src], "twice")
    lib.twice.restype, lib.twice.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.twice(21.0) == 42.0
    path, _ = library_path([src], "twice")
    assert path.parent == tmp_path / "build" and path.is_file()
    assert load_library([src], "twice") is lib                 # cached
    src.write_text("double twice(double x) { return 3.0 * x; }\n")
    path2, _ = library_path([src], "twice")
    assert path2 != path                                       # new digest, new library
    lib2 = load_library([src], "twice")
    lib2.twice.restype, lib2.twice.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib2.twice(2.0) == 6.0


def test_missing_compiler_and_broken_source_are_named(tmp_path, monkeypatch):
    src = _source(tmp_path, "x +")                             # syntax error
    with pytest.raises(NativeBuildError, match=r"twice: compilation failed .*twice\.c"):
        load_library([src], "twice")
    with pytest.raises(NativeBuildError, match="C source .*missing.c not found"):
        load_library([tmp_path / "missing.c"], "m")
    monkeypatch.setenv("CC", "no-such-compiler-here")
    with pytest.raises(NativeBuildError, match=r"\$CC = 'no-such-compiler-here' was not found"):
        load_library([_source(tmp_path, "x")], "twice")


def test_without_gcc_or_cc_zig_from_the_ziglang_package_builds_the_core(tmp_path, monkeypatch):
    """A machine without a C compiler on PATH (Windows, a slim container) still builds the cores
    in process: zig cc from the ziglang package, a project dependency."""
    import shutil
    from models.common import native_lib
    if native_lib.zig_compiler() is None:
        pytest.skip("ziglang not installed")
    monkeypatch.delenv("CC", raising=False)
    real_which = shutil.which
    monkeypatch.setattr(native_lib.shutil, "which",
                        lambda name, *a, **k: None if name in ("gcc", "cc") else real_which(name))
    assert native_lib.compiler()[1:4] == ["-m", "ziglang", "cc"]
    src = _source(tmp_path, "2.5 * x")
    lib = load_library([src], "twice_zig")
    lib.twice.restype, lib.twice.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.twice(4.0) == 10.0
    monkeypatch.setattr(native_lib, "zig_compiler", lambda: None)   # and with nothing at all
    with pytest.raises(NativeBuildError, match="no C compiler found .*ziglang"):
        load_library([_source(tmp_path, "x")], "none")
