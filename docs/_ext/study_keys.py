"""``.. study-keys::``: the reference of every study-file key, generated from the spec.

It renders ``smcvel_pin.studies.schema.key_reference()``: one table per TOML table
(``[study]``, ``[settings]``, ...), a row per key with its type, default, allowed range or
values, and description. Nothing here is written by hand, so the page lists exactly the
keys the spec accepts (tests/docs/test_study_keys.py compares them).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from docutils import nodes
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective

COLUMNS = ("key", "type", "default", "allowed", "description")


def rows() -> list[Any]:
    """The spec's key rows (``KeyDoc(table, key, type, default, allowed, description)``)."""
    from smcvel_pin.studies.schema import key_reference

    return list(key_reference())


def _cell(text: object, literal: bool = False) -> nodes.entry:
    entry = nodes.entry()
    value = "" if text is None else str(text)
    para = nodes.paragraph()
    para += nodes.literal(text=value) if literal and value else nodes.Text(value)
    entry += para
    return entry


def _table(items: list[Any]) -> nodes.table:
    table = nodes.table(classes=["study-keys"])
    group = nodes.tgroup(cols=len(COLUMNS))
    table += group
    for width in (14, 12, 10, 18, 46):
        group += nodes.colspec(colwidth=width)
    head = nodes.thead()
    row = nodes.row()
    for name in COLUMNS:
        row += _cell(name)
    head += row
    group += head
    body = nodes.tbody()
    for item in items:
        row = nodes.row()
        row += _cell(item.key, literal=True)
        row += _cell(item.type)
        row += _cell(item.default, literal=True)
        row += _cell(item.allowed)
        row += _cell(item.description)
        body += row
    group += body
    return table


class StudyKeys(SphinxDirective):
    has_content = False

    def run(self) -> list[nodes.Node]:
        by_table: dict[str, list[Any]] = defaultdict(list)
        for item in rows():
            by_table[item.table].append(item)
        out: list[nodes.Node] = []
        for name, items in by_table.items():
            out.append(nodes.rubric(text=name, ids=[nodes.make_id(f"keys-{name}")]))
            out.append(_table(items))
        return out


def setup(app: Sphinx) -> dict[str, object]:
    app.add_directive("study-keys", StudyKeys)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
