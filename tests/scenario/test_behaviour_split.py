"""The behaviour split: stable per behaviour, both sides non-empty for two behaviours or more."""

from __future__ import annotations

from tscenv.scenario.behaviour import Behaviour, split_library, split_of


def _behaviour(speed_bin: int) -> Behaviour:
    return Behaviour(lanes=(("ego", ("0", "1")),), speeds=(("ego", speed_bin),), gaps=())


def test_split_follows_the_hash_when_both_sides_are_taken() -> None:
    behaviours = [_behaviour(k) for k in range(40)]
    splits = split_library(behaviours)
    assert splits == [split_of(b) for b in behaviours]
    assert set(splits) == {"train", "test"}


def test_small_library_still_has_a_held_out_behaviour() -> None:
    # Find two behaviours that hash to the same side, then split a library of them.
    by_side: dict[str, list[Behaviour]] = {"train": [], "test": []}
    for k in range(200):
        by_side[split_of(_behaviour(k))].append(_behaviour(k))
    for side in ("train", "test"):
        pair = by_side[side][:2]
        library = [pair[0], pair[1], pair[0]]  # scenario 0 and 2 move alike
        splits = split_library(library)
        assert set(splits) == {"train", "test"}
        assert splits[0] == splits[2]
        assert split_library(library) == splits  # deterministic


def test_one_behaviour_cannot_be_split() -> None:
    library = [_behaviour(3)] * 4
    assert len(set(split_library(library))) == 1
