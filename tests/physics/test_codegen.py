"""The generated numpy functions: powers printed as products, equal to pow() to a few ulp."""

import inspect

import numpy as np
import sympy as sp

from softwet.physics.codegen import MAX_POWER, lambdify


def test_powers_are_products_and_agree_with_pow():
    x, y = sp.symbols("x y", positive=True)
    exps = [sp.Integer(n) for n in range(-MAX_POWER, MAX_POWER + 1) if n not in (0, 1)]
    exps += [sp.Rational(n, 2) for n in range(-2 * MAX_POWER + 1, 2 * MAX_POWER, 2)]
    exprs = [(x + y) ** e for e in exps]
    f = lambdify((x, y), exprs)
    assert "**" not in inspect.getsource(f).replace("**(-1.0)", "")  # 1 / x: numpy's fast path
    rng = np.random.default_rng(1)
    a, b = rng.uniform(0.1, 3, 1000), rng.uniform(0.1, 3, 1000)
    ref = sp.lambdify((x, y), exprs, "numpy")(a, b)
    for e, got, want in zip(exps, f(a, b), ref, strict=True):
        assert np.max(np.abs(got / want - 1)) < 2 * MAX_POWER * np.finfo(float).eps, e


def test_other_powers_are_left_to_numpy():
    x = sp.Symbol("x", positive=True)
    f = lambdify((x,), [x ** sp.Rational(1, 3), x ** (MAX_POWER + 1)])
    src = inspect.getsource(f)
    assert "x**(1/3)" in src and f"x**{MAX_POWER + 1}" in src
    np.testing.assert_allclose(f(np.array([8.0]))[0], 2.0, rtol=1e-15)
