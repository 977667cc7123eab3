"""Which class an enumeration looks for next: new motion from the first model on, in bounded work.

Left alone, an all-SMT solver finds the next class by changing the cheapest bit of the last
model: the first hundred models of a library then differ only in, say, the other car's speed,
all with the same lane changes at the same times. :class:`Steering` asks for novelty instead,
taking turns over *groups* of the class-key features:

- ``bins``: a combination of the binned features' values (initial speeds, gaps) no model has
  had so far;
- ``lanes``: a lanes-over-time pattern no model has had (``lanes(A)``, ``lane(A)@T``);
- ``scenes``: a scene timing no model has had;
- ``directions``: a pattern of driving directions or heading intervals no model has had.

Each group has an activation literal: "novel in this group" is a set of blocking clauses that
hold only under it, so a check asks for novelty by assuming the literal. An UNSAT answer under
the assumption proves that every remaining class repeats one of the group's values seen; the
group then leaves the rotation for good. Every steered check gets a deterministic work budget
(z3's ``rlimit``): when the novelty asked for turns out expensive, the enumerator asks for any
new class instead, then for a small move (a class that keeps every group but one as the last
model had it), and only then checks without a budget.

Novelty in a group is asked for together with novelty in the *behaviour*
(``tscenv.scenario.behaviour``: lanes over time, initial speeds and gaps, driving directions),
while the solver has not proved that no new behaviour is left: a class key also tells scene
timings and heading intervals apart, and two classes that differ only there move alike in a
person's eyes (and by the benchmarks' judge). Blocking clauses for the whole class key
hold throughout, so every model is a new class, and an UNSAT answer without assumptions still
proves that none is left. The fallbacks can give a model whose behaviour repeats one found:
:attr:`Steering.last_was_new` tells, and the enumerator holds such a model back until no new
behaviour is left (``Enumerator._next``). Everything depends only on the seed and the
solver's answers, which a budget counted in z3's resource units (not in time) leaves
deterministic.
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import dataclass

import z3

from tscenv.encoding.features import FeatureEncoding

CHECK_BUDGET = 1_500_000
""" Work budget of a steered check [z3 resource units, ``rlimit``]: about ten times the median
check of an overtaking enumeration (N = 20), a few tenths of a second; checks past it are the
long tail that takes most of the time when left to run """

GROUP_KINDS = {
    "bins": ("bins",),
    "lanes": ("lanes", "lane"),
    "scenes": ("scenes",),
    "directions": ("reverse", "headings"),
}
""" The feature kinds of each named group """

BEHAVIOUR_KINDS = ("lanes", "lane", "bins", "reverse")
""" The feature kinds a behaviour tells apart (the judge's key, ``tscenv.scenario.behaviour``) """


@dataclass
class Group:
    """Features whose joint value a check may ask to be new."""

    name: str
    features: tuple[int, ...]
    """ Indices of its features in the projection """
    literal: z3.BoolRef
    """ The activation literal: assumed, the group's value must be new """
    alive: bool = True
    """ False once the solver proved that no remaining class has a new value """


def _group(proj: FeatureEncoding, name: str, kinds: Sequence[str]) -> Group | None:
    """The group of the projection's features of ``kinds``, or None if it has none."""
    features = tuple(i for i, ef in enumerate(proj.features) if ef.feature.kind in kinds)
    if not features:
        return None
    return Group(name, features, z3.Bool(f"novel.{name}", proj.ctx))


class Steering:
    """The novelty groups of one enumeration and whose turn it is (module doc).

    Args:
        proj: The projection (class-key features) of the run.
    """

    def __init__(self, proj: FeatureEncoding) -> None:
        self.proj = proj
        kinds = [ef.feature.kind for ef in proj.features]
        self.groups: list[Group] = [
            g for name, members in GROUP_KINDS.items() if (g := _group(proj, name, members))
        ]
        self.behaviour: Group | None = None
        """ Novelty in the behaviour, asked for with every group's (None: the key is one) """
        if sum(k in BEHAVIOUR_KINDS for k in kinds) < len(kinds):
            self.behaviour = _group(proj, "behaviour", BEHAVIOUR_KINDS)
        self.turn = 0
        self._seen: set[bytes] = set()
        """ The behaviours of the models found so far: digests of their behaviour features' true
        literals (16 bytes each, where the literals took about 2.5 KB a model) """
        self.last_was_new = True
        """ Whether the model last given to :meth:`found` moved unlike every one before it
        (always True when the class key tells behaviours alone apart: no behaviour group) """

    @property
    def new_behaviour_left(self) -> bool:
        """Whether a class with a behaviour not seen yet may be left (not proved otherwise)."""
        return self.behaviour is not None and self.behaviour.alive

    def _signature(self, truth: Sequence[bool]) -> bytes:
        """A digest of the behaviour features' true literals (BLAKE2b, 16 bytes)."""
        assert self.behaviour is not None
        values = self.proj.values(truth)
        literals = tuple(tuple(ks) for i in self.behaviour.features for ks in values[i][1])
        return hashlib.blake2b(repr(literals).encode(), digest_size=16).digest()

    def is_new(self, truth: Sequence[bool]) -> bool:
        """Whether a class (its literals' ``truth``) moves unlike every model found so far."""
        return self.behaviour is None or self._signature(truth) not in self._seen

    def assumptions(self, group: Group | None = None) -> tuple[z3.BoolRef, ...]:
        """The literals that ask for novelty in ``group`` (None: in no group) and the behaviour."""
        own = () if group is None else (group.literal,)
        b = self.behaviour
        return (*own, b.literal) if b is not None and b.alive else own

    def next_groups(self) -> list[Group]:
        """The live groups, starting with the one whose turn it is."""
        order = [g for g in self.groups if g.alive]
        if not order:
            return []
        start = self.turn % len(order)
        return order[start:] + order[:start]

    def found(self, truth: Sequence[bool], *, steered: Group | None) -> list[z3.BoolRef]:
        """Record a model (its literals' ``truth``); return the clauses of every live group.

        ``steered`` is the group the model was asked to be new in (its turn has passed).
        """
        if steered is not None:
            self.turn += 1
        if self.behaviour is not None:
            signature = self._signature(truth)
            self.last_was_new = signature not in self._seen
            self._seen.add(signature)
        live = [g for g in (*self.groups, self.behaviour) if g is not None and g.alive]
        return [z3.Implies(g.literal, self.proj.blocking(truth, only=g.features)) for g in live]

    def keep_all_but(
        self, truth: Sequence[bool], group: Group
    ) -> tuple[z3.BoolRef, list[z3.BoolRef]]:
        """A literal and its clauses: every group but ``group`` keeps the values of a model.

        Assumed, it asks for a small move away from that model (the enumerator's fallback).
        """
        keep = [i for g in self.groups if g is not group for i in g.features]
        literal = z3.FreshBool("keep", self.proj.ctx)
        same = self.proj.same_as(truth, keep)
        return literal, [z3.Implies(literal, same)]


__all__ = ["BEHAVIOUR_KINDS", "CHECK_BUDGET", "Group", "Steering"]
