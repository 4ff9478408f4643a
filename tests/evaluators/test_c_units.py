"""A C source in units: each compiled to its own object, in parallel, cached apart.

A change compiles the units it touches and links; a cached object whose bytes do not
match its record is compiled again, never linked; a unit that hangs or fails stops the
whole build with every compiler it started killed.  The generated library is built this
way (derive marks its units: one per effect, the kinematics, the groups, ...).
"""
from __future__ import annotations

import ctypes
import os
import shutil
import stat
import textwrap

import pytest

from scalebeam_sym.evaluators.c import build as cbuild

from conftest import have_compiler

pytestmark = pytest.mark.skipif(not have_compiler(), reason="no C compiler")

PROLOGUE = '#include <math.h>\n#include "toy.h"\nstatic double twice(double x) { return 2*x; }\n'
HEADER = "double sb_a(double x);\ndouble sb_b(double x);\n"


def _source(b_factor: int) -> str:
    return (PROLOGUE + "/* sb-unit: a */\ndouble sb_a(double x) { return twice(x) + 1; }\n"
            f"/* sb-unit: b */\ndouble sb_b(double x) {{ return twice(x) * {b_factor}; }}\n")


@pytest.fixture()
def logged_cc(tmp_path, monkeypatch):
    """$CC: the system compiler behind a script that logs each command line."""
    log = tmp_path / "cc.log"
    script = tmp_path / "logcc"
    script.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        echo "$@" >> {log}
        exec {shutil.which("cc") or shutil.which("gcc")} "$@"
        """))
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("CC", str(script))
    monkeypatch.setenv("SCALEBEAM_CACHE", str(tmp_path / "cache"))
    return log


def _build(source: str):
    e = cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS, source, HEADER, "toy")
    path = e.build(60.0)
    lib = ctypes.CDLL(str(path))
    for name in ("sb_a", "sb_b"):
        getattr(lib, name).restype = ctypes.c_double
        getattr(lib, name).argtypes = [ctypes.c_double]
    return e, lib


def _compiled(log) -> list[str]:
    """The units compiled since the log was last read (and the log emptied)."""
    lines = log.read_text().splitlines() if log.exists() else []
    log.write_text("")
    return sorted(ln.split()[-1] for ln in lines if " -c " in f" {ln} ")


def test_units_split_after_a_shared_prologue():
    parts = cbuild.units(_source(3))
    assert [n for n, _ in parts] == ["a", "b"]
    assert all(text.startswith(PROLOGUE) for _, text in parts)
    assert "sb_b" not in parts[0][1] and "sb_a(" not in parts[1][1]
    assert cbuild.units(PROLOGUE) == [("", PROLOGUE)]
    with pytest.raises(ValueError, match="new identifier"):
        cbuild.units(PROLOGUE + "/* sb-unit: a */\n/* sb-unit: a */\n")


def test_a_change_compiles_only_the_units_it_touches(logged_cc):
    _, lib = _build(_source(3))
    assert (lib.sb_a(1.0), lib.sb_b(1.0)) == (3.0, 6.0)
    assert _compiled(logged_cc) == ["a.c", "b.c"]
    _, lib = _build(_source(4))  # unit b changed: a's object comes from the cache
    assert (lib.sb_a(1.0), lib.sb_b(1.0)) == (3.0, 8.0)
    assert _compiled(logged_cc) == ["b.c"]


def test_a_tampered_object_is_compiled_again_not_linked(logged_cc, tmp_path):
    _build(_source(3))
    _compiled(logged_cc)
    store = tmp_path / "cache" / cbuild.OBJECTS
    objects = sorted(store.glob("*.o"))
    assert len(objects) == 2
    for obj in objects:  # same size, other bytes: only the hash can tell
        data = bytearray(obj.read_bytes())
        data[len(data) // 2] ^= 0xFF
        obj.write_bytes(bytes(data))
    _, lib = _build(_source(5))
    assert (lib.sb_a(1.0), lib.sb_b(1.0)) == (3.0, 10.0)
    assert _compiled(logged_cc) == ["a.c", "b.c"]


def test_a_hanging_unit_stops_the_build_and_kills_every_compiler(tmp_path, monkeypatch):
    pids = tmp_path / "pids"
    script = tmp_path / "hangcc"
    script.write_text(textwrap.dedent(f"""\
        #!/bin/sh
        echo $$ >> {pids}
        case "$*" in *b.c*) exec sleep 600;; esac
        exec {shutil.which("cc") or shutil.which("gcc")} "$@"
        """))
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    monkeypatch.setenv("CC", str(script))
    monkeypatch.setenv("SCALEBEAM_CACHE", str(tmp_path / "cache"))
    e = cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS, _source(3), HEADER, "toy")
    with pytest.raises(cbuild.BuildError, match="did not finish within 2 s") as info:
        e.build(2.0)
    assert info.value.timeout == 2.0
    for pid in map(int, pids.read_text().split()):
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert not list((tmp_path / "cache").glob("*/lib*.so"))


def test_a_failing_unit_is_one_line_naming_the_error(logged_cc):
    broken = _source(3).replace("* 3;", "* ;")
    e = cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS, broken, HEADER, "toy")
    with pytest.raises(cbuild.BuildError, match="C compile failed: .*error") as info:
        e.build(60.0)
    assert "\n" not in str(info.value)
