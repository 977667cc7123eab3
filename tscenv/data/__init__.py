"""The scenarios bundled with tscenv (the paper's four demonstrations), found in a wheel too.

They are the only copy: in a checkout, ``tscenv/data/scenarios/*.yaml``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from tscenv.errors import SpecError


def bundled_names() -> tuple[str, ...]:
    """Return the names of the bundled scenarios, sorted (``left_turn``, ``overtake``, ...)."""
    folder = resources.files("tscenv.data") / "scenarios"
    return tuple(
        sorted(p.name[: -len(".yaml")] for p in folder.iterdir() if p.name.endswith(".yaml"))
    )


def bundled_scenario(name: str) -> Path:
    """Return the path of bundled scenario ``name`` (e.g. ``overtake``).

    Raises:
        SpecError: No bundled scenario has that name (the message lists them).
    """
    path = Path(str(resources.files("tscenv.data") / "scenarios" / f"{name}.yaml"))
    if not path.is_file():
        raise SpecError(
            f"no bundled scenario {name!r}; bundled: {', '.join(bundled_names())}",
            key="scenario",
        )
    return path
