"""The filter's interface in numbers and names: the sizes and order of the state, the input and
the constraint terms, shared by the symbolic model, the generated C and the runtime bindings.

No CasADi here: stepping a compiled filter imports this module, never the symbolic model.
"""
from __future__ import annotations

NX = 5  # state x = [r, beta, V, delta, tau]
NU = 2  # input u = [delta_dot, tau_dot]
STATE_NAMES = ("r", "beta", "V", "delta", "tau")
INPUT_NAMES = ("delta_dot", "tau_dot")
# The constraint terms C's eval_terms writes, in order: h, L_f h, L_f^2 h, L_gL_f h (2 entries).
TERM_NAMES = ("h", "lfh", "lf2h", "lglfh_delta", "lglfh_tau")
