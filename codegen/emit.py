"""Emit a CasADi SX Function as one self-contained C function, from its instruction list.

CasADi's own CodeGenerator leaves parameters unused (``iw``, ``w``, ``mem``), keeps double
literals and math in a float build, and names helpers without our prefix. Walking the
instruction list ourselves gives code that passes ``-Wall -Wextra -Werror -pedantic
-Wconversion -Wdouble-promotion``, a true single-precision variant, and nothing but one
``static`` function per term set. The arithmetic is CasADi's, operation for operation.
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


def emit_function(fn: ca.Function, name: str, real: str, single: bool,
                  constant_names: dict[float, str] | None = None) -> str:
    """C source of ``static void name(const real *in0, ..., real *out0, ...)``.

    Every input and output of ``fn`` must be dense; inputs are read, outputs fully written.
    A constant whose value is a key of ``constant_names`` is written as that name (a macro the caller
    defines with the same literal), so the C says ``lf`` where it means lf.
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
    lines = [f"static void {name}({', '.join(args)}) {{"]
    n_work = fn.sz_w()
    if n_work:
        names = ", ".join(f"w{k}" for k in range(n_work))
        lines.append(f"  {real} {names};")
    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        ins, outs = fn.instruction_input(k), fn.instruction_output(k)
        if op == ca.OP_INPUT:
            lines.append(f"  w{outs[0]} = in{ins[0]}[{ins[1]}];")
        elif op == ca.OP_OUTPUT:
            lines.append(f"  out{outs[0]}[{outs[1]}] = w{ins[0]};")
        elif op == ca.OP_CONST:
            value = fn.instruction_constant(k)
            lines.append(f"  w{outs[0]} = {constant_names.get(value) or c_literal(value, single)};")
        elif op in _UNARY:
            expr = _UNARY[op].format(x=f"w{ins[0]}", f=sfx, zero=zero, one=one)
            lines.append(f"  w{outs[0]} = {expr};")
        elif op in _BINARY:
            expr = _BINARY[op].format(x=f"w{ins[0]}", y=f"w{ins[1]}", f=sfx, zero=zero, one=one)
            lines.append(f"  w{outs[0]} = {expr};")
        else:
            raise NotImplementedError(f"{fn.name()}: CasADi operation {op} has no C spelling")
    lines.append("}")
    return "\n".join(lines) + "\n"
