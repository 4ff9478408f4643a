"""Scene input that no scene needs is refused in one line, fast, before the TOML parser
sees it: a dotted key or table header of more parts than any scene has (the parser takes
quadratic time in them), arrays nested past any scene (the parser recurses per level), a
pipe that gives nothing to read, and a law of one's own written for a film whose model is
another (it would be ignored)."""
import os

import pytest

import scalebeam_sym as sb
from scalebeam_sym.cli.app import main
from scalebeam_sym.scene.scene import MAX_KEY_PARTS, MAX_NESTING, SceneError, load_scene


@pytest.mark.parametrize("text, words", [
    ("a" + ".a" * 50_000 + " = 1\n", "dotted key"),
    ("[" + ".".join(["a"] * 50_000) + "]\nx = 1\n", "dotted key"),
    ("x = " + "[" * 100_000 + "]" * 100_000 + "\n", "nests"),
    ("x = " + "{a = " * 5_000 + "1" + "}" * 5_000 + "\n", "nests"),
])
def test_a_pathological_scene_is_refused_in_one_line(text, words):
    with pytest.raises(SceneError) as info:
        load_scene(text)
    assert words in str(info.value) and "\n" not in str(info.value)


def test_the_bounds_leave_room_for_every_real_scene():
    deep = "x = " + "[" * MAX_NESTING + "1" + "]" * MAX_NESTING + "\n"
    with pytest.raises(SceneError) as info:  # as deep as allowed: the key is unknown,
        load_scene(deep)                     # so the parser did read it
    assert "nests" not in str(info.value)
    dotted = ".".join(["a"] * MAX_KEY_PARTS) + " = 1\n"
    with pytest.raises(SceneError) as info:
        load_scene(dotted)
    assert "dotted key" not in str(info.value)
    # numbers, strings with dots, arrays of floats: as any scene writes them
    s = load_scene('effects = ["bending", "scales", "fluid"]\n[scales]\neta = 5.5\n'
                   '[output]\nwrite = ["json"]\n# a comment. with. dots. a. b. c. d. e. f.\n'
                   '[fluid]\nmu0 = 1.0e-2\n')
    assert s.user["scales.eta"] == 5.5


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_a_pipe_without_a_writer_is_not_an_empty_scene(tmp_path, capsys):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    assert main(["run", str(fifo), "--backend", "numpy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a regular file" in err


def test_an_empty_regular_file_is_still_a_scene_of_defaults(tmp_path):
    (tmp_path / "empty.toml").write_text("")
    s = load_scene(tmp_path / "empty.toml")
    assert s.name == "empty" and s.user == {}


def test_a_law_for_a_film_of_another_model_is_refused():
    with pytest.raises(SceneError) as info:
        sb.load_scene({"fluid": {"viscosity": "mu0*2"}})
    msg = str(info.value)
    assert "fluid.viscosity" in msg and "custom" in msg and "\n" not in msg
    assert info.value.key == "fluid.viscosity"
