"""The typed scene (model.scenes.typed): frozen dataclasses, one per section, made from
the one schema; each key's value is the validated scene's, or the documented default."""
import dataclasses

import pytest

from model.scenes import load, schema, typed
from model.scenes.load import load_scene
from model.scenes.schema import SceneError
from model.scenes.typed import load_typed_scene, typed_scene


@pytest.mark.parametrize("name", load.available_scenes())
def test_every_scene_file_types_with_the_validated_values(name):
    plain = load_scene(name)
    scene = typed_scene(plain)
    assert scene.name == plain["name"] and scene.effects == tuple(plain["effects"])
    for section, keys in schema.SCHEMA.items():
        value = getattr(scene, section)
        if section not in plain:
            assert value is None
            continue
        for key in keys:
            expected = plain[section].get(key, typed.key_default(section, key))
            expected = tuple(expected) if isinstance(expected, list) else expected
            assert getattr(value, key) == expected, f"{section}.{key}"


def test_defaults_absent_keys_and_overrides():
    scene = load_typed_scene("at-repose", ["loading.target=0.5", "mesh.refine=2"])
    assert scene.loading.target == 0.5 and scene.mesh.refine == 2.0
    # the loading keys the scene leaves out read as README's key reference says
    plain = load_typed_scene("below-repose")
    assert (plain.loading.mode, plain.loading.target, plain.loading.collapse_rtol) == ("steps", 1.0, 0.01)
    assert plain.loading.initial_factor == 1.0 and plain.loading.collapse_load == "gravity"
    assert plain.construction is None and not plain.layered and plain.probe is None
    assert plain.has("plasticity") and not plain.has("body_force_probe")
    assert load_typed_scene("surface-probe").has("body_force_probe")
    assert load_typed_scene("below-repose", ["material.dilatancy_deg=10"]).material.dilatancy_deg == 10.0


def test_sections_are_frozen_and_lists_become_tuples():
    scene = load_typed_scene("below-repose", ["construction.mode=layers", 'effects=["gravity", "plasticity", '
                                                                          '"construction"]'])
    assert scene.layered and scene.construction.layers == 5 and scene.construction.conforming_mesh is True
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.material.E = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.loading = None
    assert isinstance(scene.effects, tuple)
    assert scene.data["material"]["E"] == scene.material.E     # the plain form travels along


def test_a_dict_that_was_not_validated_is_refused():
    with pytest.raises(SceneError, match="validate"):
        typed_scene({"name": "x", "effects": []})
    plain = load_scene("below-repose")
    plain["material"]["frictoin_deg"] = 30.0
    with pytest.raises(SceneError, match="material"):
        typed_scene(plain)


def test_the_field_metadata_is_the_key_reference():
    rows = {r["key"]: r for r in schema.key_reference()}
    for section, cls in typed.SECTION_CLASSES.items():
        for f in dataclasses.fields(cls):
            row = rows[f"{section}.{f.name}"]
            assert f.metadata["meaning"] == row["meaning"] and f.metadata["allowed"] == row["allowed"]


@pytest.mark.parametrize("name", [n for n in load.available_scenes() if "domain" not in load_scene(n)])
def test_every_pile_scene_builds_its_problem_from_the_typed_sections(name):
    """A key the scene leaves out reads its documented default (solver.nonlinear_solver:
    newton), so the pieces built from the sections are those of the plain scene."""
    from model.runs.pile_problem import problem_from_scene

    problem = problem_from_scene(load_typed_scene(name))
    assert problem.newton.nonlinear_solver == "newton" and problem.newton.petsc_options == {}
    assert problem.newton.rtol == load_scene(name)["solver"]["rtol"]


def test_tables_are_read_only():
    scene = load_typed_scene("at-repose", ["solver.nonlinear_solver=snes", "solver.linear_solver=mumps",
                                           'solver.petsc_options={snes_linesearch_type = "bt"}'])
    assert dict(scene.solver.petsc_options) == {"snes_linesearch_type": "bt"}
    with pytest.raises(TypeError):
        scene.solver.petsc_options["snes_max_it"] = 3
