# SPDX-License-Identifier: MIT
"""The statics' parity in u: a property the derivation decides and generates, not a runtime
assumption.

``derive/lagrange.py::static_even_in_u`` checks symbolically that the static residual
f_pot(q) + f_nc(q, 0) of each variant is even in u (r(q, u) - r(q, -u) == 0 at rest); the
flag is emitted into the generated variant table (``ap_variant.static_even_u``) and read by
``Model.static_even_in_u``. ``statics.path`` continues in |u| only where it is set, and
otherwise from 0 up through the targets >= 0 and down through the negative ones.
"""

from __future__ import annotations

import numpy as np
import pytest
from ancfpipe import _core, statics
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support


def l_pipe(per_segment: int = 2) -> Model:
    return Model(paper_l_pipe(per_segment), (Support(0, "clamped"),),
                 Parameters(beta=0.5, Pi0=1e4), flow=True)


def test_the_generated_flag_holds_for_the_compiled_kernels():
    """Every compiled variant says its static residual is even in u, and the compiled static
    residual is: r(q, u) = r(q, -u) at a deformed state, to roundoff."""
    assert all(_core.static_even_in_u(v) for v in _core.variant_names())
    m = l_pipe()
    assert m.static_even_in_u
    rng = np.random.default_rng(5)
    q = m.q0[m.free] + 1e-2 * rng.standard_normal(m.n_free)
    plus = m.at(u=5.0).static_residual(q)
    minus = m.at(u=-5.0).static_residual(q)
    assert np.abs(plus - minus).max() <= 1e-13 * np.abs(plus).max()


def test_path_solves_at_the_signed_u_where_the_flag_is_not_set(monkeypatch):
    """Without the flag the negative velocities are continued downwards from 0 and solved at
    the signed u: on the paper's (even) model they land on the mirrored equilibria, solved
    independently (to the Newton tolerance), and the model is not changed."""
    m = l_pipe()
    us = [3.0, -3.0, 0.0, -6.0, 6.0]
    mirrored = statics.path(m, us)
    assert m.params.u == 0.0
    monkeypatch.setattr(Model, "static_even_in_u", property(lambda self: False))
    signed = statics.path(m, us)
    assert m.params.u == 0.0
    np.testing.assert_array_equal(signed.u, us)
    assert np.all(signed.relative <= 1e-10)
    np.testing.assert_allclose(signed.q, mirrored.q, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(signed.q[[0, 4]], mirrored.q[[0, 4]])  # u >= 0: same path
    for u, q in zip(us, signed.q):  # each row is an equilibrium at its own signed u
        at_u = m.at(u=u)
        r = at_u.static_residual(q[m.free])
        assert np.abs(r).max() <= 1e-10 * statics.tangent_and_scale(at_u, q[m.free])[1]
    assert signed.steps > mirrored.steps  # the negative branch was continued on its own


def test_continuation_goes_down_when_every_target_is_below_the_start():
    m = l_pipe()
    down = statics.continuation(m, [-2.0, -1.0])
    np.testing.assert_array_equal(down.u, [-1.0, -2.0])  # in the order reached from 0
    assert m.params.u == 0.0  # not changed
    up = statics.continuation(m, [1.0, 2.0])
    np.testing.assert_allclose(down.q, up.q, rtol=0, atol=1e-9)
    with pytest.raises(ValueError, match="targets must be >= u_start"):
        statics.continuation(m, [-1.0, 1.0])


@pytest.mark.derive
def test_the_derivation_detects_a_term_odd_in_u():
    """The symbolic check is not vacuous: the flow's non-conservative force is odd in u where
    it multiplies q_dot (Coriolis, u sqrt(beta)) and even at rest; a term linear in u is
    found odd; the compiled flag is the derivation's (one variant: every variant's is kept
    current by make check-generated)."""
    sp = pytest.importorskip("sympy")
    from ancfpipe.derive import kinematics as kin
    from ancfpipe.derive import lagrange

    u = lagrange.u
    x = sp.Symbol("x", real=True)
    assert lagrange.even_in(u**2 * x + 3, u) and lagrange.even_in(x, u)
    assert not lagrange.even_in(u * x, u) and not lagrange.even_in(u**2 + u * sp.sqrt(x), u)
    variant = lagrange.Variant(curved=True, flow=True, base=False)
    (nc,) = [k for k in lagrange.kernels(variant) if k.name == "nonconservative_force"]
    moving = [e for e in nc.interior if not lagrange.even_in(e, u)]
    assert moving and all(e.free_symbols & set(kin.rpd) | e.free_symbols & set(kin.v)
                          for e in moving)
    assert all(lagrange.even_in(e.xreplace(lagrange.STATE_AT_REST), u) for e in nc.interior)
    assert lagrange.static_even_in_u(variant) and _core.static_even_in_u(variant.name)
