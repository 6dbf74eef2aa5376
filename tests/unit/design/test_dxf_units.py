"""The DXF drawings state their unit: the header's ``$INSUNITS`` is 4 (millimetres) and
``$MEASUREMENT`` 1 (metric), and the coordinates are the slots' outlines in mm. The file is
read back here with a plain group-code parser (code, value line pairs)."""
from __future__ import annotations

import numpy as np

from cpva_mbs.design.slots import export_dxf, slots_for_trapezoid
from cpva_mbs.design.trapezoidal import paper_table2


def _sections(path) -> dict[str, list[tuple[int, str]]]:
    """Group-code pairs per section name (HEADER, ENTITIES)."""
    lines = path.read_text().splitlines()
    assert len(lines) % 2 == 0
    pairs = [(int(c), v.strip()) for c, v in zip(lines[::2], lines[1::2])]
    sections, current = {}, None
    for k, (code, value) in enumerate(pairs):
        if code == 0 and value == "SECTION":
            current = pairs[k + 1][1]
            sections[current] = []
        elif code == 0 and value == "ENDSEC":
            current = None
        elif current is not None:
            sections[current].append((code, value))
    assert pairs[-1] == (0, "EOF")
    return sections


def _header_variables(pairs: list[tuple[int, str]]) -> dict[str, tuple[int, str]]:
    out, name = {}, None
    for code, value in pairs:
        if code == 9:
            name = value
        elif name is not None and code != 2:
            out[name] = (code, value)
            name = None
    return out


def test_the_dxf_header_says_millimetres_and_the_vertices_are_in_mm(tmp_path):
    pair = slots_for_trapezoid(paper_table2()["convergent_order1"], 6e-3, 20e-6, max_swing=0.4, points=41,
                               cap_points=9)
    path = export_dxf(pair, tmp_path / "slots.dxf", rotor_radius=0.111)
    sections = _sections(path)
    header = _header_variables(sections["HEADER"])
    assert header["$INSUNITS"] == (70, "4")  # 4 = millimetres (DXF reference, $INSUNITS)
    assert header["$MEASUREMENT"] == (70, "1")  # 1 = metric
    assert header["$ACADVER"] == (1, "AC1009")
    entities = sections["ENTITIES"]
    # the first slot's vertices are its outline (m) x 1000, without the repeated closing point
    outline = pair.a.outline()[:-1] * 1e3
    vertex_x = [float(v) for k, (c, v) in enumerate(entities) if c == 10 and entities[k - 2] == (0, "VERTEX")]
    vertex_y = [float(v) for k, (c, v) in enumerate(entities) if c == 20 and entities[k - 3] == (0, "VERTEX")]
    np.testing.assert_allclose(vertex_x[:len(outline)], outline[:, 0], atol=1e-6)
    np.testing.assert_allclose(vertex_y[:len(outline)], outline[:, 1], atol=1e-6)
    radius = [float(v) for c, v in entities if c == 40]
    assert radius == [111.0]  # the rotor circle, mm
