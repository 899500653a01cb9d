"""The world registry (mbnav.sim.worlds): every world module registers with it."""

import inspect
from pathlib import Path

import pytest
import yaml

import mbnav.sim
from mbnav.sim import worlds
from mbnav.sim.world import World

CONF = Path(__file__).resolve().parents[2] / "conf" / "world"


def test_every_world_is_registered_with_its_knobs():
    assert sorted(worlds.WORLDS) == ["apartment", "apartment_textured", "empty", "tussocks"]
    assert mbnav.sim.WORLDS is worlds.WORLDS and mbnav.sim.make_world is worlds.make_world
    for name, builder in worlds.WORLDS.items():
        # The options a world takes are keywords of its builder, after the seed.
        params = list(inspect.signature(builder).parameters)
        assert params[0] == "seed", name
        assert set(worlds.WORLD_OPTIONS.get(name, ())) <= set(params[1:]), name


def test_every_world_config_names_a_registered_world_and_only_its_knobs():
    for path in sorted(CONF.glob("*.yaml")):
        node = yaml.safe_load(path.read_text())
        assert node["name"] in worlds.WORLDS, path.name
        # The knobs it sets (the others are null: they belong to other worlds).
        keys = {k for k, v in node.items() if v is not None} - {"defaults", "name", "seed"}
        assert keys == set(worlds.WORLD_OPTIONS.get(node["name"], ())), path.name


def test_make_world_builds_the_registered_builder():
    w = worlds.make_world("apartment_textured", 1, texel_size=0.03)
    assert isinstance(w, World) and w.name == "apartment_textured" and w.seed == 1
    assert w.to_dict() == worlds.WORLDS["apartment_textured"](1, texel_size=0.03).to_dict()


def test_bad_names_and_knobs_are_refused_in_one_line():
    with pytest.raises(ValueError, match=r"^world='moon' is invalid: must be one of \['apartment'"):
        worlds.make_world("moon")
    with pytest.raises(ValueError, match=r"^world.n_tussocks=5 is invalid: world='apartment' "
                                         r"takes no options$"):
        worlds.make_world("apartment", 0, n_tussocks=5)


def test_a_name_registers_once():
    with pytest.raises(ValueError, match=r"^world='tussocks' is invalid: must be a name not yet "
                                         r"registered \(taken by mbnav.sim.tussocks.tussocks\)$"):
        worlds.register_world("tussocks", lambda seed: None)
    # Registering the same builder again (a module imported twice) changes nothing.
    before = dict(worlds.WORLDS), dict(worlds.WORLD_OPTIONS)
    worlds.register_world("tussocks", worlds.WORLDS["tussocks"], worlds.WORLD_OPTIONS["tussocks"])
    assert (worlds.WORLDS, worlds.WORLD_OPTIONS) == before
