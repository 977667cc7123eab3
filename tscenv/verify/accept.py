"""One verdict for a concrete scenario: the verifier and the scene monitor both pass it."""

from __future__ import annotations

from tscenv.scenario.concrete import ConcreteScenario
from tscenv.spec.scenario import ScenarioSpec
from tscenv.verify.checker import verify_scenario
from tscenv.verify.config import VerifyConfig
from tscenv.verify.monitor import monitor_scenario


def accepts(spec: ScenarioSpec, sc: ConcreteScenario, *, samples_per_slice: int = 100) -> bool:
    """Whether the verifier and the scene monitor both pass ``sc``.

    The verifier checks that it is drivable, the monitor that it realises ``spec``'s scenes in
    order, both sampled ``samples_per_slice`` times per slice. What every scenario tscenv emits
    must pass: the enumerator's models, a sweep's witnesses, the shipped libraries and the demo's
    scenarios.
    """
    if not verify_scenario(sc, VerifyConfig(samples_per_slice=samples_per_slice)).ok:
        return False
    return monitor_scenario(spec, sc, samples_per_slice=samples_per_slice).ok


__all__ = ["accepts"]
