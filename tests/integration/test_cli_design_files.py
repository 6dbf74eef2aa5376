"""``cpva-mbs design --out``: the lines ``written: <path>`` name exactly the files the command
leaves in the folder (each slot's CSV, the SVG, the DXF, the figures), the JSON ``files`` map
holds the same paths, the DXF states millimetres, and the figures count groups from 0 as the
file names and the printed ``[i]`` do."""
from __future__ import annotations

import json
import re

import pytest
from matplotlib.figure import Figure

from cpva_mbs.cli import main
from tests.conftest import MODELS


@pytest.mark.parametrize("model", ["cirelli_morphologies/cs_conv_order1.toml",
                                   "robust_design/rp_tautochrone_order1.toml"])
def test_design_prints_every_file_it_writes_and_counts_groups_from_zero(model, tmp_path, capsys, monkeypatch):
    titles = []
    original = Figure.savefig

    def record(fig, path, *args, **kwargs):
        titles.extend(ax.get_title() for ax in fig.axes)
        return original(fig, path, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", record)
    out = tmp_path / "d"
    assert main(["design", str(MODELS / model), "--out", str(out)]) == 0
    stdout = capsys.readouterr().out
    printed = re.findall(r"^written: (.+)$", stdout, flags=re.M)
    on_disk = sorted(str(p) for p in out.iterdir())
    assert sorted(printed) == on_disk and len(on_disk) >= 6, (printed, on_disk)
    stem = MODELS.joinpath(model).stem
    assert {f"{stem}_group0_slots_A.csv", f"{stem}_group0_slots_B.csv", f"{stem}_group0_slots.dxf"} <= \
        {p.name for p in out.iterdir()}
    assert re.search(r"^\[0\] ", stdout, flags=re.M)  # the printed group index
    group_titles = [t for t in titles if "group" in t]
    assert group_titles and all("group 0" in t and "group 1" not in t for t in group_titles), group_titles
    dxf = (out / f"{stem}_group0_slots.dxf").read_text().splitlines()
    at = dxf.index("$INSUNITS")
    assert dxf[at + 1:at + 3] == ["70", "4"]  # millimetres

    assert main(["design", str(MODELS / model), "--out", str(out), "--json"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert sorted(files.values()) == on_disk
