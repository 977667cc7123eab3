"""The scenarios bundled with tscenv (the paper's four demonstrations), found in a wheel too.

They are the only copy: in a checkout, ``tscenv/data/scenarios/*.yaml``.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from tscenv.errors import SpecError

if TYPE_CHECKING:
    from tscenv.spec.scenario import ScenarioSpec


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


def load_named_scenario(scenario: str | Path) -> ScenarioSpec:
    """Read the abstract scenario of a YAML path or of a bundled name (``overtake``, ...).

    A file of that name wins over a bundled scenario.

    Raises:
        SpecError: Neither a file nor a bundled name (the names are listed, with the closest
            one), or a YAML that is not a valid scenario.
    """
    import difflib

    from tscenv.spec.loader import load_scenario

    text = str(scenario)
    path = Path(text)
    if path.exists():
        return load_scenario(path)
    names = bundled_names()
    if text in names:
        return load_scenario(bundled_scenario(text))
    close = difflib.get_close_matches(text, names, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    raise SpecError(
        f"{text!r} is neither a bundled scenario ({', '.join(names)}) nor a YAML file; "
        f"{hint}give a bundled name or the path of an abstract scenario",
        key="scenario",
    )
