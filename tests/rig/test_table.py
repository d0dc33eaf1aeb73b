"""Table 2.3 side by side, item lists and descriptions."""

import pytest

from bumperlab.errors import InputError
from bumperlab.rig.table import COLUMNS, describe, format_rig_table, model_items, rig_table


def _row(label):
    return next(r for r in rig_table() if r["item"] == label)


def test_every_row_has_every_model_column():
    rows = rig_table()
    assert COLUMNS == ("paper4", "paper3", "en1525", "b56.5-2012", "iso3691-4", "pallet")
    assert len(rows) >= 12
    for row in rows:
        assert set(row) == {"item", "kind", *COLUMNS}
        assert all(isinstance(row[c], str) and row[c] for c in COLUMNS)


def test_cells_carry_the_dimensions_of_the_built_rigs():
    lying = _row("lying human")
    assert lying["paper4"].startswith("A: Ø200 x 600 mm")
    assert lying["paper3"].startswith("A: Ø190 x 600 mm")
    assert "Ø200 x 600 mm" in lying["en1525"] and "anywhere" in lying["en1525"]
    assert "reflectance < 6 %" in lying["b56.5-2012"] and "45°" in lying["b56.5-2012"]
    assert "centre and each end" in lying["iso3691-4"]
    assert _row("standing human")["paper4"].startswith("B: Ø70 x 400 mm")
    plate = _row("machinery plate 500 x 500 mm")
    assert "500 x 500 mm" in plate["b56.5-2012"] and plate["en1525"] == "-"
    assert _row("hanging cable")["paper4"].startswith("F: Ø13 mm")
    assert _row("hanging cable")["paper3"].startswith("F: Ø12 mm")
    assert _row("vertical bars")["paper4"].startswith("G, H: 25 mm bar")
    assert _row("thin cable at the laser's height")["paper3"] == "-"
    assert _row("frame")["paper4"].startswith("10 bars of 25 mm")


def test_rule_rows_follow_table_2_3():
    assert _row("colour & material")["en1525"] == "human clothing"
    assert set(_row("static / dynamic")[c] for c in COLUMNS) == {"static"}
    assert "0° and 45°" in _row("test cases")["b56.5-2012"]


def test_format_rig_table_is_aligned_plain_text():
    text = format_rig_table(width=20)
    lines = text.splitlines()
    assert lines[0].split(" | ") == ["item".ljust(20)] + [c.ljust(20) for c in COLUMNS[:-1]] \
        + [COLUMNS[-1]]
    assert all(len(line) <= 7 * 20 + 6 * 3 for line in lines)
    assert "Ø200 x 600 mm" in text and "machinery plate" in text
    with pytest.raises(InputError):
        format_rig_table(width=3)


def test_model_items_lists_sizes_in_the_rig_frame():
    items = {it["name"]: it for it in model_items("paper4")}
    assert list(items) == list("ABCDEFGHIJ") + ["frame", "mount", "reflector"]
    a = items["A"]["parts"][0]
    assert (a["shape"], a["diameter_m"], a["length_m"]) == ("cylinder", 0.2, 0.6)
    assert items["A"]["centre_m"] == pytest.approx([0.45, 0.5, 0.1])
    assert items["F"]["parts"][0]["diameter_m"] == pytest.approx(0.013)
    assert items["E"]["size"] == "100 x 1000 x 40 mm"
    assert not items["reflector"]["evaluated"]
    assert model_items("none") == []
    cases = [it["name"] for it in model_items("en1525")]
    assert cases == ["lying-centre", "standing-centre", "mount", "reflector"]


def test_describe_names_every_item():
    text = describe("paper4")
    for name in list("ABCDEFGHIJ") + ["frame", "reflector"]:
        assert f"  {name} " in text
    assert "glossy-black" not in text and "glossy-black" in describe("paper3")
    assert "lying45-left" in describe("b56.5-2012")
    assert describe("none").startswith("none")
    with pytest.raises(InputError):
        describe("paper9")
