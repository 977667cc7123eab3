"""``Library``: scenarios parsed when first used, selections that keep their digests."""

from __future__ import annotations

import pytest

from tscenv.envs.library import shipped_text
from tscenv.errors import FormatError
from tscenv.scenario.library import Library


@pytest.fixture(scope="module")
def line() -> str:
    return shipped_text("parking").splitlines()[0]


def test_a_library_parses_each_line_once_and_selects_with_its_digests(line: str) -> None:
    lib = Library([line, line, "{not json"], "lib.jsonl", digests=["a", "b", "c"])
    assert len(lib) == 3
    assert lib[0] == lib[1] and lib[0] is lib[0] and lib[-3] is lib[0]
    picked = lib.select([1, 0])
    assert picked.behaviour_digests == ("b", "a") and picked[1] is lib[0]
    assert lib[:2] == [lib[0], lib[1]] and lib[:2].behaviour_digests == ("a", "b")
    with pytest.raises(FormatError, match=r"lib\.jsonl:3"):
        lib[2]  # a bad line fails where it is read, with its place
    with pytest.raises(IndexError):
        lib[3]
    assert Library.of([lib[0]]) == [lib[0]] and Library.of([]).behaviour_digests is None
    with pytest.raises(ValueError, match="2 behaviour digests for 1"):
        Library([line], "x", digests=["a", "b"])
