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


@pytest.mark.parametrize("model, overlap", [("cirelli_morphologies/cs_conv_order1.toml", False),
                                            ("cirelli_morphologies/cs_dive_order1.toml", True),
                                            ("robust_design/rp_tautochrone_order1.toml", True)])
def test_design_warns_when_the_slots_of_neighbouring_pendula_overlap(model, overlap, capsys):
    """The gap between one pendulum's slots and its neighbour's (pendula 360/count deg apart)
    is in the JSON; a warning names the overlap where it is negative. The value is the design
    function's on the group's own slots turned by the spacing (that function is checked
    against a closed form in tests/unit/design/test_bifilar_slots.py)."""
    import math

    import cpva_mbs as cm
    from cpva_mbs.design.slots import neighbour_separation

    group = cm.load_model(MODELS / model).absorbers[0]
    expected = neighbour_separation(group.cut_slots(), 2.0 * math.pi / group.count)
    assert main(["design", str(MODELS / model), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["absorbers"][0]["neighbour_slot_gap_m"] == pytest.approx(expected, abs=1e-15)
    assert (expected <= 0.0) == overlap
    warned = [w for w in out.get("warnings", []) if "neighbouring pendula overlap" in w]
    assert len(warned) == (1 if overlap else 0)
    if overlap:
        assert f"{-expected * 1e3:.3g} mm" in warned[0] and f"{group.count} pendula" in warned[0]
