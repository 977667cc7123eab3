"""Soundness: every trajectory z3 finds for a random single-vehicle problem passes the verifier."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tscenv.errors import SolverTimeout, UnsatisfiableError
from tscenv.solve.single import Manoeuvre, solve_manoeuvre
from tscenv.spec.config import EncodingConfig, SolverConfig
from tscenv.spec.vehicle import HeadingInterval, VehicleParams
from tscenv.verify import verify_scenario

SOLVER = SolverConfig(timeout=20.0)
MARGINS: dict[str, float] = {}
""" Largest ratio quantity / limit per verifier check over all examples (printed at the end) """
COUNT = [0]


@st.composite
def vehicles(draw: st.DrawFn) -> VehicleParams:
    return VehicleParams(
        wheelbase=draw(st.floats(2.0, 4.0)),
        front_overhang=draw(st.floats(0.3, 1.2)),
        rear_overhang=draw(st.floats(0.3, 1.2)),
        width=draw(st.floats(1.5, 2.5)),
        max_steering=math.radians(draw(st.floats(20.0, 50.0))),
        a_max=draw(st.floats(0.5, 3.0)),
        a_min=-draw(st.floats(2.0, 8.0)),
        a_lat_max=draw(st.floats(1.0, 6.0)),
    )


@st.composite
def interval_sets(draw: st.DrawFn) -> tuple[HeadingInterval, ...]:
    # A straight interval to start on, plus curved and straight ones around random centres.
    base = draw(st.floats(-180.0, 180.0))
    out = [HeadingInterval.from_degrees(base, base)]
    for _ in range(draw(st.integers(1, 3))):
        centre = base + draw(st.floats(-60.0, 60.0))
        half = draw(st.sampled_from([0.0, 2.0, 10.0, 25.0, 45.0]))
        if abs(centre) + half > 179.0:
            centre = math.copysign(179.0 - half, centre)
        out.append(HeadingInterval.from_degrees(centre - half, centre + half))
    return tuple(out)


@st.composite
def manoeuvres(draw: st.DrawFn) -> Manoeuvre:
    params = draw(vehicles())
    intervals = draw(interval_sets())
    reverse = draw(st.booleans())
    limit = params.v_max_reverse if reverse else params.v_max
    speed = draw(st.floats(0.0, limit))
    heading = intervals[0].lo
    n_slices = draw(st.integers(1, 5))
    delta = draw(st.sampled_from([0.5, 1.0, 2.0, 3.0]))
    # A target box around a point reachable by holding the speed, shifted sideways at random.
    travel = speed * n_slices * delta * (-1.0 if reverse else 1.0)
    # Sideways offsets beyond a quarter of the travel are mostly infeasible; those examples are
    # rejected (nothing to verify), so they are kept rare.
    reach = min(10.0, 2.0 + 0.25 * abs(travel))
    side = draw(st.floats(-reach, reach))
    cx = travel * math.cos(heading) - side * math.sin(heading)
    cy = travel * math.sin(heading) + side * math.cos(heading)
    half = draw(st.floats(1.0, 15.0))
    return Manoeuvre(
        params=params,
        intervals=intervals,
        n_slices=n_slices,
        slice_duration=delta,
        start=(0.0, 0.0, heading, speed),
        reverse_start=reverse,
        final_reference=((cx - half, cx + half), (cy - half, cy + half)),
        final_speed=draw(st.one_of(st.none(), st.floats(0.0, limit), st.just(speed))),
    )


@settings(
    max_examples=500,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(m=manoeuvres(), degree=st.sampled_from([2, 3]), acc=st.sampled_from(["paper", "tight"]))
def test_every_solution_passes_the_verifier(m: Manoeuvre, degree: int, acc: str) -> None:
    config = EncodingConfig(degree=degree, acc_bound="paper" if acc == "paper" else "tight")
    try:
        sc = solve_manoeuvre(m, encoding=config, solver=SOLVER, core=False)
    except (UnsatisfiableError, SolverTimeout):
        # Nothing emitted, nothing to check (UNSAT answers are tested by known cases). Rejecting the
        # example keeps the 500 counted examples all SAT; hypothesis fails if too many are rejected.
        assume(False)
        return
    report = verify_scenario(sc)
    assert report.ok, report.summary()
    COUNT[0] += 1
    for key, value in report.max_ratio.items():
        MARGINS[key] = max(MARGINS.get(key, 0.0), value)


def test_margins_seen(capsys: pytest.CaptureFixture[str]) -> None:
    """Report the largest verifier margins of the soundness run (run after it, same module)."""
    if not COUNT[0]:
        pytest.skip("the soundness property did not run in this session")
    with capsys.disabled():
        print(f"\nsoundness: {COUNT[0]} verified examples; largest quantity / limit:")
        for key, value in sorted(MARGINS.items()):
            print(f"  {key:<28} {value:.9f}")
    assert all(value <= 1.0 + 1e-9 for value in MARGINS.values())


@settings(
    max_examples=100,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    derandomize=True,
)
@given(
    m=manoeuvres(),
    degree=st.sampled_from([3, 4]),
    rate_deg=st.one_of(st.none(), st.floats(1.0, 60.0)),
    turn_speed=st.floats(1.0, 15.0),
)
def test_c2_and_steering_rate_solutions_pass_the_verifier(
    m: Manoeuvre, degree: int, rate_deg: float | None, turn_speed: float
) -> None:
    """With C2 (and a steering-rate bound), the verifier checks C2 and the rate too."""
    config = EncodingConfig(
        degree=degree,
        continuity="C2",
        steering_rate_max=None if rate_deg is None else math.radians(rate_deg),
        turn_speed_min=turn_speed,
    )
    try:
        sc = solve_manoeuvre(m, encoding=config, solver=SOLVER, core=False)
    except (UnsatisfiableError, SolverTimeout):
        assume(False)
        return
    assert sc.extra["continuity"] == "C2"
    report = verify_scenario(sc)
    assert report.ok, report.summary()
