"""Scenarios from Python: built-ins, TOML, dotted keys, and the refusals of ``--set``."""

import numpy as np
import pytest

import altruist


def test_builtin_values_read_by_dotted_key():
    s = altruist.Scenario.builtin("extractor")
    assert s.name == "extractor"
    assert s.robots == 50
    assert s["robots.count"] == 50
    assert s["model.alpha"] == 0.7  # as the TOML writes it, not the f32 widened
    assert s["features.sliding"] is True
    assert isinstance(s["world.mines"], list) and len(s["world.mines"]) == 3
    assert "world.mines[0].radius" in s.keys()
    assert "model.alpha" in s and "model.alhpa" not in s
    assert set(altruist.Scenario.builtin_names()) == {"extractor", "corridor", "extractor-large"}


def test_set_changes_values_like_the_command_line():
    s = altruist.Scenario.builtin("corridor")
    s.set("model.alpha", 0.4)
    s["robots.wall_reaction"] = "reflect"
    s.set("world.mines[0].radius", 2)  # an int where a float is expected, as --set accepts
    s.set("features.sliding", False)
    assert s["model.alpha"] == 0.4
    assert s["robots.wall_reaction"] == "reflect"
    assert s["world.mines[0].radius"] == 2.0
    assert s["features.sliding"] is False
    s.set("model.alpha", np.float32(0.5))
    s.set("robots.count", np.int64(12))
    s.set("features.sliding", np.bool_(True))
    assert (s["model.alpha"], s["robots.count"], s["features.sliding"]) == (0.5, 12, True)


def test_toml_round_trip_and_copies():
    s = altruist.Scenario.builtin("extractor")
    s.set("model.alpha", 0.25)
    back = altruist.Scenario.from_toml(s.to_toml())
    assert back == s
    c = s.copy()
    c.set("model.alpha", 0.5)
    assert s["model.alpha"] == 0.25 and c != s
    assert s.to_dict()["model"]["alpha"] == 0.25


def test_unknown_key_is_a_value_error_naming_it():
    s = altruist.Scenario.builtin("extractor")
    with pytest.raises(ValueError, match=r"unknown parameter `model\.alhpa`"):
        s.set("model.alhpa", 0.2)
    with pytest.raises(KeyError, match=r"unknown parameter `robots\.nope`"):
        s["robots.nope"]


def test_out_of_range_value_says_what_is_allowed():
    s = altruist.Scenario.builtin("extractor")
    with pytest.raises(ValueError) as e:
        s.set("model.alpha", 2)
    assert "model.alpha" in str(e.value) and "allowed 0 ≤ alpha ≤ 1" in str(e.value)
    assert s["model.alpha"] == 0.7, "a refused value leaves the scenario unchanged"


def test_wrong_type_and_bad_index():
    s = altruist.Scenario.builtin("extractor")
    with pytest.raises(ValueError, match="is not a float"):
        s.set("model.alpha", "high")
    with pytest.raises(ValueError, match="no element 9"):
        s.set("world.mines[9].radius", 1.0)
    with pytest.raises(TypeError, match="cannot use a object"):
        s.set("model.alpha", object())


def test_malformed_toml_gives_line_and_column():
    with pytest.raises(ValueError, match=r"^2:\d+: "):
        altruist.Scenario.from_toml('name = "x"\n[world\n')
    with pytest.raises(ValueError, match="unknown field `bogus`"):
        altruist.Scenario.from_toml(altruist.Scenario.builtin("extractor").to_toml() + "\nbogus = 1\n")


def test_unknown_builtin_lists_the_names():
    with pytest.raises(ValueError, match="unknown scenario `nope`: expected one of extractor, corridor"):
        altruist.Scenario.builtin("nope")


def test_robot_count_grows_the_large_world():
    s = altruist.Scenario.builtin("extractor-large")
    small = s["world.map"]
    s.set_robot_count(40_000)
    assert s.robots == 40_000
    assert s["world.map"] != small
    with pytest.raises(ValueError):
        s.set_robot_count(0)
