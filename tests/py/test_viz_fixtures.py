"""The shared fixtures in tests/fixtures/viz are exactly what the Python builders produce."""

import json
from pathlib import Path

import pytest

from rlf.viz import SCHEMAS, schema_kind, to_json
from rlf.viz.examples import EXAMPLES, write_fixtures

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "viz"


@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_fixture_is_regenerated_exactly(name):
    path = FIXTURES / f"{name}.json"
    assert path.exists(), f"missing fixture {path}; run python -m rlf.viz.examples {FIXTURES}"
    assert path.read_text(encoding="utf-8") == to_json(EXAMPLES[name]()), (
        f"{path.name} is stale: regenerate with `.venv/bin/python -m rlf.viz.examples "
        f"tests/fixtures/viz` and review the diff")


def test_no_orphan_fixtures():
    assert sorted(p.stem for p in FIXTURES.glob("*.json")) == sorted(EXAMPLES)


def test_every_schema_has_a_fixture():
    kinds = {schema_kind(json.loads((FIXTURES / f"{n}.json").read_text())) for n in EXAMPLES}
    assert kinds == set(SCHEMAS)


def test_write_fixtures_roundtrip(tmp_path):
    paths = write_fixtures(tmp_path)
    assert {p.name for p in paths} == {f"{n}.json" for n in EXAMPLES}
    for p in paths:
        assert p.read_text() == (FIXTURES / p.name).read_text()
