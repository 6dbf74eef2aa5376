"""The README's 40 s penalty-model table is a recorded code output
(tests/regression/roller_slot_penalty.toml): one run takes 80-640 s on one core. These tests
keep the record honest: the steps it was made at are still the defaults, the rolling column is
what the rolling model gives now, and the table's derived columns follow from its own values.
The physics claim behind it (rolling = penalty within 0.3 points) is re-run at 12 s by
tests/validation/test_rolling_vs_penalty.py."""
from __future__ import annotations

import re

import pytest

import cpva_mbs as cm
from cpva_mbs.run.simulate import default_step
from tests.conftest import MODELS, with_contact_model
from tests.regression import load

REG = load("roller_slot_penalty")
CASES = sorted({k.split(".")[0] for k in REG.values})
README = (MODELS.parent / "docs" / "results.md").read_text()  # the results tables (moved from README.md)
ROW_NAMES = {
    "cs_conv_order1": "CS convergent order 1", "cs_dive_order1": "CS divergent order 1",
    "cs_conv_order2": "CS convergent order 2", "cs_dive_order2": "CS divergent order 2",
    "cs_conv_orders12": "CS convergent 1+2", "cs_dive_orders12": "CS divergent 1+2",
}


def _model(case):
    return cm.load_model(MODELS / "cirelli_morphologies" / f"{case}.toml")


def _penalty_row(case):
    """The README's penalty-table row of ``case``: h, P(h), P(h/2), P_ext, |P(h) - P_ext|, wall, rolling - P_ext."""
    for line in README.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells and cells[0] == ROW_NAMES[case] and len(cells) == 8 and cells[1].endswith(" s"):
            return cells
    raise AssertionError(f"README has no penalty row for {case}")


def _num(cell):
    return float(re.sub(r"[^0-9eE.+\-]", "", cell.replace("−", "-").replace(" s", "")))


@pytest.mark.parametrize("case", CASES)
def test_recorded_steps_are_the_penalty_defaults(case):
    """The recorded runs used the penalty model's default step: if the step rule changes,
    the record is stale and must be remade."""
    h = default_step(with_contact_model(_model(case), "penalty"))
    REG.check(f"{case}.step", h)
    assert _num(_penalty_row(case)[1]) == pytest.approx(h, rel=1e-12)


@pytest.mark.parametrize("case", CASES)
def test_readme_row_is_the_record_and_its_arithmetic(case):
    """README's row = the record; P_ext = P(h/2) + (P(h/2) - P(h))/3 (Richardson, second
    order) and the difference columns follow from it to the printed 0.01 (two rounded
    inputs: 0.01 + rounding of the printed result)."""
    row = _penalty_row(case)
    p_h, p_h2, p_ext, err, diff = (_num(row[i]) for i in (2, 3, 4, 5, 7))
    REG.check(f"{case}.p_h", p_h)
    REG.check(f"{case}.p_h2", p_h2)
    ext = REG.values[f"{case}.p_h2"] + (REG.values[f"{case}.p_h2"] - REG.values[f"{case}.p_h"]) / 3
    assert p_ext == pytest.approx(ext, abs=0.01)
    assert err == pytest.approx(abs(REG.values[f"{case}.p_h"] - ext), abs=0.015)
    assert diff == pytest.approx(REG.values[f"{case}.rolling"] - ext, abs=0.015)
    assert err <= 0.2  # the convergence requirement the default step was chosen for


STUDY_ROWS = {
    "cs_conv_order1": "CONV-CS order 1", "cs_dive_order1": "DIV-CS order 1",
    "cs_conv_order2": "CONV-CS order 2", "cs_dive_order2": "DIV-CS order 2",
    "cs_conv_orders12": "CONV-CS 1+2", "cs_dive_orders12": "DIV-CS 1+2",
}


@pytest.mark.parametrize("case", CASES)
def test_recorded_rolling_column_is_the_study_table(case):
    """The record's rolling column is the 15-case study's %Att (README), which
    tests/validation/test_paper_study.py pins to what the rolling model gives now: a change of
    the rolling model shows there, and here as a stale record."""
    row = next(c for c in ([x.strip() for x in line.strip("|").split("|")] for line in README.splitlines())
               if c and c[0] == STUDY_ROWS[case])
    REG.check(f"{case}.rolling", _num(row[1]))
