from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import tscenv.verify
from tscenv.scenario.concrete import ActorTrajectory, SliceCurve
from tscenv.scenario.state import sample_slices
from tscenv.spec.vehicle import VehicleParams
from tscenv.verify.sampling import sample_actor

VERIFY_DIR = Path(tscenv.verify.__file__).parent
FORBIDDEN = ("tscenv.encoding", "tscenv.solve", "tscenv.geometry", "tscenv.scenario.state")
# The file layer, and the user-written specs of stage 1 (for the scene monitor); no z3 in either.
ALLOWED = (
    "tscenv.errors",
    "tscenv.scenario.concrete",
    "tscenv.scenario.io",
    "tscenv.spec",
    "tscenv.verify",
)


def imported_modules(path: Path) -> set[str]:
    names: set[str] = set()
    package = "tscenv.verify"
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def test_verify_sources_import_only_the_file_layer() -> None:
    files = sorted(VERIFY_DIR.glob("*.py"))
    assert len(files) >= 5
    for path in files:
        for name in imported_modules(path):
            assert not name.startswith(FORBIDDEN), f"{path.name} imports {name}"
            if name.startswith("tscenv"):
                assert name == "tscenv" or name.startswith(ALLOWED), f"{path.name} imports {name}"


def test_importing_and_running_the_verifier_loads_no_forbidden_module() -> None:
    code = (
        "import sys, numpy as np\n"
        "from tscenv.scenario.concrete import ActorTrajectory, ConcreteScenario, SliceCurve\n"
        "from tscenv.spec.vehicle import VehicleParams\n"
        "from tscenv.verify import verify_scenario\n"
        "from tscenv.verify.command import run\n"
        "c = SliceCurve(points=np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))\n"
        "a = ActorTrajectory(params=VehicleParams(), slices=(c,))\n"
        "sc = ConcreteScenario(id='x', abstract='x', degree=2, slice_duration=1.0, n_slices=1,"
        " actors={'ego': a})\n"
        "assert verify_scenario(sc).ok\n"
        f"bad = [m for m in sys.modules if m.startswith({FORBIDDEN!r})]\n"
        "print(bad)\n"
        "assert not bad, bad\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


@settings(max_examples=40, deadline=None)
@given(
    degree=st.integers(2, 5),
    data=st.data(),
    delta=st.floats(0.1, 10.0),
)
def test_two_independent_evaluators_agree(degree: int, data: st.DataObject, delta: float) -> None:
    n_slices = data.draw(st.integers(1, 3))
    coords = st.floats(-1e3, 1e3)
    slices = tuple(
        SliceCurve(
            points=np.array(
                data.draw(
                    st.lists(st.tuples(coords, coords), min_size=degree + 1, max_size=degree + 1)
                )
            ),
            reverse=data.draw(st.booleans()),
            heading_interval_deg=(0.0, 0.0),
        )
        for _ in range(n_slices)
    )
    traj = ActorTrajectory(params=VehicleParams(), slices=slices)
    ours = sample_actor("a", traj, delta, 17)
    theirs = sample_slices(traj, delta, 17)
    scale = 1e-12 * (1 + np.abs(ours.points).max())
    np.testing.assert_allclose(ours.t.reshape(-1), theirs.t, rtol=1e-15)
    np.testing.assert_allclose(ours.position.reshape(-1, 2), theirs.position, atol=scale * 10)
    np.testing.assert_allclose(
        ours.velocity.reshape(-1, 2)[:, 0], theirs.vx, atol=scale * 100 / delta
    )
    np.testing.assert_allclose(ours.speed.reshape(-1), theirs.speed, atol=scale * 100 / delta)
