"""numpy functions from sympy expressions: the generated derivatives of the energies.

numpy raises an array to a power with the C library's pow() for every exponent but -1, 0, 1/2,
1 and 2, some 30 times as slow as multiplying (docs/dynamics.md, "Fourth round"). The
densities are full of such powers (h_a^5 / h^5 of eq:fhlambda, (1 + q^2)^(3/2) where the
curvature's sqrt is differentiated), so integer and half-integer powers up to ``MAX_POWER`` are
printed as products (of the base, and of its sqrt for the half-integers), within a few ulp of
pow().
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

MAX_POWER = 8


def _printer() -> Any:
    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.precedence import PRECEDENCE

    class Printer(NumPyPrinter):
        def _print_Pow(self, expr: Any, rational: bool = False) -> str:
            base, e = expr.as_base_exp()
            twice = 2 * e
            # x**-1 stays (numpy takes the reciprocal), x**(+-1/2) is printed as a sqrt
            if e.is_Rational and twice.is_Integer and 2 < abs(twice) <= 2 * MAX_POWER:
                b = self.parenthesize(base, PRECEDENCE["Pow"], strict=True)
                n = int(abs(twice))
                factors = [b] * (n // 2)
                if n % 2:
                    sqrt = self._module_format(self._module + ".sqrt")
                    factors.append(f"{sqrt}({self._print(base)})")
                prod = "*".join(factors)
                return f"({prod})" if e > 0 else f"(1/({prod}))"
            return super()._print_Pow(expr, rational=rational)

    return Printer({"fully_qualified_modules": False, "inline": True,
                    "allow_unknown_functions": True, "user_functions": {}})


def lambdify(args: Sequence[Any], exprs: Any) -> Callable[..., Any]:
    """``sympy.lambdify(args, exprs, "numpy", cse=True)`` with the powers as products."""
    import sympy as sp

    return sp.lambdify(args, exprs, modules="numpy", cse=True, printer=_printer())
