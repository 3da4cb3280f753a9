"""Emit a CasADi SX Function as one self-contained C function, from its instruction list.

CasADi's own CodeGenerator leaves parameters unused (``iw``, ``w``, ``mem``), keeps double
literals and math in a float build, and names helpers without our prefix. Walking the
instruction list ourselves gives code that passes ``-Wall -Wextra -Werror -pedantic
-Wconversion -Wdouble-promotion``, a true single-precision variant, and nothing but one
``static`` function per term set. The arithmetic is CasADi's, operation for operation, unless
the caller asks for ``reciprocals`` (the look-ahead rollout's functions, codegen/backup.py):
then a division by a constant is written as a multiplication by the constant's reciprocal,
which the compiler folds. A division takes over a dozen cycles on current x86 cores and tens
on a Cortex-M7's double FPU, where a multiplication takes a few and is pipelined; the model
divides by its mass, inertia and tire scales and the rollout's series by factorials: 121 of
a look-ahead stage's 249 divisions (with its adjoint) are by a constant. Callgrind counts
both as one instruction, so this shows in time, not in counts. x * (1/c) is within one unit
in the last place of x / c, and the same bits where c is a power of two
(tests/test_codegen.py).
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

# C spelling of each operation: {x}, {y} are operands; {f} is the math suffix ("" or "f").
_UNARY = {
    ca.OP_ASSIGN: "{x}", ca.OP_NEG: "(-{x})", ca.OP_SQ: "{x}*{x}", ca.OP_TWICE: "{x}+{x}",
    ca.OP_INV: "{one}/{x}", ca.OP_EXP: "exp{f}({x})", ca.OP_LOG: "log{f}({x})",
    ca.OP_SQRT: "sqrt{f}({x})", ca.OP_SIN: "sin{f}({x})", ca.OP_COS: "cos{f}({x})",
    ca.OP_TAN: "tan{f}({x})", ca.OP_ASIN: "asin{f}({x})", ca.OP_ACOS: "acos{f}({x})",
    ca.OP_ATAN: "atan{f}({x})", ca.OP_SINH: "sinh{f}({x})", ca.OP_COSH: "cosh{f}({x})",
    ca.OP_TANH: "tanh{f}({x})", ca.OP_FABS: "fabs{f}({x})", ca.OP_FLOOR: "floor{f}({x})",
    ca.OP_CEIL: "ceil{f}({x})", ca.OP_LOG1P: "log1p{f}({x})", ca.OP_EXPM1: "expm1{f}({x})",
    ca.OP_NOT: "({x}=={zero}?{one}:{zero})",
    ca.OP_SIGN: "({x}<{zero}?-{one}:({x}>{zero}?{one}:{zero}))",
}
_BINARY = {
    ca.OP_ADD: "{x}+{y}", ca.OP_SUB: "{x}-{y}", ca.OP_MUL: "{x}*{y}", ca.OP_DIV: "{x}/{y}",
    ca.OP_POW: "pow{f}({x},{y})", ca.OP_CONSTPOW: "pow{f}({x},{y})",
    ca.OP_ATAN2: "atan2{f}({x},{y})", ca.OP_HYPOT: "hypot{f}({x},{y})",
    # fmin and fmax written out, as glibc's compute them (the operand that is not NaN; on a
    # tie, +0 against -0 among them, the first): gcc calls libm for fmin() at the build flags,
    # about ten instructions a call where this is two or three, and the rollout clamps 240
    # times a step
    ca.OP_FMIN: "((isnan({y})||{x}<={y})?{x}:{y})",
    ca.OP_FMAX: "((isnan({y})||{x}>={y})?{x}:{y})",
    ca.OP_FMOD: "fmod{f}({x},{y})", ca.OP_COPYSIGN: "copysign{f}({x},{y})",
    ca.OP_LT: "({x}<{y}?{one}:{zero})", ca.OP_LE: "({x}<={y}?{one}:{zero})",
    ca.OP_EQ: "({x}=={y}?{one}:{zero})", ca.OP_NE: "({x}!={y}?{one}:{zero})",
    ca.OP_AND: "({x}!={zero}&&{y}!={zero}?{one}:{zero})",
    ca.OP_OR: "({x}!={zero}||{y}!={zero}?{one}:{zero})",
    ca.OP_IF_ELSE_ZERO: "({x}!={zero}?{y}:{zero})",
}


def c_literal(value: float, single: bool) -> str:
    """An exact C literal: shortest round-trip repr (== %.17g) for double, float32 + 'f'."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite constant {value!r} cannot be emitted")
    text = repr(float(np.float32(value))) if single else repr(float(value))
    if "e" not in text and "." not in text:
        text += ".0"
    text = text + "f" if single else text
    return f"({text})" if text.startswith("-") else text


def _reciprocal_is_safe(value: float, single: bool) -> bool:
    """Whether x / value may be written x * (1 / value): value and its reciprocal both finite,
    nonzero and normal in the build's precision (a subnormal divisor's reciprocal overflows,
    a huge one's loses its precision)."""
    real = np.float32 if single else np.float64
    tiny, divisor = np.finfo(real).tiny, real(value)
    with np.errstate(all="ignore"):
        inverse = real(1.0) / divisor
    return bool(all(np.isfinite(v) and abs(v) >= tiny for v in (divisor, inverse)))


def _reads_and_writes(fn: ca.Function, k: int) -> tuple[list[int], list[int]]:
    """The work variables instruction k reads and writes (an input's and an output's other
    indices are the argument's and its nonzero's, not work variables)."""
    op, ins, outs = fn.instruction_id(k), fn.instruction_input(k), fn.instruction_output(k)
    if op == ca.OP_INPUT:
        return [], [outs[0]]
    if op == ca.OP_OUTPUT:
        return [ins[0]], []
    if op == ca.OP_CONST:
        return [], [outs[0]]
    return list(ins), [outs[0]]


def _reciprocal_plan(fn: ca.Function, single: bool) -> tuple[dict[int, int], set[int]]:
    """Which divisions of ``fn`` divide by a constant (``_reciprocal_is_safe``): {division's
    instruction: the constant's instruction}; and the constant instructions that nothing else
    reads, which are left out (a dead store is MISRA's dead code and gcc's set-but-unused)."""
    holder: dict[int, int] = {}  # work variable -> the constant instruction it holds now
    folded: dict[int, int] = {}
    read: set[int] = set()
    constants = []
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        reads, writes = _reads_and_writes(fn, k)
        if op == ca.OP_DIV and reads[1] in holder:
            folded[k] = holder[reads[1]]
            reads = reads[:1]
        read.update(holder[w] for w in reads if w in holder)
        for w in writes:
            holder.pop(w, None)
        if op == ca.OP_CONST:
            constants.append(k)
            if _reciprocal_is_safe(fn.instruction_constant(k), single):
                holder[writes[0]] = k
    return folded, {k for k in constants if k not in read and k in folded.values()}


def _constant_text(value: float, single: bool, constant_names: dict[float, str]) -> str:
    """A constant as the C writes it: its name where it has one, else its exact literal."""
    return constant_names.get(value) or c_literal(value, single)


def emit_function(fn: ca.Function, name: str, real: str, single: bool,
                  constant_names: dict[float, str] | None = None,
                  reciprocals: bool = False) -> str:
    """C source of ``static void name(const real *in0, ..., real *out0, ...)``.

    Every input and output of ``fn`` must be dense; inputs are read, outputs fully written.
    A constant whose value is a key of ``constant_names`` is written as that name (a macro the caller
    defines with the same literal), so the C says ``lf`` where it means lf.
    ``reciprocals``: a division by a constant (a work variable last set by a constant) is
    written ``x*(1.0/c)``, the reciprocal folded at compile time (the module's doc). Asked for
    by the rollout's functions only, where the step's time is: the one-step, paper and
    estimator builds and the simulated cars keep CasADi's divisions (the one-step float
    build's worst state against its double build, a cancellation at 2.3 m/s, moved from 1.0 %
    to 3.4 % of its floor with them, past the 2 % its test states).
    """
    constant_names = constant_names or {}
    for i in range(fn.n_out()):
        if not fn.sparsity_out(i).is_dense():
            raise ValueError(f"{fn.name()}: output {i} must be dense (use ca.densify)")
    for i in range(fn.n_in()):
        if not fn.sparsity_in(i).is_dense():
            raise ValueError(f"{fn.name()}: input {i} must be dense")
    sfx = "f" if single else ""
    zero, one = c_literal(0.0, single), c_literal(1.0, single)
    args = [f"const {real} *in{i}" for i in range(fn.n_in())]
    args += [f"{real} *out{i}" for i in range(fn.n_out())]
    lines = []
    folded, unread = _reciprocal_plan(fn, single) if reciprocals else ({}, set())
    work: set[int] = set()  # the work variables the body uses (declared below)
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        ins, outs = fn.instruction_input(k), fn.instruction_output(k)
        if k in unread:  # a constant only ever read as a folded divisor
            continue
        reads, writes = _reads_and_writes(fn, k)
        work.update(reads[:1] if k in folded else reads)
        work.update(writes)
        if k in folded:
            text = _constant_text(fn.instruction_constant(folded[k]), single, constant_names)
            lines.append(f"  w{outs[0]} = w{ins[0]}*({one}/{text});")
        elif op == ca.OP_INPUT:
            lines.append(f"  w{outs[0]} = in{ins[0]}[{ins[1]}];")
        elif op == ca.OP_OUTPUT:
            lines.append(f"  out{outs[0]}[{outs[1]}] = w{ins[0]};")
        elif op == ca.OP_CONST:
            text = _constant_text(fn.instruction_constant(k), single, constant_names)
            lines.append(f"  w{outs[0]} = {text};")
        elif op in _UNARY:
            expr = _UNARY[op].format(x=f"w{ins[0]}", f=sfx, zero=zero, one=one)
            lines.append(f"  w{outs[0]} = {expr};")
        elif op in _BINARY:
            expr = _BINARY[op].format(x=f"w{ins[0]}", y=f"w{ins[1]}", f=sfx, zero=zero, one=one)
            lines.append(f"  w{outs[0]} = {expr};")
        else:
            raise NotImplementedError(f"{fn.name()}: CasADi operation {op} has no C spelling")
    head = [f"static void {name}({', '.join(args)}) {{"]
    if work:
        head.append(f"  {real} {', '.join(f'w{k}' for k in sorted(work))};")
    return "\n".join(head + lines + ["}"]) + "\n"
