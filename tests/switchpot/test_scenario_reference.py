"""The scenario-file reference docs/SCENARIO_FILES.md is what switchpot.scenario_reference writes
from the kinds table and the fields' declarations: it cannot go stale, and what it is made of
(each kind's tables, the dataclasses they fill, the declared fields) is consistent."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from switchpot import kinds
from switchpot.fields import constraint_of
from switchpot.scenario_reference import PATH, reference

REPO = Path(__file__).resolve().parents[2]


def test_the_committed_reference_is_the_generated_one():
    committed = (REPO / PATH).read_text()
    assert committed == reference(), (
        f"{PATH} is out of date: run `python -m switchpot.scenario_reference > {PATH}`"
    )


def test_every_kind_lists_its_tables_and_their_dataclasses_resolve():
    for kind in kinds.KINDS.values():
        assert kind.tables and kind.example, kind.name
        for table in kind.tables:
            cls = table.dataclass()
            if cls is None:
                assert not table.base and not table.exclude, (kind.name, table.key)
                continue
            names = {f.name for f in dataclasses.fields(cls)}
            assert set(table.exclude) <= names, (kind.name, table.key)
            base = table.defaults()
            assert base is None or isinstance(base, cls), (kind.name, table.key)


def test_every_declared_field_a_file_can_set_says_what_it_means():
    """A field declared with switchpot.fields.field has its meaning in the reference."""
    seen = set()

    def visit(cls: type) -> None:
        if cls in seen:
            return
        seen.add(cls)
        for f in dataclasses.fields(cls):
            constraint = constraint_of(f)
            if constraint is None:
                continue
            assert constraint.doc, f"{cls.__name__}.{f.name} has no doc"
            if constraint.kind is not None and dataclasses.is_dataclass(constraint.kind):
                visit(constraint.kind)

    for kind in kinds.KINDS.values():
        for table in kind.tables:
            if table.dataclass() is not None:
                visit(table.dataclass())
    assert len(seen) >= 15
