"""The parameter tree: defaults, typed overrides from strings, validation and serialization."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Literal

import pytest

from pico_stack.errors import ParamError
from pico_stack.params import (
    Params,
    apply_overrides,
    get_param,
    param_keys,
    params_from_dict,
    params_to_dict,
    parse_override,
)


def test_defaults_follow_the_seed() -> None:
    p = Params()
    assert p.perception.min_line_length == 20  # the corrected 2020 value (50 failed)
    assert p.control.max_vx == 0.5
    assert p.control.max_vy == 0.5
    assert p.control.max_va == 1.2
    for key in (
        "perception.dgap",
        "perception.dedge",
        "perception.min_gap_size",
        "perception.gap_margin",
        "control.turn_in_place_angle",
        "control.follow_wall.wall_distance",
        "control.follow_wall.lookahead",
    ):
        assert key in param_keys()


def test_override_parses_each_type() -> None:
    p = apply_overrides(
        Params(),
        [
            "perception.min_line_length=50",
            "perception.dgap=0.25",
            "control.follow_wall.side=left",
        ],
    )
    assert p.perception.min_line_length == 50
    assert p.perception.dgap == 0.25
    assert p.control.follow_wall.side == "left"
    assert Params().perception.min_line_length == 20  # the original is untouched
    q = apply_overrides(Params(), {"perception.min_line_length": " 30 "})
    assert get_param(q, "perception.min_line_length") == 30


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("perception.nope=1", "unknown parameter 'perception.nope'"),
        ("perception=1", "is a group"),
        ("perception.dgap.x=1", "unknown parameter"),
        ("perception.min_line_length=2.5", "perception.min_line_length: '2.5' is not a int"),
        ("perception.dgap=abc", "perception.dgap: 'abc' is not a float"),
        ("perception.dgap=nan", "perception.dgap: 'nan' must be finite"),
        ("perception.dgap=-inf", "perception.dgap: '-inf' must be finite"),
        ("perception.dgap=-1", "must be > 0.0"),
        ("perception.min_line_length=1", "must be >= 2"),
        ("control.follow_wall.side=up", "is not a one of 'left', 'right'"),
        ("novalue", "expected KEY=VALUE"),
    ],
)
def test_bad_override_is_one_clear_line(override: str, message: str) -> None:
    with pytest.raises(ParamError, match=message.replace("(", r"\(").replace(")", r"\)")) as err:
        apply_overrides(Params(), [override])
    assert "\n" not in str(err.value)


@dataclass(frozen=True, slots=True)
class _Sub:
    flag: bool = False
    weights: tuple[float, ...] = (1.0, 2.0)
    pair: tuple[int, str] = (1, "a")
    mode: Literal["x", "y"] = "x"


@dataclass(frozen=True, slots=True)
class _Tree:
    """A tree like a later stack would add (e.g. a localization subtree)."""

    base: Params = field(default_factory=Params)
    extra: _Sub = field(default_factory=_Sub)


def test_generic_tree_bool_and_tuple_parsing() -> None:
    t = apply_overrides(
        _Tree(),
        [
            "extra.flag=true",
            "extra.weights=0.5, 1.5,2",
            "extra.pair=(3, b)",
            "base.perception.dedge=0.1",
            "extra.weights=[]",
        ],
    )
    assert t.extra.flag is True
    assert t.extra.weights == ()
    assert t.extra.pair == (3, "b")
    assert t.base.perception.dedge == 0.1
    for text in ("yes", "1", "on", "TRUE"):
        assert apply_overrides(_Tree(), [f"extra.flag={text}"]).extra.flag is True
    with pytest.raises(ParamError, match=r"extra\.flag"):
        apply_overrides(_Tree(), ["extra.flag=maybe"])
    with pytest.raises(ParamError, match=r"extra\.pair"):
        apply_overrides(_Tree(), ["extra.pair=1,2,3"])


def test_round_trip_through_json() -> None:
    p = apply_overrides(_Tree(), ["extra.weights=3,4", "base.control.max_va=1.0"])
    d = params_to_dict(p)
    text = json.dumps(d)
    assert params_from_dict(json.loads(text), _Tree) == p
    assert list(d) == ["base", "extra"]
    assert params_from_dict(params_to_dict(Params())) == Params()
    assert params_from_dict({}) == Params()


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"perception": {"dgap": "0.2"}}, "perception.dgap: '0.2' is not a float"),
        ({"perception": {"min_line_length": True}}, "is not a int"),
        ({"perception": {"bogus": 1}}, "unknown parameter 'perception.bogus'"),
        ({"perception": 3}, "expected an object"),
        ({"perception": {"dgap": 0.0}}, "must be > 0.0"),
    ],
)
def test_from_dict_validates(data: dict[str, object], message: str) -> None:
    with pytest.raises(ParamError, match=message):
        params_from_dict(data)


def test_parse_override() -> None:
    assert parse_override("a.b=c=d") == ("a.b", "c=d")
    with pytest.raises(ParamError):
        parse_override("=3")


def test_hospital_planning_and_potential_field_sections() -> None:
    p = Params()
    assert p.robot.width_m == 0.36  # the 2020 footprint
    assert p.planning.links.mode == "per_second"
    assert p.potential_field.radius_m == 0.70
    for key in (
        "robot.max_backward_mps",
        "planning.links.increment_m",
        "planning.links.increment_m_per_s",
        "planning.links.broken_cost_m",
        "planning.links.soft_reset_below_m",
        "potential_field.repulsive_gain",
        "potential_field.personal_margin_m",
    ):
        assert key in param_keys()
    q = apply_overrides(p, ["planning.links.mode=per_iteration", "potential_field.radius_m=0.5"])
    assert q.planning.links.mode == "per_iteration"
    assert q.potential_field.radius_m == 0.5
    with pytest.raises(ParamError, match="is not a one of 'per_iteration', 'per_second'"):
        apply_overrides(p, ["planning.links.mode=per_minute"])
    assert params_from_dict(params_to_dict(q)) == q
