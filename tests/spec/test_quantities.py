"""Named quantities (``quantities:``): one name for a linear expression, usable everywhere."""

from __future__ import annotations

import pytest

from tscenv.errors import SpecError
from tscenv.solve.scenario import solve_scenario
from tscenv.solve.sweep import parse_axis, run_sweep
from tscenv.spec.loader import parse_scenario
from tscenv.spec.scene import Linear, Term
from tscenv.spec.scene_parser import parse_atom
from tscenv.verify.checker import verify_scenario
from tscenv.verify.monitor import monitor_scenario

SPEC = """
road: {type: straight, lanes: 2, lane_width: 3.0, length: 400.0}
time: {slice_duration: 2.0, slices: 3}
actors:
  ego: {heading_intervals_deg: [[0, 0]], initial: {heading_deg: 0}}
  other: {heading_intervals_deg: [[0, 0]]}
quantities:
  gap: other.rear - ego.front
  closing: ego.v - other.v + 1
  twice_gap: 2 * gap
constraints:
  - ego.x@0 == 10
  - gap@0 >= 20
always:
  - "in_lane(ego, right)"
  - "in_lane(other, right)"
  - gap >= 2
scenes:
  - {name: follow, all: ["speed(ego, 5, 30)"]}
coverage:
  - scenes
  - gap@0 in 0:80:20
"""


def test_a_quantity_expands_to_its_terms_at_the_time_given() -> None:
    spec = parse_scenario(SPEC)
    q = spec.quantities
    assert set(q) == {"gap", "closing", "twice_gap"}
    named = parse_atom("3 - gap@2 - 0.5 * closing@end <= 1", timed=True, quantities=q)
    written = parse_atom(
        "3 - other.rear@2 + ego.front@2 - 0.5 * ego.v@end + 0.5 * other.v@end - 0.5 <= 1",
        timed=True,
    )
    assert isinstance(named, Linear) and isinstance(written, Linear)
    assert named.terms == written.terms and named.constant == written.constant
    # A quantity defined from another one: 2 * gap.
    assert q["twice_gap"].terms == (
        Term(2.0, "other", "rear", None),
        Term(-2.0, "ego", "front", None),
    )
    (constraint,) = [c for c in spec.constraints if "gap" in c.text]
    assert constraint.terms == (Term(1.0, "other", "rear", 0.0), Term(-1.0, "ego", "front", 0.0))
    assert constraint.text == "gap@0 >= 20"  # messages and unsat cores keep what was written
    (bins,) = [f for f in spec.features() if f.kind == "bins"]
    assert bins.expr is not None and bins.expr.terms == constraint.terms


def test_quantities_reach_the_solver_and_the_independent_checks() -> None:
    spec = parse_scenario(SPEC)
    sc = solve_scenario(spec).scenario
    assert verify_scenario(sc).ok
    assert monitor_scenario(spec, sc).ok
    ego, other = sc.actors["ego"], sc.actors["other"]
    # rear axle of other minus the ego's front at t = 0 (both heading 0): the written gap.
    ego_front = ego.slices[0].points[0][0] + ego.params.wheelbase + ego.params.front_overhang
    other_rear = other.slices[0].points[0][0] - other.params.rear_overhang
    assert other_rear - ego_front >= 20 - 1e-6


def test_grid_axes_take_quantities() -> None:
    spec = parse_scenario(SPEC)
    axis = parse_axis("gap@0=0:60:20", spec)
    assert axis.expr.terms == (Term(1.0, "other", "rear", 0.0), Term(-1.0, "ego", "front", 0.0))
    cells = run_sweep(spec, [axis])
    # gap@0 >= 20 is a constraint: the first cell [0, 20) is proved infeasible.
    assert [c.verdict for c in cells] == ["UNSAT", "SAT", "SAT"]
    with pytest.raises(SpecError, match="quantities: gap, closing, twice_gap"):
        parse_axis("gapp@0=0:60:20", spec)
    with pytest.raises(SpecError, match="needs a time: gap@0"):
        parse_axis("gap=0:60:20", spec)
