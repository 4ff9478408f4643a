"""Each load's schema is the whole story of its results: every scalar of a run is a key of
its schema's run layout, every column of a sweep has its unit from the schema (or is a
derivative d<q>_d<p>), and the sweep's columns are the flat view of what its run shows."""
import numpy as np
import pytest

from scalebeam_sym.analysis.run import run
from scalebeam_sym.analysis.sensitivity import gradient_input
from scalebeam_sym.scene.scene import load_scene
from scalebeam_sym.sweeps.driver import sweep

SCENES = {
    "default": ({"eta": [4.0, 5.0]}, True),
    "sine": ({"eta": [4.0, 5.0]}, True),
    "dry": ({"eta": [4.0, 5.0]}, False),
    "free": ({"amplitude": [0.15]}, False),
}


@pytest.fixture(scope="module", params=list(SCENES))
def evaluated(request):
    vary, gradients = SCENES[request.param]
    scene = load_scene(request.param)
    if scene.loading.pointwise:  # a ring-down per point: a short one
        scene = load_scene({"effects": list(scene.effects), "fluid": {"model": "newtonian"},
                            "load": {"kind": scene.load, "amplitude": 0.15, "periods": 3}})
    return scene, run(scene, backend="numpy"), sweep(scene, vary, backend="numpy",
                                                     workers=1, gradients=gradients)


def test_every_scalar_of_a_run_is_in_its_schema(evaluated):
    scene, result, _ = evaluated
    schema = scene.loading.schema
    layout = set(schema.run_order)
    assert set(result.scalars) <= layout, set(result.scalars) - layout


def test_every_column_has_its_unit_from_the_schema(evaluated):
    scene, _, swept = evaluated
    schema = scene.loading.schema
    for column in swept.results:
        unit = schema.unit(column)
        assert unit is not None or gradient_input(column), column
        assert swept.units[column] == (unit or swept.units[column])
    if "frequency_positive" in swept.results:  # 2 pi over a cycle's length
        assert swept.units["frequency_positive"] == "rad/s"
    if "psi_engage" in swept.results:
        assert swept.units["psi_engage"] == "rad"


def test_the_sweep_shows_what_the_schema_gives_the_sweep(evaluated):
    scene, result, swept = evaluated
    schema = scene.loading.schema
    for column in swept.results:
        if gradient_input(column) or column == "converged":
            continue
        # a column is a quantity's value, error or part, each declared for the sweep
        q = max((q for q in schema.quantities if column == q.name or
                 column.startswith(q.name + "_")), key=lambda q: len(q.name))
        if column == q.name:
            assert "sweep" in q.shown
        elif column == f"{q.name}_error":
            assert "sweep" in q.error
        else:
            assert "sweep" in q.parts
            assert column[len(q.name) + 1:] in result.scalars[q.run_parts_key]
        assert np.asarray(swept.results[column]).shape == swept.shape
