"""All-SMT enumeration against two rejection-sampling peers, in one run, on the overtaking.

Run: ``python -m benchmarks.peers [--attempts 1000] [--quick]``.

Every generator must produce overtakings that a judge accepts. The judge is the same for all: on
states sampled every 0.1 s it checks the vehicle limits (speed, curvature, lateral and
longitudinal acceleration of the kinematic single-track model), the road, the absence of body
overlap, the ``always`` formulas, and that the scenes of ``overtake.yaml`` are realised in
order (a consistent split of the samples into scenes, as ``SceneTracker`` defines it). Two runs
are distinct when their class keys differ, computed from the sampled states: the scene of every
slice (at the slice's midpoint, on the canonical split that moves to the next scene as early as
the rest of the run allows) and whether each slice drives straight or turns.

- Peer (a), naive: initial states and piecewise-constant steering and acceleration inputs (one
  per second) drawn uniformly within the vehicle limits, simulated with the rear-axle
  kinematic single-track model.
- Peer (b), strong, the way parameter-variation users do it: the overtaken car drives at a
  random constant speed; the ego follows at a random gap and speed, speeds up with a random
  acceleration, changes lane at a random time over a random duration (a smooth lateral
  profile), and cuts back in at a random time over a random duration.
- all-SMT: ``tscenv``'s enumerator (every model verified and monitored as well).

Writes ``benchmarks/results/peers.json``.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.common import write_json
from tscenv.data import bundled_scenario
from tscenv.solve.enumerate import Enumerator
from tscenv.spec.config import SolverConfig
from tscenv.spec.loader import load_scenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.semantics import SampledActor, evaluate_formula, road_margin, separation

DT = 0.1
""" Sample and integration step of the peers [s] """


@dataclass
class Judge:
    """Accepts a run when it is a valid overtaking; returns its class key."""

    spec: ScenarioSpec
    tol: float = 0.05

    def __post_init__(self) -> None:
        self.slices = self.spec.time.max_slices
        self.delta = self.spec.time.slice_duration

    def limits_hold(self, a: SampledActor) -> bool:
        """Speed, curvature, lateral and longitudinal acceleration within the actor's limits."""
        p = a.params
        if np.any(a.speed > p.v_max + 1e-9) or np.any(a.speed < -1e-9):
            return False
        dh = np.diff(np.unwrap(a.heading))
        ds = np.hypot(np.diff(a.x), np.diff(a.y))
        moving = ds > 1e-6
        kappa = np.zeros_like(ds)
        kappa[moving] = dh[moving] / ds[moving]
        if np.any(np.abs(kappa) > math.tan(p.max_steering) / p.wheelbase + 1e-6):
            return False
        v_mid = (a.speed[1:] + a.speed[:-1]) / 2
        if np.any(np.abs(kappa) * v_mid**2 > p.a_lat_max + 1e-6):
            return False
        acc = np.diff(a.speed) / np.diff(a.t)
        return not (np.any(acc > p.a_max + 1e-6) or np.any(acc < p.a_min - 1e-6))

    def key(self, actors: dict[str, SampledActor]) -> str | None:
        """Return the class key of a valid overtaking, or None if the judge rejects it."""
        if not all(self.limits_hold(a) for a in actors.values()):
            return None
        for a in actors.values():
            if np.any(road_margin(a, self.spec.road) < -self.tol):
                return None
        ego, other = actors["ego"], actors["other"]
        if np.any(separation(ego.corners(), other.corners()) < -self.tol):
            return None
        for f in self.spec.always:
            if not np.all(evaluate_formula(f, actors, self.spec, tol=self.tol, speed_tol=self.tol)):
                return None
        holds = np.array(
            [
                evaluate_formula(s.formula, actors, self.spec, tol=self.tol, speed_tol=self.tol)
                for s in self.spec.scenes
            ]
        )
        split = _canonical_split(holds)
        if split is None:
            return None
        m = len(ego)
        per_slice = max(1, round(self.delta / DT))
        scenes, turns = [], []
        for i in range(self.slices):
            mid = min(m - 1, i * per_slice + per_slice // 2)
            scenes.append(self.spec.scenes[split[mid]].name)
            window = slice(i * per_slice, min(m, (i + 1) * per_slice + 1))
            turns.append("1" if np.ptp(ego.heading[window]) > 1e-9 else "0")
        return f"scenes={','.join(scenes)};turns(ego)={''.join(turns)}"


def _canonical_split(holds: np.ndarray) -> list[int] | None:
    """Scene index per sample: in order, none skipped, advancing as early as the rest allows."""
    k, m = holds.shape
    # done[s, j]: samples j.. can be split into scenes s..k-1 (sample j in scene s).
    done = np.zeros((k, m + 1), dtype=bool)
    for j in range(m - 1, -1, -1):
        for s in range(k):
            if not holds[s, j]:
                continue
            if j == m - 1:
                done[s, j] = s == k - 1
            else:
                done[s, j] = done[s, j + 1] or (s + 1 < k and done[s + 1, j + 1])
    if not done[0, 0]:
        return None
    out, s = [], 0
    for j in range(m):
        if j > 0 and s + 1 < k and done[s + 1, j]:
            s += 1
        out.append(s)
    return out


def simulate(
    params: VehicleParams,
    x: float,
    y: float,
    v: float,
    steering: np.ndarray,
    acceleration: np.ndarray,
    duration: float,
) -> SampledActor:
    """Integrate the rear-axle single-track model with inputs held for 1 s each (Euler, DT)."""
    n = round(duration / DT) + 1
    xs, ys, hs, vs = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    h = 0.0
    for j in range(n):
        xs[j], ys[j], hs[j], vs[j] = x, y, h, v
        k = min(int(j * DT), len(steering) - 1)
        x += v * math.cos(h) * DT
        y += v * math.sin(h) * DT
        h += v * math.tan(steering[k]) / params.wheelbase * DT
        v = min(max(v + acceleration[k] * DT, 0.0), params.v_max)
    return SampledActor.of(params, t=np.arange(n) * DT, x=xs, y=ys, heading=hs, speed=vs)


def naive(rng: np.random.Generator, spec: ScenarioSpec) -> dict[str, SampledActor]:
    """Peer (a): random initial states and random piecewise-constant inputs within the limits."""
    duration = spec.time.max_slices * spec.time.slice_duration
    seconds = int(duration) + 1
    out = {}
    for name, x0 in (("ego", 20.0), ("other", 20.0 + rng.uniform(5.0, 60.0))):
        p = next(a.params for a in spec.actors if a.name == name)
        steering = rng.uniform(-p.max_steering, p.max_steering, seconds)
        acceleration = rng.uniform(p.a_min, p.a_max, seconds)
        y0 = -1.5 + rng.uniform(-0.5, 0.5)
        out[name] = simulate(p, x0, y0, rng.uniform(5.0, 25.0), steering, acceleration, duration)
    return out


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return np.asarray(u * u * u * (10 - 15 * u + 6 * u * u), dtype=np.float64)


def strong(rng: np.random.Generator, spec: ScenarioSpec) -> dict[str, SampledActor]:
    """Peer (b): a parameterised overtaking with random speeds, gap, times and durations."""
    duration = spec.time.max_slices * spec.time.slice_duration
    t = np.arange(round(duration / DT) + 1) * DT
    ego_p = next(a.params for a in spec.actors if a.name == "ego")
    other_p = next(a.params for a in spec.actors if a.name == "other")
    v_other = rng.uniform(8.0, 20.0)
    gap = rng.uniform(8.0, 40.0)
    v_ego = rng.uniform(max(5.0, v_other - 3.0), v_other + 1.0)
    t_acc, acc = rng.uniform(0.0, 10.0), rng.uniform(0.3, ego_p.a_max)
    v_target = min(ego_p.v_max, v_other + rng.uniform(3.0, 12.0))
    speed = np.minimum(v_ego + acc * np.clip(t - t_acc, 0.0, None), max(v_ego, v_target))
    x_ego = 20.0 + np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * DT)])
    t1, d1 = rng.uniform(2.0, 20.0), rng.uniform(2.0, 7.0)
    t2, d2 = t1 + d1 + rng.uniform(1.0, 15.0), rng.uniform(2.0, 7.0)
    y_ego = -1.5 + 3.0 * (_smoothstep((t - t1) / d1) - _smoothstep((t - t2) / d2))
    dx, dy = np.gradient(x_ego, DT), np.gradient(y_ego, DT)
    ego = SampledActor.of(
        ego_p, t=t, x=x_ego, y=y_ego, heading=np.arctan2(dy, dx), speed=np.hypot(dx, dy)
    )
    x_other = 20.0 + ego_p.wheelbase + ego_p.front_overhang + other_p.rear_overhang + gap
    other = SampledActor.of(
        other_p, t=t, x=x_other + v_other * t, y=np.full_like(t, -1.5), heading=0.0, speed=v_other
    )
    return {"ego": ego, "other": other}


def run_peer(name: str, attempts: int, seed: int, spec: ScenarioSpec) -> dict[str, Any]:
    """Run ``attempts`` of peer ``name``; count valid runs and distinct classes."""
    judge = Judge(spec)
    rng = np.random.default_rng(seed)
    make = naive if name == "naive" else strong
    keys: set[str] = set()
    valid = 0
    start = time.perf_counter()
    for _ in range(attempts):
        key = judge.key(make(rng, spec))
        if key is not None:
            valid += 1
            keys.add(key)
    seconds = time.perf_counter() - start
    return {
        "generator": name,
        "attempts": attempts,
        "valid": valid,
        "distinct_classes": len(keys),
        "seconds": seconds,
        "valid_distinct_per_second": len(keys) / seconds,
    }


def run_smt(n: int, seed: int, spec: ScenarioSpec) -> dict[str, Any]:
    """Enumerate ``n`` scenarios with the all-SMT enumerator."""
    e = Enumerator(spec, config=SolverConfig(seed=seed))
    start = time.perf_counter()
    found = list(e.run(n))
    seconds = time.perf_counter() - start
    return {
        "generator": "all-SMT",
        "attempts": n,
        "valid": len(found),
        "distinct_classes": len({sc.class_key for sc in found}),
        "seconds": seconds,
        "valid_distinct_per_second": len(found) / seconds,
    }


def main(argv: list[str] | None = None) -> int:
    """Run the three generators, print the table and the ratios, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=1000, help="attempts per peer")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="200 attempts, 50 models")
    args = parser.parse_args(argv)
    attempts = 200 if args.quick else args.attempts
    spec = load_scenario(bundled_scenario("overtake"))
    rows = [
        run_peer("naive", attempts, args.seed, spec),
        run_peer("strong", attempts, args.seed, spec),
        run_smt(50 if args.quick else attempts, args.seed, spec),
    ]
    smt = rows[-1]["valid_distinct_per_second"]
    print(
        f"{'generator':<9} {'attempts':>8} {'valid':>6} {'classes':>7} {'s':>7} {'distinct/s':>10}"
    )
    for r in rows:
        print(
            f"{r['generator']:<9} {r['attempts']:>8} {r['valid']:>6} {r['distinct_classes']:>7} "
            f"{r['seconds']:>7.1f} {r['valid_distinct_per_second']:>10.2f}"
        )
    ratios = {}
    for r in rows[:2]:
        rate = r["valid_distinct_per_second"]
        ratios[r["generator"]] = smt / rate if rate > 0 else math.inf
        shown = f"{ratios[r['generator']]:.1f}x" if rate > 0 else "inf (no valid run)"
        print(f"all-SMT / {r['generator']}: {shown}")
    path = write_json(
        "peers",
        {"rows": rows, "ratios": {k: (None if math.isinf(v) else v) for k, v in ratios.items()}},
    )
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
