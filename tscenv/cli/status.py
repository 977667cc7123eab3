"""The exit status of every ``tscenv`` sub-command: the one table of exit codes.

====  =================================================================================
code  meaning
====  =================================================================================
0     success
1     a check failed: the verifier or the scene monitor (``solve``, ``verify``, models
      ``sample`` dropped), a replay that did not realise its scenario (``replay``), a
      benchmark (``bench``)
2     bad input (a spec, library, argument or config; the message names file, line and
      key where there are ones), a missing optional package, or an unsatisfiable scenario
      (the message names a minimised unsat core)
3     solver timeout: z3 gave up (never reported as unsatisfiable)
130   interrupted (Ctrl-C), including a solver check that z3 reports as interrupted
141   broken pipe: the reader of the output went away (``tscenv ... | head``)
====  =================================================================================

Every input is checked against the limits of :mod:`tscenv.spec.limits` before any work, and
a missing optional package (``video``, ``rl``, ``export``, ``commonroad``) is reported before
the work that needs it starts. :data:`EXIT_CODES` is the same table in short, for the help.
"""

from __future__ import annotations

EXIT_OK = 0
""" Success """
EXIT_CHECK_FAILED = 1
""" A verifier, monitor, replay or benchmark check failed """
EXIT_BAD_INPUT = 2
""" Bad input, a missing optional package, or an unsatisfiable scenario """
EXIT_TIMEOUT = 3
""" The solver gave up """
EXIT_INTERRUPTED = 130
""" Interrupted (128 + SIGINT) """
EXIT_BROKEN_PIPE = 141
""" The output's reader went away (128 + SIGPIPE) """

EXIT_CODES: tuple[tuple[int, str], ...] = (
    (EXIT_OK, "ok"),
    (EXIT_CHECK_FAILED, "a check failed"),
    (EXIT_BAD_INPUT, "bad input or unsatisfiable"),
    (EXIT_TIMEOUT, "solver timeout"),
    (EXIT_INTERRUPTED, "interrupted"),
    (EXIT_BROKEN_PIPE, "broken pipe"),
)
""" Every exit code with its meaning in a few words (the main help's epilog) """


class Interrupted(KeyboardInterrupt):
    """A solver check that z3 reports as interrupted: the command stops as for Ctrl-C."""


def epilog() -> str:
    """The exit codes as the main help lists them."""
    return "Exit status: " + ", ".join(f"{code} {what}" for code, what in EXIT_CODES) + "."


__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "EXIT_CHECK_FAILED",
    "EXIT_CODES",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "EXIT_TIMEOUT",
    "Interrupted",
    "epilog",
]
