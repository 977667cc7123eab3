"""``tscenv bench``: the benchmarks of the checkout tscenv is installed from."""

from __future__ import annotations

import argparse
import os
import re
import sys
from typing import TYPE_CHECKING

from tscenv.errors import TscenvError

if TYPE_CHECKING:
    from collections.abc import Iterable
    from pathlib import Path

HELP = "run the benchmarks of the checkout tscenv is installed from (pip install -e .)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``tscenv bench``."""
    parser.add_argument("--quick", action="store_true", help="small runs, about three minutes")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these benchmarks")
    parser.add_argument(
        "--update-readme",
        action="store_true",
        help="also rewrite the README's performance section from the results (default: not)",
    )


def project_root() -> Path | None:
    """The source checkout the running tscenv is imported from, if it is one (else None).

    A checkout has ``pyproject.toml`` naming the project ``tscenv`` and ``benchmarks/`` beside
    the ``tscenv`` package; an installed wheel has neither.
    """
    from pathlib import Path

    import tscenv

    root = Path(tscenv.__file__).resolve().parent.parent
    try:
        pyproject = (root / "pyproject.toml").read_text(encoding="utf-8")
    except OSError:
        return None
    named = re.search(r'^name\s*=\s*"tscenv"\s*$', pyproject, re.M) is not None
    return root if named and (root / "benchmarks" / "__main__.py").is_file() else None


BENCH_EXTRAS = {"agents": (("stable_baselines3", "rl"), ("torch", "rl"))}
""" Optional packages a benchmark needs, with the extra that installs them """


def run(args: argparse.Namespace) -> int:
    """Run ``python -m benchmarks`` in the checkout; return its exit status."""
    import subprocess

    root = _checkout_root()
    _check_extras(args.only or tuple(BENCH_EXTRAS))
    code = subprocess.call(_command(args), cwd=root)
    return 128 - code if code < 0 else code  # killed by signal N: 128 + N, as a shell says


def _checkout_root() -> Path:
    """The checkout tscenv is installed from (:func:`project_root`).

    Raises:
        TscenvError: tscenv is not imported from a checkout.
    """
    root = project_root()
    if root is None:
        import tscenv

        raise TscenvError(
            "tscenv bench runs the benchmarks of the tscenv checkout it is installed from "
            f"(pip install -e .); the tscenv imported here ({os.path.dirname(tscenv.__file__)}) "
            "is not in one. Nothing from the current folder is run."
        )
    return root


def _check_extras(names: Iterable[str]) -> None:
    """Check that the optional packages the benchmarks ``names`` need are installed.

    Raises:
        TscenvError: Some are missing (the message says which extra installs each).
    """
    import importlib.util

    missing = sorted(
        {
            f"{module} (pip install 'tscenv[{extra}]')"
            for name in names
            for module, extra in BENCH_EXTRAS.get(name, ())
            if importlib.util.find_spec(module) is None
        }
    )
    if missing:
        raise TscenvError(
            f"the benchmarks need {', '.join(missing)}; install it, or leave out the benchmarks "
            "that need it with --only"
        )


def _command(args: argparse.Namespace) -> list[str]:
    """The ``python -m benchmarks`` command line for the arguments of ``tscenv bench``."""
    command = [sys.executable, "-m", "benchmarks"]
    command += ["--quick"] if args.quick else []
    command += ["--only", *args.only] if args.only else []
    command += [] if args.update_readme else ["--no-readme"]
    return command
