"""A library read on demand: JSON Lines kept as text, each scenario parsed when first used.

The environments' shipped libraries hold hundreds of scenarios, and an episode replays one: a
:class:`Library` keeps the lines of a file whose digest was checked and parses line k on the first
``library[k]``, so that ``gym.make`` costs a file read, not 500 parses. It may carry each
scenario's behaviour digest (``tscenv.scenario.behaviour.behaviour_digest``, made when the library
was built), so that a train/test split needs no trajectory either.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import overload

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.scenario.io import loads_scenario


class Library(Sequence[ConcreteScenario]):
    """Scenarios from JSON Lines ``lines``, each parsed on first access and kept.

    Args:
        lines: One scenario per line (no blank lines).
        source: Where the lines come from, for error messages (``source:line``).
        digests: Each scenario's behaviour digest, or None if not known.
        numbers: The line number of each line in ``source`` (1, 2, ... if None).
    """

    def __init__(
        self,
        lines: Sequence[str],
        source: str,
        *,
        digests: Sequence[str] | None = None,
        numbers: Sequence[int] | None = None,
    ) -> None:
        if digests is not None and len(digests) != len(lines):
            raise ValueError(f"{len(digests)} behaviour digests for {len(lines)} scenarios")
        self._lines = tuple(lines)
        self._source = source
        self._numbers = tuple(numbers) if numbers is not None else tuple(range(1, len(lines) + 1))
        self._parsed: list[ConcreteScenario | None] = [None] * len(self._lines)
        self.behaviour_digests: tuple[str, ...] | None = (
            tuple(digests) if digests is not None else None
        )
        """ Each scenario's behaviour digest, in order (None: not known; compute them) """

    @classmethod
    def of(cls, scenarios: Iterable[ConcreteScenario]) -> Library:
        """A library of scenarios already parsed (no digests)."""
        items = list(scenarios)
        lib = cls([""] * len(items), "<memory>")
        lib._parsed = list(items)
        return lib

    def __len__(self) -> int:
        return len(self._lines)

    @overload
    def __getitem__(self, index: int) -> ConcreteScenario: ...

    @overload
    def __getitem__(self, index: slice) -> Library: ...

    def __getitem__(self, index: int | slice) -> ConcreteScenario | Library:
        if isinstance(index, slice):
            return self.select(range(len(self))[index])
        k = range(len(self))[index]  # IndexError as a list gives it
        sc = self._parsed[k]
        if sc is None:
            sc = loads_scenario(self._lines[k], source=f"{self._source}:{self._numbers[k]}")
            self._parsed[k] = sc
        return sc

    def __iter__(self) -> Iterator[ConcreteScenario]:
        return (self[k] for k in range(len(self)))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, str):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=True))

    __hash__ = None  # type: ignore[assignment]  # mutable cache, compared by value

    def select(self, indices: Iterable[int]) -> Library:
        """The library of the scenarios at ``indices``, in that order (parsed ones shared)."""
        picked = list(indices)
        digests = self.behaviour_digests
        lib = Library(
            [self._lines[k] for k in picked],
            self._source,
            digests=None if digests is None else [digests[k] for k in picked],
            numbers=[self._numbers[k] for k in picked],
        )
        lib._parsed = [self._parsed[k] for k in picked]
        return lib

    def __repr__(self) -> str:
        return f"Library({len(self)} scenarios from {self._source})"


__all__ = ["Library"]
