"""The C build under load: a build says so once, a failed one is remembered, and a test
session builds once.

A build prints one line when its first compile starts (none on a cache hit).  A build
that fails or runs out of time is recorded in the cache, keyed by its inputs, so the next
process falls back at once, without compiling, and says why and how to retry; it builds
again only when the source, the flags or the compiler change, when SCALEBEAM_C_RETRY=1
is set or retry is asked for from Python.  A record that does not verify is ignored.  In
a test session whose build fails, each test that needs C fails with that one reason; it
is skipped only when there is no compiler.

Every build here is a tiny library or a fake compiler that logs its calls (a new process
is simulated by dropping the library from the loader's memory): no real compile of the
generated library.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from conftest import have_compiler
from scalebeam_sym.evaluators.c import build as cbuild, load as cload
from scalebeam_sym.evaluators.c.bind import CLibrary
from scalebeam_sym.errors import InputError

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.slow

FAKE_CC = '''#!{python}
"""A compiler that logs each call; {mode}: fails, hangs, or hands over to the real one."""
import os, sys, time
with open({log!r}, "a") as fh:
    fh.write(" ".join(sys.argv[1:]) + "\\n")
mode = {mode!r}
if mode == "switch":  # fails while the switch file exists
    mode = "fail" if os.path.exists({switch!r}) else "real"
if mode == "native-fails":
    mode = "fail" if "-march=native" in sys.argv else "real"
if mode == "fail":
    sys.stderr.write("fakecc: error: this compiler is broken\\n")
    sys.exit(1)
if mode == "hang":
    time.sleep(600)
os.execv({real!r}, [{real!r}] + sys.argv[1:])
'''

needs_cc = pytest.mark.skipif(not have_compiler(), reason="no C compiler: nothing builds")


def _tiny(text: str = "tiny") -> CLibrary:
    """A library of no evaluators: its self-test has nothing to compare, its compile is
    instant."""
    return CLibrary("tiny", f'#include "tiny.h"\nconst char *sb_{text} = "{text}";\n',
                    "/* a tiny library */\n", ())


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """make(mode) → (CC command, log of its calls); a cache of its own."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("SCALEBEAM_CACHE", str(cache))
    for name in (cbuild.RETRY_ENV, cbuild.TIMEOUT_ENV):
        monkeypatch.delenv(name, raising=False)
    real = cbuild.compiler_command()  # only the modes that hand over need one
    real = shutil.which(real[0]) if real else "/nonexistent-cc"

    def make(mode: str, name: str = "fakecc") -> tuple[str, Path]:
        log = tmp_path / f"{name}.log"
        log.touch()
        script = tmp_path / name
        script.write_text(FAKE_CC.format(python=sys.executable, mode=mode, log=str(log),
                                         switch=str(tmp_path / "broken"), real=real))
        script.chmod(0o755)
        monkeypatch.setenv("CC", str(script))
        return str(script), log

    make.cache = cache
    make.tmp = tmp_path
    return make


def _calls(log: Path) -> int:
    return len(log.read_text().splitlines())


def _attempts(log: Path) -> int:
    """Builds attempted (one per flag set): the runs of calls with the same flags.  The
    generated library compiles its units at once, and a failing unit stops the others,
    which may be gone before they log: its calls per attempt are one or more."""
    flags = [" ".join(w for w in line.split() if w.startswith("-") and w not in ("-c", "-o"))
             for line in log.read_text().splitlines()]
    return sum(1 for k, f in enumerate(flags) if k == 0 or f != flags[k - 1])


def _load(lib: CLibrary):
    """load_c as a new process would call it: nothing of ``lib`` in the loader's memory."""
    cload._LOADED.pop(cload._content_key(lib), None)
    return cload.load_c(lib, SimpleNamespace())


def _fails(lib: CLibrary) -> cbuild.BuildError:
    with pytest.raises(cbuild.BuildError) as info:
        _load(lib)
    return info.value


def _notices(capsys) -> list[str]:
    return capsys.readouterr().err.splitlines()


def _records(cache: Path) -> list[Path]:
    return sorted(cache.glob(f"*/{cbuild.FAILURE}"))


# -- the notice -------------------------------------------------------------------------


@needs_cc
def test_a_build_says_so_once_and_a_cache_hit_says_nothing(fake, capsys):
    _, log = fake("native-fails")  # two compiles: -march=native fails, portable builds
    lib = _tiny()
    assert _load(lib).name == "c"
    assert _calls(log) == 2
    assert _notices(capsys) == [f"scalebeam: compiling the C library tiny, once (cached in "
                                f"{fake.cache})"]
    assert _load(lib).name == "c"  # the next process: from the cache
    assert _calls(log) == 2 and _notices(capsys) == []


def test_the_notice_of_a_failed_build_comes_once_before_the_compile(fake, capsys):
    _, log = fake("fail")
    err = _fails(_tiny())
    assert _calls(log) == 2  # both flag sets tried
    assert _notices(capsys) == [f"scalebeam: compiling the C library tiny, once (cached in "
                                f"{fake.cache})"]
    assert str(err) == "C compile failed: fakecc: error: this compiler is broken"


# -- a failure is remembered -----------------------------------------------------------


def test_a_failed_build_is_remembered_and_not_compiled_again(fake, capsys):
    _, log = fake("fail")
    lib = _tiny()
    first = _fails(lib)
    assert first.remembered == "now" and len(_records(fake.cache)) == 2
    capsys.readouterr()
    for _ in range(2):
        again = _fails(lib)
        assert _calls(log) == 2  # no compiler call: the record answered
        assert str(again) == str(first) and again.remembered == "earlier"
        assert _notices(capsys) == []  # no "compiling" when nothing compiles
    hint = cbuild.retry_hint(again)
    assert "earlier build" in hint and f"{cbuild.RETRY_ENV}=1" in hint


@pytest.mark.parametrize("change", ["source", "flags", "compiler"])
def test_a_changed_input_builds_again(fake, change, monkeypatch):
    cc, log = fake("fail")
    lib = _tiny()
    _fails(lib)
    assert _calls(log) == 2
    if change == "source":
        lib = _tiny("other")
    elif change == "flags":
        monkeypatch.setenv("CC", f"{cc} -DSOMETHING=1")
    else:
        cc, log = fake("fail", name="othercc")
    err = _fails(lib)
    assert _calls(log) == (4 if change != "compiler" else 2)
    assert err.remembered == "now"


def test_the_retry_switch_and_the_python_call_build_again(fake, monkeypatch):
    _, log = fake("fail")
    lib = _tiny()
    _fails(lib)
    monkeypatch.setenv(cbuild.RETRY_ENV, "1")
    assert _fails(lib).remembered == "now" and _calls(log) == 4
    monkeypatch.setenv(cbuild.RETRY_ENV, "0")
    assert _fails(lib).remembered == "earlier" and _calls(log) == 4
    cload.forget_failures(lib)
    assert _records(fake.cache) == []
    assert _fails(lib).remembered == "now" and _calls(log) == 6


@needs_cc
def test_a_build_that_succeeds_on_retry_removes_its_record(fake, monkeypatch):
    _, log = fake("switch")
    (fake.tmp / "broken").touch()
    lib = _tiny()
    _fails(lib)
    (fake.tmp / "broken").unlink()  # the compiler is repaired: the record still answers
    assert _fails(lib).remembered == "earlier" and _calls(log) == 2
    monkeypatch.setenv(cbuild.RETRY_ENV, "1")
    assert _load(lib).name == "c"
    assert _calls(log) == 3  # the native flags build now
    native = cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS + cbuild.NATIVE_FLAGS,
                          lib.source, lib.header, lib.stem)
    assert native.verified()[0] is not None and not native.failure_path.exists()
    monkeypatch.delenv(cbuild.RETRY_ENV)
    assert _load(lib).name == "c" and _calls(log) == 3  # and the next one loads it


def test_a_timeout_is_remembered_until_the_limit_grows(fake, monkeypatch):
    _, log = fake("hang")
    lib = _tiny()
    monkeypatch.setenv(cbuild.TIMEOUT_ENV, "0.5")
    first = _fails(lib)
    assert "did not finish within 0.5 s" in str(first) and _calls(log) == 1
    for limit in ("0.5", "0.2"):  # no larger: the record answers
        monkeypatch.setenv(cbuild.TIMEOUT_ENV, limit)
        again = _fails(lib)
        assert again.remembered == "earlier" and str(again) == str(first)
        assert _calls(log) == 1
    assert f"a larger {cbuild.TIMEOUT_ENV}" in cbuild.retry_hint(again)
    monkeypatch.setenv(cbuild.TIMEOUT_ENV, "1")
    assert "within 1 s" in str(_fails(lib)) and _calls(log) == 2


@pytest.mark.parametrize("value", ["yes", "2", "true"])
def test_a_bad_retry_value_is_an_input_error(fake, monkeypatch, value):
    fake("fail")
    monkeypatch.setenv(cbuild.RETRY_ENV, value)
    with pytest.raises(InputError) as info:
        _load(_tiny())
    assert cbuild.RETRY_ENV in str(info.value) and "valid are 0 and 1" in str(info.value)


# -- a record that does not verify is not trusted --------------------------------------


def _resealed(rec: dict, **changes) -> str:
    """A record edited by someone who also recomputes its checksum."""
    rec = {**rec, **changes}
    body = {k: v for k, v in rec.items() if k != "checksum"}
    rec["checksum"] = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()
    return json.dumps(rec)


TAMPERS = {
    "garbage": lambda rec, other: b"\xff\x00\x01",
    "empty": lambda rec, other: "",
    "truncated": lambda rec, other: json.dumps(rec)[:40],
    "a list": lambda rec, other: "[1, 2]",
    "deeply nested": lambda rec, other: "[" * 100_000,
    "reason edited": lambda rec, other: json.dumps({**rec, "reason": "it was fine"}),
    "checksum dropped": lambda rec, other: json.dumps(
        {k: v for k, v in rec.items() if k != "checksum"}),
    "another entry's record": lambda rec, other: json.dumps(other),
    "another source, resealed": lambda rec, other: _resealed(rec, source_sha256="0" * 64),
    "another compiler, resealed": lambda rec, other: _resealed(rec, cc=["gcc"]),
    "control characters, resealed": lambda rec, other: _resealed(
        rec, reason="broken\n\x1b[2J"),
    "an empty reason, resealed": lambda rec, other: _resealed(rec, reason=""),
    "retry not a bool, resealed": lambda rec, other: _resealed(rec, retry="no"),
    "a negative limit, resealed": lambda rec, other: _resealed(rec, timeout=-1.0),
    "an extra field, resealed": lambda rec, other: _resealed(rec, trusted=True),
    "a directory": None,
}


@pytest.mark.parametrize("tamper", list(TAMPERS))
def test_a_corrupt_or_tampered_record_is_ignored(fake, tamper):
    _, log = fake("fail")
    lib = _tiny()
    _fails(lib)
    native, portable = (cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS + f,
                                     lib.source, lib.header, lib.stem)
                        for f in (cbuild.NATIVE_FLAGS, ()))
    rec = json.loads(native.failure_path.read_text())
    other = json.loads(portable.failure_path.read_text())
    if TAMPERS[tamper] is None:
        native.failure_path.unlink()
        native.failure_path.mkdir()
    else:
        data = TAMPERS[tamper](rec, other)
        if isinstance(data, str):
            data = data.encode()
        native.failure_path.write_bytes(data)
    assert native.remembered_failure(cbuild.DEFAULT_TIMEOUT) is None
    err = _fails(lib)  # a BuildError of a compile, nothing else
    # recorded again, except where the directory in the way stops the record's rename
    assert err.remembered == ("" if tamper == "a directory" else "now")
    assert "fakecc: error" in str(err)
    assert _calls(log) == 3  # the native flags compiled again; portable's record held


def test_an_intact_record_is_what_was_written(fake):
    fake("fail")
    lib = _tiny()
    _fails(lib)
    native = cbuild.entry(cbuild.compiler_command(), cbuild.CFLAGS + cbuild.NATIVE_FLAGS,
                          lib.source, lib.header, lib.stem)
    got = native.remembered_failure(cbuild.DEFAULT_TIMEOUT)
    assert got is not None and got.retry is True and got.timeout is None
    assert str(got) == "C compile failed: fakecc: error: this compiler is broken"


# -- the command line ------------------------------------------------------------------


def _scalebeam(env: dict, *args: str) -> subprocess.CompletedProcess:
    # the time limit only guards the suite against a hang; no timing is asserted
    return subprocess.run([sys.executable, "-m", "scalebeam_sym", *args], env=env,
                          capture_output=True, text=True, timeout=300)


def test_the_next_command_falls_back_at_once_saying_why_and_how_to_retry(fake):
    _, log = fake("fail")
    env = dict(os.environ)
    argv = ("run", "dry", "--json", "--backend", "c")
    first = _scalebeam(env, *argv)
    assert first.returncode == 0 and json.loads(first.stdout)["backend"] == "numpy"
    reason = "C compile failed: fakecc: error: this compiler is broken"
    assert first.stderr.splitlines() == [
        f"scalebeam: compiling the C backend, once (cached in {fake.cache})",
        f"scalebeam: C backend unavailable ({reason}; remembered: later runs use NumPy at "
        f"once, {cbuild.RETRY_ENV}=1 builds again); using NumPy"]
    assert _attempts(log) == 2
    second = _scalebeam(env, *argv)
    assert second.returncode == 0 and json.loads(second.stdout)["backend"] == "numpy"
    assert second.stderr.splitlines() == [
        f"scalebeam: C backend unavailable ({reason}; remembered from an earlier build: "
        f"{cbuild.RETRY_ENV}=1 builds again); using NumPy"]
    assert _attempts(log) == 2
    third = _scalebeam({**env, cbuild.RETRY_ENV: "1"}, *argv)
    assert third.returncode == 0 and "compiling the C backend" in third.stderr
    assert _attempts(log) == 4
    code = ("from scalebeam_sym.evaluators.backends import get_backend, retry_c_backend\n"
            "retry_c_backend()\nprint(get_backend('auto').name)\n")
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.stdout.strip() == "numpy" and _attempts(log) == 6, proc.stderr
    bad = _scalebeam({**env, cbuild.RETRY_ENV: "yes"}, *argv)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.splitlines() == [f"scalebeam: error: {cbuild.RETRY_ENV} = 'yes' is out "
                                       "of range: valid are 0 and 1"]


# -- the test session: one build, one reason -------------------------------------------

#: tests that need C, through the conftest's one build of the session
C_TESTS = ["tests/evaluators/test_c_selftest.py::test_the_built_library_passes_and_a_wrong_kernel_or_"
           "driver_fails", "tests/evaluators/test_backends.py::test_backends_agree"]


def _pytest(env: dict) -> subprocess.CompletedProcess:
    # one session in one process (-n 0): the session's build and its one reason are
    # what is checked
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-rfs", "-n", "0", "-p",
                           "no:cacheprovider", *C_TESTS], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def test_a_session_whose_build_fails_fails_its_c_tests_with_one_reason(fake):
    _, log = fake("fail")
    env = dict(os.environ)
    proc = _pytest(env)
    out = proc.stdout
    assert proc.returncode == 1 and "2 failed" in out, out
    reason = "C compile failed: fakecc: error: this compiler is broken"
    assert out.count("the C backend did not build; the tests that need it fail: "
                     f"{reason}") == 1, out  # said once, before the tests
    assert out.count(f"\nthe C backend did not build (once for the session): {reason}") \
        == 2, out  # and as the one line of each test's failure
    assert proc.stderr.count("scalebeam: compiling the C backend, once") == 1
    assert "Traceback" not in out and "BuildError" not in out and "skipped" not in out
    assert _attempts(log) == 2  # one build for the session (two flag sets), not one per test
    # the next session reuses the recorded failure and says how to retry
    calls = _calls(log)
    again = _pytest(env)
    assert "2 failed" in again.stdout and _calls(log) == calls
    assert again.stdout.count("remembered from an earlier build: SCALEBEAM_C_RETRY=1") >= 2


def test_a_session_without_a_compiler_skips_its_c_tests_saying_so(fake, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "CC"}
    env["PATH"] = str(tmp_path / "no-such-bin")
    proc = _pytest(env)
    assert proc.returncode == 0 and "2 skipped" in proc.stdout, proc.stdout
    skips = [ln for ln in proc.stdout.splitlines() if ln.startswith("SKIPPED")]
    assert len(skips) == 1 and skips[0].startswith("SKIPPED [2] "), proc.stdout
    assert skips[0].endswith(": no C compiler on PATH (CC, cc, gcc, clang): C backend not "
                             "testable here")
