"""Every YAML example in ``docs/scenario-language.md`` is a scenario the loader accepts.

A ```yaml block preceded by ``<!-- fragment -->`` is an intentionally partial excerpt and is
skipped; one preceded by ``<!-- file: PATH -->`` must also equal the repository file PATH, so the
worked example in the document and ``configs/examples/`` cannot drift apart.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from tscenv.spec.loader import load_scenario

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "scenario-language.md"

_FENCE = re.compile(r"^```yaml\n(.*?)^```$", re.M | re.S)
_MARKER = re.compile(r"<!--\s*(fragment|file:\s*(\S+))\s*-->\s*\Z")


@dataclass(frozen=True)
class Block:
    """One ```yaml block of the document."""

    line: int
    """ 1-based line of the opening fence """
    text: str
    fragment: bool
    file: str | None
    """ Repository path the block must equal, if marked so """


def _blocks() -> list[Block]:
    doc = DOC.read_text(encoding="utf-8")
    out = []
    for m in _FENCE.finditer(doc):
        before = doc[: m.start()].rstrip()
        last = before.rsplit("\n", 1)[-1]
        marker = _MARKER.search(last)
        out.append(
            Block(
                line=doc.count("\n", 0, m.start()) + 1,
                text=m.group(1),
                fragment=marker is not None and marker.group(1) == "fragment",
                file=marker.group(2) if marker else None,
            )
        )
    return out


BLOCKS = _blocks()
COMPLETE = [b for b in BLOCKS if not b.fragment]


def test_document_has_complete_examples() -> None:
    assert len(COMPLETE) >= 2
    assert any(b.file for b in COMPLETE)


@pytest.mark.parametrize("block", COMPLETE, ids=[f"line{b.line}" for b in COMPLETE])
def test_yaml_block_loads(block: Block, tmp_path: Path) -> None:
    path = tmp_path / f"doc_line{block.line}.yaml"
    path.write_text(block.text, encoding="utf-8")
    spec = load_scenario(path)
    assert spec.scenes


@pytest.mark.parametrize("block", [b for b in COMPLETE if b.file], ids=lambda b: f"line{b.line}")
def test_yaml_block_equals_its_file(block: Block) -> None:
    assert block.file is not None
    assert (ROOT / block.file).read_text(encoding="utf-8") == block.text
