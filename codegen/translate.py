"""sympy -> CasADi SX translation.

One walk over the expression tree, memoised on sympy's structural equality so each distinct
subexpression becomes one SX node, after :func:`sympy.cse` has pulled out the larger common
subexpressions. What cannot be translated faithfully raises :class:`UnsupportedExpressionError`
naming the construct, instead of a deep CasADi error later.

Semantics kept from sympy:

- ``Abs`` -> ``fabs``, ``sign`` -> ``sign`` (``sign(0) = 0`` in both), ``Heaviside(x)`` with its
  value at 0 (sympy's default ``1/2``), ``Max``/``Min`` of any arity -> ``fmax``/``fmin`` chains,
  ``Piecewise`` -> nested ``if_else`` in order (the first true condition wins, as in sympy).
- Powers: integer exponents use CasADi's integer power (exact for negative bases), ``x**(1/2)``
  -> ``sqrt``, other rational/real exponents -> ``pow`` (``nan`` for negative bases, matching
  sympy's principal value, which is not real there). ``real_root``/``cbrt`` of negative numbers
  must be written as ``sign(x) * Abs(x)**(1/3)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import casadi as ca
import sympy as sp

from switchpot.errors import UnsupportedExpressionError

_UNARY = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.asinh: ca.asinh,
    sp.acosh: ca.acosh,
    sp.atanh: ca.atanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.floor: ca.floor,
    sp.ceiling: ca.ceil,
    sp.erf: ca.erf,
}

_RELATIONS = {
    sp.StrictLessThan: lambda a, b: a < b,
    sp.LessThan: lambda a, b: a <= b,
    sp.StrictGreaterThan: lambda a, b: a > b,
    sp.GreaterThan: lambda a, b: a >= b,
    sp.Equality: lambda a, b: a == b,
    sp.Unequality: lambda a, b: a != b,
}


class Translator:
    """Translate sympy expressions over known symbols into CasADi SX.

    Parameters
    ----------
    symbols : mapping of sympy.Symbol to casadi.SX
        Every free symbol of the expressions must be here.
    """

    def __init__(self, symbols: Mapping[sp.Symbol, ca.SX]):
        self._memo: dict[sp.Basic, ca.SX] = dict(symbols)

    def __call__(self, expr: sp.Basic) -> ca.SX:
        return self._walk(sp.sympify(expr))

    def _walk(self, e: sp.Basic) -> ca.SX:
        hit = self._memo.get(e)
        if hit is not None:
            return hit
        out = self._node(e)
        self._memo[e] = out
        return out

    def _node(self, e: sp.Basic) -> ca.SX:  # noqa: C901 - one branch per sympy node type
        if isinstance(e, sp.Symbol):
            raise UnsupportedExpressionError(
                f"free symbol {e} is not an argument of the function being compiled; "
                "add it to the model's state, inputs or parameters."
            )
        if e is sp.S.true:
            return ca.SX(1)
        if e is sp.S.false:
            return ca.SX(0)
        if e is sp.I or (e.is_number and e.is_real is False):
            raise UnsupportedExpressionError(
                f"complex constant {e}: CasADi works in real numbers; keep the model real."
            )
        if e.is_Number or isinstance(e, sp.NumberSymbol):
            if e.is_real is False or e in (sp.zoo, sp.oo, -sp.oo, sp.nan):
                raise UnsupportedExpressionError(f"non-finite or complex constant {e}")
            return ca.SX(float(e))
        if isinstance(e, sp.Add):
            terms = [self._walk(a) for a in e.args]
            total = terms[0]
            for t in terms[1:]:
                total = total + t
            return total
        if isinstance(e, sp.Mul):
            factors = [self._walk(a) for a in e.args]
            prod = factors[0]
            for f in factors[1:]:
                prod = prod * f
            return prod
        if isinstance(e, sp.Pow):
            return self._pow(e)
        fn = _UNARY.get(e.func)
        if fn is not None:
            if len(e.args) != 1:
                raise UnsupportedExpressionError(f"{e.func.__name__} with {len(e.args)} arguments")
            return fn(self._walk(e.args[0]))
        if isinstance(e, sp.atan2):
            return ca.atan2(self._walk(e.args[0]), self._walk(e.args[1]))
        if isinstance(e, (sp.Max, sp.Min)):
            op = ca.fmax if isinstance(e, sp.Max) else ca.fmin
            args = [self._walk(a) for a in e.args]
            acc = args[0]
            for a in args[1:]:
                acc = op(acc, a)
            return acc
        if isinstance(e, sp.Heaviside):
            x = self._walk(e.args[0])
            at_zero = sp.Rational(1, 2) if len(e.args) == 1 else e.args[1]
            h0 = self._walk(sp.sympify(at_zero))
            return ca.if_else(x > 0, 1, ca.if_else(x < 0, 0, h0))
        if isinstance(e, sp.Piecewise):
            return self._piecewise(e)
        if type(e) in _RELATIONS:
            return _RELATIONS[type(e)](self._walk(e.lhs), self._walk(e.rhs))
        if isinstance(e, sp.And):
            acc = self._walk(e.args[0])
            for a in e.args[1:]:
                acc = ca.logic_and(acc, self._walk(a))
            return acc
        if isinstance(e, sp.Or):
            acc = self._walk(e.args[0])
            for a in e.args[1:]:
                acc = ca.logic_or(acc, self._walk(a))
            return acc
        if isinstance(e, sp.Not):
            return ca.logic_not(self._walk(e.args[0]))
        if isinstance(e, sp.re) and e.args[0].is_real:
            return self._walk(e.args[0])
        raise UnsupportedExpressionError(
            f"cannot translate {type(e).__name__} ({sp.sstr(e)[:80]}) to CasADi; rewrite it "
            "with elementary functions, Abs, sign, Max/Min, Heaviside or Piecewise."
        )

    def _pow(self, e: sp.Pow) -> ca.SX:
        base, exponent = e.args
        if exponent.is_Integer:
            k = int(exponent)
            b = self._walk(base)
            if k == -1:
                return 1 / b
            return ca.constpow(b, k) if k > 0 else 1 / ca.constpow(b, -k)
        if exponent == sp.Rational(1, 2):
            return ca.sqrt(self._walk(base))
        if exponent == sp.Rational(-1, 2):
            return 1 / ca.sqrt(self._walk(base))
        if exponent.is_Number:
            if exponent.is_real is False:
                raise UnsupportedExpressionError(f"complex exponent in {e}")
            return ca.constpow(self._walk(base), float(exponent))
        if base == sp.E:
            return ca.exp(self._walk(exponent))
        return ca.power(self._walk(base), self._walk(exponent))

    def _piecewise(self, e: sp.Piecewise) -> ca.SX:
        pieces = list(e.args)
        expr, cond = pieces[-1]
        if cond is sp.S.true:
            result = self._walk(expr)
        else:
            # sympy leaves the value undefined where no condition holds: make that visible.
            result = ca.if_else(self._walk(cond), self._walk(expr), float("nan"))
        for expr, cond in reversed(pieces[:-1]):
            result = ca.if_else(self._walk(cond), self._walk(expr), result)
        return result


def to_casadi(
    exprs: sp.MatrixBase | Sequence[sp.Basic] | sp.Basic,
    symbols: Mapping[sp.Symbol, ca.SX],
    *,
    cse: bool = True,
) -> ca.SX:
    """Translate a sympy matrix (or list, or scalar) into a dense CasADi SX matrix.

    Parameters
    ----------
    exprs : sympy matrix, sequence of expressions, or expression
        What to translate; a matrix keeps its shape, a sequence becomes a column.
    symbols : mapping of sympy.Symbol to casadi.SX
        Scalar SX symbol (or expression) for every free symbol of ``exprs``.
    cse : bool, optional
        Run :func:`sympy.cse` first (default True).

    Returns
    -------
    casadi.SX
        Same shape as ``exprs``.

    Raises
    ------
    UnsupportedExpressionError
        A construct with no faithful CasADi counterpart, or a free symbol not in ``symbols``.
    """
    if isinstance(exprs, sp.MatrixBase):
        shape = exprs.shape
        flat = list(exprs)  # row-major
    elif isinstance(exprs, (list, tuple)):
        shape = (len(exprs), 1)
        flat = [sp.sympify(x) for x in exprs]
    else:
        shape = (1, 1)
        flat = [sp.sympify(exprs)]
    translator = Translator(symbols)
    if cse and flat:
        replacements, reduced = sp.cse(flat, order="none")
        for sym, sub in replacements:
            translator._memo[sym] = translator(sub)
        flat = reduced
    values = [translator(x) for x in flat]
    out = ca.SX.zeros(shape[0], shape[1])
    for idx, val in enumerate(values):
        out[idx // shape[1], idx % shape[1]] = val
    return out
