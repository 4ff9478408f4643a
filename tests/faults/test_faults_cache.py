"""Fault injection for the C cache and the compiler: each case asserts the promise.

The promise: a cached library is loaded only when its build record, size and SHA-256
agree and it passes the known-answer self-test; anything else is discarded (one notice)
and rebuilt once; when no good library can be had, NumPy runs with one notice, the result
says "numpy", and nothing but the record of the failure is left in the cache (the next run
falls back without compiling); a compile has a time limit; ``CC`` may carry flags.
Every case runs in a child process against its own ``SCALEBEAM_CACHE`` (copied from one
seed build), never the user's cache.  Builds use ``CC="<cc> -O0"``: the
fastest compile, and a compiler command with flags in it.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import have_compiler
from scalebeam_sym.evaluators.c import build as cbuild

pytestmark = [pytest.mark.skipif(not have_compiler(), reason="no C compiler: no C cache"),
              pytest.mark.slow]

#: one function changed, the same symbols: M̄_bending = ψ becomes 1.000001 ψ
TAMPER_OLD = "Mbar_bending[sb_0 + sb_i] = sb_a_psi[sb_i];"
TAMPER_NEW = "Mbar_bending[sb_0 + sb_i] = 1.000001*sb_a_psi[sb_i];"

FAKE_CC = '''#!{python}
"""A compiler that misbehaves on purpose ({mode}); it logs every call."""
import os, subprocess, sys
args = sys.argv[1:]
with open({log!r}, "a") as fh:
    fh.write(" ".join(args) + "\\n")
source = next((a for a in args if a.endswith(".c")), None)
if source is None:  # the link of a library's units: what it links was compiled here
    os.execv({real!r}, [{real!r}] + args + {flags!r})
if {mode!r} == "fail":
    sys.stderr.write("fakecc: error: this compiler is broken\\n")
    sys.exit(1)
if {mode!r} == "hang":
    # as cc1 and as do: a temporary in TMPDIR that only a finished compile removes
    open(os.path.join(os.environ.get("TMPDIR", "/tmp"), "ccFAKE.s"), "w").write("; asm")
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(300)"])
    with open({log!r} + ".pid", "a") as fh:
        fh.write(str(child.pid) + "\\n")
    child.wait()
    sys.exit(0)
if {mode!r} == "miscompile":
    text = open(source).read()
    open(source, "w").write(text.replace({old!r}, {new!r}, 1))
if {mode!r} == "empty":
    open(source, "w").write("static int sb_nothing;\\n")
os.execv({real!r}, [{real!r}] + args + {flags!r})  # -O0 last: it wins
'''


def _real_cc() -> list[str]:
    cc = cbuild.compiler_command()
    assert cc is not None
    return [shutil.which(cc[0]), *cc[1:]]


def _env(cache: Path, cc: str | None = None, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("CC", cbuild.TIMEOUT_ENV)}
    env["SCALEBEAM_CACHE"] = str(cache)
    env["CC"] = cc if cc is not None else " ".join([*_real_cc(), "-O0"])
    env.update(extra)
    return env


def _scalebeam(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    # the time limit only guards the suite against a hang; no timing is asserted
    return subprocess.run([sys.executable, "-m", "scalebeam_sym", *args], env=env,
                          capture_output=True, text=True, timeout=300)


def _run_c(env: dict[str, str], backend: str = "c") -> tuple[dict, list[str]]:
    proc = _scalebeam(env, "run", "--json", "--backend", backend)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    return json.loads(proc.stdout), proc.stderr.strip().splitlines()


def _entries(cache: Path) -> list[Path]:
    return sorted(p.parent for p in cache.rglob(cbuild.RECORD))


def _intact(cache: Path) -> None:
    """Every entry verifies, holds one library and no leftover temporary directory."""
    assert _entries(cache)
    for d in _entries(cache):
        rec = json.loads((d / cbuild.RECORD).read_text())
        libs = sorted(d.glob("libscalebeam-*.so"))
        assert [p.name for p in libs] == [rec["library"]]
        assert libs[0].stat().st_size == rec["size"]
        assert hashlib.sha256(libs[0].read_bytes()).hexdigest() == rec["sha256"]
        assert not list(d.glob(".build-*"))


def _nothing_cached(cache: Path) -> None:
    assert not list(cache.rglob("*.so")) and not list(cache.rglob(cbuild.RECORD))
    assert not list(cache.rglob(".build-*"))


@pytest.fixture(scope="module")
def seed(tmp_path_factory):
    """One good build (CC with a flag) and its run: (cache, JSON result)."""
    cache = tmp_path_factory.mktemp("seed") / "cache"
    result, notices = _run_c(_env(cache))
    assert result["backend"] == "c"
    assert notices == [f"scalebeam: compiling the C backend, once (cached in {cache})"]
    _intact(cache)
    return cache, result


@pytest.fixture
def cache(seed, tmp_path):
    """A private copy of the seed cache, and its one entry directory."""
    copy = tmp_path / "cache"
    shutil.copytree(seed[0], copy)
    (entry,) = _entries(copy)
    return copy, entry


@pytest.fixture(scope="module")
def tampered_lib(tmp_path_factory):
    """A library built from the generated source with one function changed."""
    d = tmp_path_factory.mktemp("tampered")
    source, header = cbuild.sources()
    assert source.count(TAMPER_OLD) == 1
    (d / "scalebeam.c").write_text(source.replace(TAMPER_OLD, TAMPER_NEW), "utf-8")
    (d / "scalebeam.h").write_text(header, "utf-8")
    subprocess.run([*_real_cc(), *cbuild.CFLAGS, "-O0", "-o", "lib.so", "scalebeam.c", "-lm"],
                   cwd=d, check=True, capture_output=True)
    return d / "lib.so"


def _install(entry: Path, lib_bytes: bytes) -> None:
    """Replace the entry's library by ``lib_bytes`` with a consistent build record, as a
    broken build that completed would have left it."""
    rec = json.loads((entry / cbuild.RECORD).read_text())
    for old in entry.glob("libscalebeam-*.so"):
        old.unlink()
    sha = hashlib.sha256(lib_bytes).hexdigest()
    rec.update(library=f"libscalebeam-{sha[:16]}.so", size=len(lib_bytes), sha256=sha)
    (entry / rec["library"]).write_bytes(lib_bytes)
    (entry / cbuild.RECORD).write_text(json.dumps(rec))


def _fake_cc(tmp_path: Path, mode: str) -> tuple[str, Path]:
    log = tmp_path / f"fakecc-{mode}.log"
    real = _real_cc()
    script = tmp_path / f"fakecc-{mode}"
    script.write_text(FAKE_CC.format(python=sys.executable, mode=mode, log=str(log),
                                     real=real[0], flags=real[1:] + ["-O0"], old=TAMPER_OLD,
                                     new=TAMPER_NEW), "utf-8")
    script.chmod(0o755)
    return str(script), log


def _assert_rebuilt(cache_dir: Path, seed_result: dict, env: dict, why: str) -> None:
    result, notices = _run_c(env)
    assert result["backend"] == "c"
    assert result["RED"] == seed_result["RED"] and result["Mbar"] == seed_result["Mbar"]
    assert len(notices) == 1 and "discarded the cached C library" in notices[0], notices
    assert why in notices[0], notices
    _intact(cache_dir)
    # and the next run loads the rebuilt library silently
    again, notices = _run_c(env)
    assert again["backend"] == "c" and notices == []


# -- a broken cache is discarded and rebuilt ------------------------------------------


def test_truncated_library_is_never_mapped_and_is_rebuilt(seed, cache):
    copy, entry = cache
    (lib,) = entry.glob("libscalebeam-*.so")
    data = lib.read_bytes()
    lib.write_bytes(data[: len(data) // 2])  # mapped, this would end the process (SIGBUS)
    _assert_rebuilt(copy, seed[1], _env(copy), "size")


def test_library_without_its_build_record_is_rebuilt(seed, cache):
    copy, entry = cache
    (entry / cbuild.RECORD).unlink()  # a crash between the two renames of a build
    _assert_rebuilt(copy, seed[1], _env(copy), "without its build record")


def test_malformed_build_record_is_rebuilt(seed, cache):
    copy, entry = cache
    (entry / cbuild.RECORD).write_bytes(b"\xff\x00 not json")
    _assert_rebuilt(copy, seed[1], _env(copy), "build record")


def test_tampered_library_fails_its_hash_and_is_rebuilt(seed, cache, tampered_lib):
    copy, entry = cache
    (lib,) = entry.glob("libscalebeam-*.so")
    data = tampered_lib.read_bytes()
    lib.write_bytes(data)  # the record still describes the good library
    why = "SHA-256" if len(data) == lib.stat().st_size == json.loads(
        (entry / cbuild.RECORD).read_text())["size"] else "size"
    _assert_rebuilt(copy, seed[1], _env(copy), why)


def test_tampered_library_with_a_consistent_record_fails_the_self_test(seed, cache,
                                                                        tampered_lib):
    copy, entry = cache
    _install(entry, tampered_lib.read_bytes())
    _assert_rebuilt(copy, seed[1], _env(copy), "self-test failed: Mbar_bending")


def test_library_with_the_wrong_symbols_is_rebuilt(seed, cache, tmp_path):
    copy, entry = cache
    (tmp_path / "other.c").write_text("int sb_nothing;\n")
    subprocess.run([*_real_cc(), "-shared", "-fPIC", "-o", "other.so", "other.c"],
                   cwd=tmp_path, check=True, capture_output=True)
    _install(entry, (tmp_path / "other.so").read_bytes())
    _assert_rebuilt(copy, seed[1], _env(copy), "does not load")


# -- no good library can be had: NumPy, one notice, nothing cached ---------------------


def _assert_numpy_fallback(env: dict, cache_dir: Path, why: str,
                           remembered: bool = True) -> list[str]:
    """Both runs give NumPy with one notice; with ``remembered`` the first compiles (and
    says so) and records the failure, and the second only reads the record."""
    reference, _ = _run_c(env, backend="numpy")
    for k, backend in enumerate(("c", "auto")):
        result, notices = _run_c(env, backend)
        assert result["backend"] == "numpy"
        assert result["RED"] == reference["RED"]
        if remembered and k == 0:
            assert notices[0].startswith("scalebeam: compiling the C backend, once ("), notices
            notices = notices[1:]
        assert len(notices) == 1, notices
        assert notices[0].startswith("scalebeam: C backend unavailable (")
        assert notices[0].endswith("; using NumPy") and why in notices[0], notices
        if remembered:
            assert ("; remembered: later runs use NumPy at once" if k == 0 else
                    "; remembered from an earlier build: SCALEBEAM_C_RETRY=1") in notices[0]
    _nothing_cached(cache_dir)
    assert bool(list(cache_dir.rglob(cbuild.FAILURE))) == remembered
    return notices


def test_failing_compiler_gives_numpy_and_one_notice(tmp_path):
    cc, log = _fake_cc(tmp_path, "fail")
    cache_dir = tmp_path / "cache"
    _assert_numpy_fallback(_env(cache_dir, cc), cache_dir,
                           "C compile failed: fakecc: error: this compiler is broken")


def test_compiler_that_builds_an_empty_library_gives_numpy(tmp_path):
    cc, _ = _fake_cc(tmp_path, "empty")
    cache_dir = tmp_path / "cache"
    _assert_numpy_fallback(_env(cache_dir, cc), cache_dir, "does not load")


def test_miscompiling_compiler_is_caught_by_the_self_test(tmp_path):
    cc, log = _fake_cc(tmp_path, "miscompile")
    cache_dir = tmp_path / "cache"
    _assert_numpy_fallback(_env(cache_dir, cc), cache_dir, "self-test failed: Mbar_bending")


def test_hanging_compiler_is_stopped_at_the_time_limit(tmp_path):
    cc, log = _fake_cc(tmp_path, "hang")
    cache_dir = tmp_path / "cache"
    env = _env(cache_dir, cc, **{cbuild.TIMEOUT_ENV: "1"})
    result, notices = _run_c(env)
    assert result["backend"] == "numpy"
    assert len(notices) == 2 and "did not finish within 1 s (SCALEBEAM_CC_TIMEOUT)" \
        in notices[1], notices
    # one attempt only (a hang is not retried with other flags): the units it started at
    # once, all with the first flag set, and every compiler's child is gone
    calls = log.read_text().splitlines()
    assert 1 <= len(calls) <= cbuild.build_jobs(), calls
    assert all("-march=native" in c for c in calls), calls
    pids = Path(str(log) + ".pid").read_text().split()
    # a compiler killed before it started its child logged a call and left no pid
    assert 1 <= len(pids) <= len(calls) and not any(_alive(int(p)) for p in pids)
    _nothing_cached(cache_dir)
    # the next run does not wait for the time limit again: it falls back at once
    result, notices = _run_c(env)
    assert result["backend"] == "numpy" and len(log.read_text().splitlines()) == len(calls)
    assert len(notices) == 1 and "remembered from an earlier build: SCALEBEAM_C_RETRY=1 or " \
        "a larger SCALEBEAM_CC_TIMEOUT builds again" in notices[0], notices


def _alive(pid: int) -> bool:
    """Running, not merely a zombie waiting for a reaper that is not ours."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_during_a_build_stops_the_compiler_and_leaves_nothing(tmp_path, sig, code):
    cc, log = _fake_cc(tmp_path, "hang")
    cache_dir = tmp_path / "cache"
    pid_file = Path(str(log) + ".pid")
    tmpdir = tmp_path / "tmp"
    tmpdir.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "scalebeam_sym", "run", "--json",
                             "--backend", "c"], env=_env(cache_dir, cc, TMPDIR=str(tmpdir)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # wait until the compiler runs (a guard against a hang, not a timing assertion)
        for _ in range(600):
            if pid_file.exists() and pid_file.read_text():
                break
            if proc.poll() is not None:
                break
            time.sleep(0.1)
        assert pid_file.exists(), proc.communicate()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code and out == "" and "Traceback" not in err, err
    assert not any(_alive(int(p)) for p in pid_file.read_text().split())
    assert not list(tmpdir.iterdir())  # the compiler's temporaries went with its build
    _nothing_cached(cache_dir)
    assert not list(cache_dir.rglob(cbuild.FAILURE))  # an interrupt is not a failed build


def test_a_dead_builds_temporary_directory_is_removed_by_the_next_build(tmp_path,
                                                                      monkeypatch):
    monkeypatch.setenv("SCALEBEAM_CACHE", str(tmp_path / "cache"))
    source, header = cbuild.sources()
    entry = cbuild.entry(_real_cc() + ["-O0"], cbuild.CFLAGS, source, header)
    dead = entry.directory / ".build-dead"
    live = entry.directory / ".build-live"
    for d in (dead, live):
        d.mkdir(parents=True)
        (d / "scalebeam.c").write_text("half a file")
    old = dead.stat().st_mtime - 2 * cbuild.STALE_BUILD_AGE
    os.utime(dead, (old, old))
    entry.build(timeout=cbuild.DEFAULT_TIMEOUT)
    assert not dead.exists() and live.exists()  # a live build's directory is not touched
    lib, reason = entry.verified()
    assert lib is not None and reason == ""


def test_unwritable_cache_location_gives_numpy(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    cache_dir = blocker / "cache"
    _assert_numpy_fallback(_env(cache_dir), tmp_path, "cannot write the C cache",
                           remembered=False)


def test_failed_build_is_not_retried_within_a_process(tmp_path):
    cc, log = _fake_cc(tmp_path, "fail")
    code = ("from scalebeam_sym.evaluators.backends import get_backend, BuildError\n"
            "names = [get_backend(b).name for b in ('c', 'auto', 'c', 'auto', 'c')]\n"
            "try:\n    get_backend('c', fallback=False)\n    raised = False\n"
            "except BuildError:\n    raised = True\n"
            "print(names, raised)\n")
    proc = subprocess.run([sys.executable, "-c", code], env=_env(tmp_path / "cache", cc),
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "['numpy', 'numpy', 'numpy', 'numpy', 'numpy'] True"
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 2 and "compiling the C backend" in lines[0], lines
    # built once per flag set (-march=native, then portable; the units started at once
    # before the first failure stopped the set), never again
    calls = log.read_text().splitlines()
    native = [c for c in calls if "-march=native" in c]
    assert 1 <= len(native) <= cbuild.build_jobs() and 1 <= len(calls) - len(native) \
        <= cbuild.build_jobs(), calls
    assert calls == native + [c for c in calls if c not in native], calls


def test_sweep_with_a_failing_compiler_notices_once_and_reports_numpy(tmp_path):
    cc, _ = _fake_cc(tmp_path, "fail")
    proc = _scalebeam(_env(tmp_path / "cache", cc), "sweep", "--vary", "eta=3:6:3",
                      "--json", "--backend", "c")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["stats"]["backend"] == "numpy"
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 2 and "compiling the C backend" in lines[0], lines
    assert "C backend unavailable" in lines[1]


# -- the compiler command and its time limit -------------------------------------------


def test_cc_may_carry_flags(seed):
    cache_dir, result = seed
    (entry,) = _entries(cache_dir)
    rec = json.loads((entry / cbuild.RECORD).read_text())
    assert rec["cc"] == [*_real_cc(), "-O0"] and result["backend"] == "c"


def test_auto_is_c_when_a_compiler_works_and_says_nothing(seed, cache):
    result, notices = _run_c(_env(cache[0]), backend="auto")
    assert result["backend"] == "c" and notices == []
    # the default of the command is auto
    proc = _scalebeam(_env(cache[0]), "run", "--json")
    assert json.loads(proc.stdout)["backend"] == "c" and proc.stderr == ""


def test_auto_without_a_compiler_says_which_and_why(tmp_path):
    env = _env(tmp_path / "cache")
    del env["CC"]
    env["PATH"] = str(tmp_path / "empty-bin")
    result, notices = _run_c(env, backend="auto")
    assert result["backend"] == "numpy"
    assert notices == ["scalebeam: C backend unavailable (no C compiler found (set CC)); "
                       "using NumPy"]


@pytest.mark.parametrize("value", ["abc", "0", "-5", "inf", "nan"])
def test_bad_time_limit_is_an_input_error(tmp_path, value):
    env = _env(tmp_path / "cache", **{cbuild.TIMEOUT_ENV: value})
    proc = _scalebeam(env, "run", "--json", "--backend", "c")
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "SCALEBEAM_CC_TIMEOUT" in lines[0] and "(0, inf)" in lines[0]


def test_time_limit_default_and_override(monkeypatch):
    monkeypatch.delenv(cbuild.TIMEOUT_ENV, raising=False)
    assert cbuild.build_timeout() == cbuild.DEFAULT_TIMEOUT == 120.0
    monkeypatch.setenv(cbuild.TIMEOUT_ENV, "2.5")
    assert cbuild.build_timeout() == 2.5


def test_cc_with_flags_is_split_and_a_missing_one_reported(monkeypatch, tmp_path):
    real = _real_cc()
    monkeypatch.setenv("CC", f"{real[0]} -O1 -DX='a b'")
    assert cbuild.compiler_command() == [real[0], "-O1", "-DX=a b"]
    monkeypatch.setenv("CC", f"{tmp_path / 'no-such-cc'} -O2")
    assert cbuild.compiler_command() is None
    assert "no-such-cc -O2 not found" in cbuild.missing_compiler_reason()
