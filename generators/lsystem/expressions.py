"""Safe arithmetic for parametric L-systems: a whitelisted subset of Python's ``ast``.

Expressions (module arguments, rule conditions) are parsed once into closures;
raw ``eval`` is never used. ``^`` is power, ``&&``/``||`` are and/or, as in ABOP.
"""
from __future__ import annotations

import ast
import math
import operator
from typing import Callable, Mapping

Env = Mapping[str, float]
Compiled = Callable[[Env], float]

_BINARY = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
    ast.Pow: operator.pow, ast.Mod: operator.mod, ast.FloorDiv: operator.floordiv,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Not: operator.not_}
_COMPARE = {
    ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
    ast.Eq: operator.eq, ast.NotEq: operator.ne,
}
FUNCTIONS: dict[str, Callable[..., float]] = {
    "sin": lambda d: math.sin(math.radians(d)), "cos": lambda d: math.cos(math.radians(d)),
    "tan": lambda d: math.tan(math.radians(d)), "sqrt": math.sqrt, "exp": math.exp, "log": math.log,
    "abs": abs, "min": min, "max": max, "floor": math.floor, "ceil": math.ceil, "pow": math.pow,
}
CONSTANTS = {"pi": math.pi, "e": math.e}


class ExpressionError(ValueError):
    """An expression that cannot be parsed or uses something outside the whitelist."""

    def __init__(self, message: str, offset: int = 0) -> None:
        super().__init__(message)
        self.offset = offset


def _translate(source: str) -> str:
    out = source.replace("&&", " and").replace("||", " or")
    return out.replace("^", "**")


def names_in(source: str) -> set[str]:
    """The variable names an expression reads (functions and constants excluded)."""
    tree = ast.parse(_translate(source).strip(), mode="eval")
    called = {n.func.id for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} - called - set(CONSTANTS)


def compile_expression(source: str, known: set[str] | None = None) -> Compiled:
    """Parse ``source`` into a function of an environment; ``known`` names are checked up front."""
    text = _translate(source).strip()
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        offset = exc.offset - 1 if exc.offset else len(text)  # 0: the expression ended too early
        raise ExpressionError(f"syntax error in expression '{source.strip()}'", offset) from None
    return _build(tree.body, source, known)


def _build(node: ast.AST, source: str, known: set[str] | None) -> Compiled:
    build = lambda n: _build(n, source, known)  # noqa: E731
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        value = float(node.value)
        return lambda env: value
    if isinstance(node, ast.Name):
        name = node.id
        if name in CONSTANTS:
            value = CONSTANTS[name]
            return lambda env: value
        if known is not None and name not in known:
            raise ExpressionError(f"undefined parameter '{name}' in expression '{source.strip()}'", node.col_offset)
        return lambda env: env[name]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        op, left, right = _BINARY[type(node.op)], build(node.left), build(node.right)
        return lambda env: op(left(env), right(env))
    if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
        op, operand = _UNARY[type(node.op)], build(node.operand)
        return lambda env: op(operand(env))
    if isinstance(node, ast.BoolOp):
        parts = [build(v) for v in node.values]
        if isinstance(node.op, ast.And):
            return lambda env: all(p(env) for p in parts)
        return lambda env: any(p(env) for p in parts)
    if isinstance(node, ast.Compare) and all(type(o) in _COMPARE for o in node.ops):
        ops = [_COMPARE[type(o)] for o in node.ops]
        terms = [build(node.left)] + [build(c) for c in node.comparators]

        def compare(env: Env) -> bool:
            values = [t(env) for t in terms]
            return all(op(a, b) for op, a, b in zip(ops, values, values[1:]))

        return compare
    if isinstance(node, ast.IfExp):
        test, body, orelse = build(node.test), build(node.body), build(node.orelse)
        return lambda env: body(env) if test(env) else orelse(env)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS and not node.keywords:
        func, args = FUNCTIONS[node.func.id], [build(a) for a in node.args]
        return lambda env: func(*(a(env) for a in args))
    what = type(node).__name__ if not isinstance(node, ast.Call) else "call of an unknown function"
    raise ExpressionError(f"'{ast.unparse(node)}' ({what}) is not allowed in expression '{source.strip()}'",
                          getattr(node, "col_offset", 0))
