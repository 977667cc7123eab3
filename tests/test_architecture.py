"""The stage walls of DESIGN.md's package layout, checked on the sources and on a fresh import."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import tscenv

ROOT = Path(tscenv.__file__).parent
HEAVY = ("gymnasium", "highway_env", "z3", "matplotlib", "torch", "stable_baselines3", "ray")


def _imports(path: Path) -> set[str]:
    """Every absolute module a source file imports, at any depth (function bodies included)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names.add(node.module)
    return names


def _stage_imports(stage: str) -> dict[str, set[str]]:
    return {str(p.relative_to(ROOT)): _imports(p) for p in sorted((ROOT / stage).rglob("*.py"))}


def test_tscenv_imports_nothing_from_the_agents_package() -> None:
    # Agents are found through the 'tscenv.agents' entry point (tscenv.evaluation.policy).
    found = {
        str(p.relative_to(ROOT)): sorted(m for m in _imports(p) if m.split(".")[0] == "agents")
        for p in sorted(ROOT.rglob("*.py"))
    }
    assert {k: v for k, v in found.items() if v} == {}


@pytest.mark.parametrize(
    ("stage", "forbidden"),
    [
        ("replay", ("tscenv.solve", "tscenv.encoding", "tscenv.envs", "tscenv.evaluation", "z3")),
        ("spec", ("tscenv.", "z3", "numpy")),  # tscenv.errors alone (below)
        ("geometry", ("tscenv.encoding", "tscenv.solve", "tscenv.replay", "z3")),
        ("scenario", ("tscenv.encoding", "tscenv.solve", "tscenv.replay", "z3")),
        ("export", ("tscenv.encoding", "tscenv.solve", "tscenv.replay", "z3")),
    ],
)
def test_a_stage_imports_nothing_of_the_stages_below_it(
    stage: str, forbidden: tuple[str, ...]
) -> None:
    allowed = ("tscenv.errors", f"tscenv.{stage}")
    bad = {
        path: sorted(m for m in mods if m.startswith(forbidden) and not m.startswith(allowed))
        for path, mods in _stage_imports(stage).items()
    }
    assert {k: v for k, v in bad.items() if v} == {}


def test_only_the_encoding_and_the_solver_import_z3() -> None:
    stages = {"encoding", "solve"}
    found = {}
    for path in sorted(ROOT.rglob("*.py")):
        stage = path.relative_to(ROOT).parts[0]
        if stage in stages:
            continue
        if any(m.split(".")[0] == "z3" for m in _imports(path)):  # at any depth
            found[str(path.relative_to(ROOT))] = True
    assert found == {}


def test_no_stage_below_evaluation_plots() -> None:
    # Drawing is the evaluation stage's (and the CLI's); the solver hands its results over.
    plotting = {"matplotlib", "PIL"}
    found = {
        str(path.relative_to(ROOT))
        for stage in ("spec", "geometry", "encoding", "solve", "scenario", "verify")
        for path in sorted((ROOT / stage).rglob("*.py"))
        if any(m.split(".")[0] in plotting for m in _imports(path))  # at any depth
    }
    assert found == set()


def test_the_lower_stages_import_with_the_heavy_packages_absent() -> None:
    # Each heavy package made unimportable (None in sys.modules), then the lower stages and
    # the agent-free part of the command line are imported in a fresh interpreter.
    code = (
        "import sys\n"
        f"for name in {HEAVY!r}:\n"
        "    sys.modules[name] = None\n"
        "import tscenv, tscenv.spec.loader, tscenv.scenario.io, tscenv.verify\n"
        "import tscenv.verify.command, tscenv.geometry.bezier, tscenv.evaluation.policy\n"
        f"loaded = sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}"
        " and sys.modules[m] is not None)\n"
        "print(loaded)\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "[]"


def test_the_agent_registry_is_found_through_its_entry_point(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from tscenv.errors import TscenvError
    from tscenv.evaluation.policy import REGISTRY_ENV, agent_registry

    registry = agent_registry("default")
    assert "idm" in registry.BASELINES and registry.__name__ == "agents.registry"  # type: ignore[attr-defined]
    monkeypatch.setenv(REGISTRY_ENV, "nobody")
    agent_registry.cache_clear()
    try:
        with pytest.raises(TscenvError, match="no agent registry 'nobody' is installed"):
            agent_registry()
    finally:
        agent_registry.cache_clear()
