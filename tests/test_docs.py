"""docs/ stays true: the formats page lists exactly the registered formats."""

from pathlib import Path

from gaitcore.commands.formats import markdown_table, table_in_doc

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_fixed_point_page_lists_every_format():
    page = (DOCS / "fixed-point.md").read_text(encoding="utf-8")
    assert table_in_doc(page) == markdown_table(), (
        "docs/fixed-point.md is out of date: run "
        "`gaitcore formats --update-doc docs/fixed-point.md`")
