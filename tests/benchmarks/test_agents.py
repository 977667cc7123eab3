"""The agent benchmark's table and README sections (``benchmarks.agents``)."""

from __future__ import annotations

from pathlib import Path


def test_benchmark_table_lists_every_agent() -> None:
    from benchmarks.agents import table_markdown

    rate = {"rate": 0.5, "ci95": [0.2, 0.8]}
    rows = [
        {
            "agent": name,
            "success": rate,
            "collision": rate,
            "offroad": {"rate": None, "ci95": [0.0, 1.0]},
            "mean_scenes_reached": 3.0,
            "mean_return": 0.5,
        }
        for name in ("oracle", "ppo")
    ]
    text = table_markdown(rows)
    assert "| PPO, `configs/agents/ppo_overtake.yaml` | 50.0% [20.0%, 80.0%] |" in text
    assert text.count("\n") == 4


def test_benchmark_rewrites_only_the_readme_agent_section(tmp_path: Path) -> None:
    from benchmarks.agents import END, START, update_readme

    rate = {"rate": 0.25, "ci95": [0.1, 0.5]}
    row = {"agent": "idm", "success": rate, "collision": rate, "offroad": rate}
    result = {
        "env": "TSCOvertake-v0",
        "episodes": 4,
        "seed": 0,
        "training": {"ppo": {"total_timesteps": 2048, "seconds": 10.0, "steps_per_second": 204.8}},
        "rows": [{**row, "mean_scenes_reached": 1.0, "mean_return": 2.0}],
    }
    readme = tmp_path / "README.md"
    readme.write_text(f"# t\n\nbefore\n{START}\nold table\n{END}\nafter\n", encoding="utf-8")
    assert update_readme(result, readme)
    text = readme.read_text(encoding="utf-8")
    assert text.startswith("# t\n\nbefore\n") and text.endswith(f"{END}\nafter\n")
    assert "old table" not in text and "| IDM/MOBIL | 25.0% [10.0%, 50.0%] |" in text
    assert "PPO 2048 steps in 10 s (205 env steps/s)" in text
    assert not update_readme(result, readme)  # unchanged
    bare = tmp_path / "bare.md"
    bare.write_text("no markers\n", encoding="utf-8")
    assert not update_readme(result, bare) and bare.read_text() == "no markers\n"


def test_a_reactive_run_rewrites_its_own_table_and_leaves_the_replay_one(tmp_path: Path) -> None:
    from benchmarks.agents import END, START, update_readme

    rate = {"rate": 0.5, "ci95": [0.2, 0.8]}
    row = {"agent": "idle", "success": rate, "collision": rate, "offroad": rate}
    result = {
        "env": "TSCOvertake-v0",
        "episodes": 4,
        "seed": 0,
        "traffic": "reactive",
        "training": {},
        "rows": [{**row, "mean_scenes_reached": 1.0, "mean_return": 2.0}],
    }
    start, end = "<!-- agents-reactive:start -->", "<!-- agents-reactive:end -->"
    readme = tmp_path / "README.md"
    readme.write_text(f"{START}\nreplay table\n{END}\n{start}\nold\n{end}\n", encoding="utf-8")
    assert update_readme(result, readme)
    text = readme.read_text(encoding="utf-8")
    assert "replay table" in text and "old" not in text.split(start)[1]
    assert "--traffic reactive" in text and "| idle | 50.0% [20.0%, 80.0%] |" in text
