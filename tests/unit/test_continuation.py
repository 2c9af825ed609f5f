# SPDX-License-Identifier: MIT
"""The flutter limit cycle of the paper's 12-element L-pipe continued from its Hopf point."""

from __future__ import annotations

import math

import pytest
from ancfpipe import eigen
from ancfpipe.continuation import hopf_fit, limit_cycle_branch
from ancfpipe.geometry import paper_l_pipe
from ancfpipe.model import Model, Parameters
from ancfpipe.supports import Support


@pytest.mark.slow
def test_branch_starts_at_the_hopf_point_and_grows_like_sqrt():
    """Two small cycles (amplitudes 0.2, 0.4 along the critical eigenvector): fitted
    to u = u0 + a A^2, T = T0 + b A^2 (A the tip-X amplitude), u0 is the eigen analysis'
    u_cr and T0 = 2 pi / omega_cr, both within 1e-3 (measured within 1e-6); A^2 / (u - u_cr)
    is the same at both points within 5 % (sqrt growth); the cycles lie above u_cr and
    are stable: a supercritical Hopf bifurcation. u_cr to 1e-6 (bisection) so that
    u - u_cr (about 1e-4 here) is resolved."""
    m = Model(paper_l_pipe(4), (Support(0, "clamped"),), Parameters(beta=0.5, Pi0=1e4),
              flow=True)
    st = eigen.stability(m, u_max=8.0, tol=1e-6)
    branch = limit_cycle_branch(m, st.u_cr, st.omega_cr, eps=(0.2, 0.4), max_points=2)
    assert len(branch.points) == 2
    assert branch.stop_reason.startswith("max_points = 2 reached at u = 7.29")
    fit = hopf_fit(branch, 2)
    assert abs(fit["u0"] - st.u_cr) < 1e-3
    assert abs(fit["T0"] - 2 * math.pi / st.omega_cr) < 1e-3
    r = fit["A2_over_du"]
    assert max(r) - min(r) < 0.05 * min(r) and min(r) > 0
    assert fit["criticality"] == "supercritical"
    for p in branch.points:
        assert p.floquet["trivial_error"] < 1e-6
