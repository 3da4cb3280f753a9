"""The runtime is thin: importing slipguard and stepping every committed filter (fixed,
scheduled, friction-aware; the default and the one-step) loads neither CasADi nor codegen,
checked in a fresh interpreter."""
import json
import subprocess
import sys

SCRIPT = r"""
import json, sys
import slipguard
x, u = [0.3, -0.2, 8.0, 0.05, 300.0], [1.0, 200.0]
for f in (slipguard.SafetyFilter(), slipguard.SafetyFilter.bounded()):
    f.step(x, u)
    f.step_batch([x, x], [u, u])
for g in (slipguard.ScheduledFilter(), slipguard.ScheduledFilter.bounded()):
    g.step(x, u, 0.3)
for fa in (slipguard.FrictionAwareFilter(), slipguard.FrictionAwareFilter.bounded()):
    fa.step(x, u)
    fa.step_batch([x, x], [u, u])
heavy = sorted(m for m in sys.modules
               if m == "casadi" or m.startswith(("casadi.", "slipguard.codegen.generate",
                                                 "slipguard.symbolic.model")))
print(json.dumps(heavy))
"""


def test_stepping_a_committed_filter_imports_no_casadi():
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []
