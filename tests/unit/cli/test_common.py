""":mod:`cpva_mbs.cli.common`: the time-option check, the default output folder, strict JSON,
``--set FIELD=VALUE`` parsing and the shared help texts as ``--help`` shows them."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from cpva_mbs.cli.common import (FULL_HISTORY_HELP, NO_LIMITS_HELP, RAMP_WINDOW_HELP, check_positive_seconds,
                                 default_out_dir, parse_set, strict_json)
from cpva_mbs.core.errors import ModelError


@pytest.mark.parametrize("value", [None, 1e-9, 0.5, 40.0, 1e9])
def test_a_positive_finite_time_or_none_passes(value):
    assert check_positive_seconds("--end-time", value) is None


@pytest.mark.parametrize("value", [0.0, -0.0, -1.0, math.nan, math.inf, -math.inf])
def test_a_time_not_above_zero_or_not_finite_is_refused_naming_the_flag(value):
    with pytest.raises(ModelError) as info:
        check_positive_seconds("--step", value)
    assert info.value.field == "--step"
    assert str(info.value) == f"--step: expected a positive number of seconds, got {value!r}"


@pytest.mark.parametrize("model, suffix, expected", [
    ("models/a/pm_order1.toml", "linear", "pm_order1_linear"),
    ("x_optimize.toml", "optimize", "x_optimize"),          # the suffix once
    ("x_optimize_v2.toml", "optimize", "x_optimize_v2_optimize"),  # only a trailing suffix counts
    ("startup.toml", "startup", "startup_startup"),          # a stem equal to the suffix has no "_startup"
    (Path("/abs/dir/m.toml"), "run_up", "m_run_up"),         # the folder is relative to where it runs
])
def test_default_out_dir_is_results_and_the_stem_with_its_suffix_once(model, suffix, expected):
    assert default_out_dir(model, suffix) == Path("results") / expected


def test_strict_json_turns_nan_and_inf_into_null_and_says_where():
    data = {"a": 1.5, "b": math.nan, "nested": {"c": [1.0, math.inf]}, "s": "text"}
    out = strict_json(data)
    text = json.dumps(out, allow_nan=False)  # would raise on a NaN left behind
    back = json.loads(text)
    assert back["a"] == 1.5 and back["b"] is None and back["nested"]["c"] == [1.0, None] and back["s"] == "text"
    assert back["undefined"] == {"b": "undefined (nan computed)", "nested.c[1]": "undefined (inf computed)"}


def test_strict_json_of_finite_data_adds_nothing():
    data = {"a": 1.0, "b": [1, 2], "c": None}
    assert strict_json(data) == data and "undefined" not in strict_json(data)


def test_parse_set_reads_each_value_as_toml():
    got = parse_set(["simulation.end_time=4", "absorbers.0.mass = 1.2", "analysis.bins=\"all\"",
                     "excitation.orders=[1.0, 2.0]", "absorbers.1.flag=true", "meta.title=plain words"])
    assert got == {"simulation.end_time": 4, "absorbers.0.mass": 1.2, "analysis.bins": "all",
                   "excitation.orders": [1.0, 2.0], "absorbers.1.flag": True, "meta.title": "plain words"}
    assert type(got["simulation.end_time"]) is int and type(got["absorbers.0.mass"]) is float


def test_parse_set_splits_at_the_first_equals_sign_and_keeps_a_bare_word():
    assert parse_set(["meta.title=a=b"]) == {"meta.title": "a=b"}
    assert parse_set(["analysis.bins=all"]) == {"analysis.bins": "all"}
    assert parse_set([]) == {}


@pytest.mark.parametrize("item", ["simulation.end_time", "", "no equals sign"])
def test_parse_set_without_an_equals_sign_is_refused_naming_set(item):
    with pytest.raises(ModelError) as info:
        parse_set([item])
    assert info.value.field == "--set" and str(info.value) == f"--set: expected FIELD=VALUE, got {item!r}"


def test_parse_set_of_a_value_nested_too_deep_is_one_error_naming_the_field():
    from cpva_mbs.model.reader import TOO_DEEP

    with pytest.raises(ModelError) as info:
        parse_set(["excitation.orders=" + "[" * 100_000 + "]" * 100_000])
    assert info.value.field == "--set" and str(info.value) == f"--set: excitation.orders: {TOO_DEEP}"


@pytest.mark.parametrize("text", [FULL_HISTORY_HELP, NO_LIMITS_HELP, RAMP_WINDOW_HELP])
def test_shared_help_texts_render_through_argparse(text):
    """argparse %-formats help texts: each ``%%`` must come out as one ``%``."""
    import argparse

    parser = argparse.ArgumentParser(prog="p")
    parser.add_argument("--flag", action="store_true", help=text)
    shown = " ".join(parser.format_help().split())
    assert " ".join((text % {}).split()) in shown and "%%" not in shown
