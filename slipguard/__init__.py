"""slipguard: a control-barrier-function safety filter for driving at the limit of grip.

``SafetyFilter()`` is the compiled default filter (the look-ahead (backup-set) barrier),
``ScheduledFilter()`` the same filter taking the host's friction estimate (its rollout runs at
it), ``FrictionAwareFilter()`` the one that estimates the friction itself; each has
``.bounded()``, the one-step ECBF filter (its ellipse scheduled on speed and friction);
``slipguard.reference.solve_clarabel`` solves the same QP with Clarabel; ``Status`` names the
step status codes.
"""
from .bindings.filter import SafetyFilter, StepInfo
from .bindings.friction_aware import FrictionAwareFilter
from .bindings.scheduled import ScheduledFilter
from .codegen.status import Status

__all__ = ["SafetyFilter", "ScheduledFilter", "FrictionAwareFilter", "StepInfo", "Status"]
__version__ = "0.1.0"
