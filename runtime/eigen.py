# SPDX-License-Identifier: MIT
"""Linear stability about an equilibrium, eqs. (8-9): complex frequencies, modes, u_cr.

Complex frequency w = -i lambda for solutions exp(lambda t): Re w is the frequency and Im w the
damping; Im w < 0 is growth. Flutter: a mode with Re w > 0 crosses Im w = 0; divergence: a
purely imaginary w (a real lambda) crosses 0.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import checks
from . import defaults as D
from ._core import arnoldi_extend
from .errors import ComputationError, param
from .model import Model
from .statics import continuation

GROWTH_TOL = 1e-7  # growth rates (Re lambda) below this count as neutral (roundoff)


@dataclass(frozen=True)
class Spectrum:
    """Eigen-solution of M x'' + C x' + K x = 0 about one state (eq. 8).

    Attributes:
        w: complex frequencies, one per oscillatory mode (Re w > 0) and one per real
           eigenvalue (Re w = 0, overdamped or divergent), sorted by Re w then Im w.
        modes: (n_coords, len(w)) complex mode shapes in full coordinates (fixed ones 0),
           each normalised to unit largest displacement; None unless asked for.
        lam: all eigenvalues lambda of the first-order system (``spectrum(count=)``: the
           lowest ones only).
    """

    w: np.ndarray
    modes: np.ndarray | None
    lam: np.ndarray

    @property
    def growth(self) -> float:
        """Largest Re lambda (> 0: unstable)."""
        return float(self.lam.real.max())


def spectrum(model: Model, q_free: np.ndarray, with_modes: bool = False,
             u: float | None = None, count: int | None = None) -> Spectrum:
    """Eigenvalues of the state matrix [[0, I], [-M^-1 K, -M^-1 C]] (eqs. 8-9) about
    ``q_free``, at flow velocity ``u`` (default: the model's u; the model is not changed).

    ``count``: only the lowest modes are needed; ``lam`` then holds (at least) the 2 count
    eigenvalues of smallest |lambda| (``lowest``: shift-invert Arnoldi, residual-checked,
    the dense solve when it does not converge), ``w`` the modes among them. Default (None)
    and ``with_modes``: every eigenvalue, dense.
    """
    q_free = checks.finite_array("q_free", q_free, model.n_free)
    M, C, K = model.at(u=u).linearised(q_free)
    if count is not None and not with_modes:
        lam = lowest(M, C, K, 2 * count)
        if lam is not None:
            return _spectrum_of(lam)
    import scipy.linalg as sla  # here, not at import (the command line's start)

    n = M.shape[0]
    try:
        cho = sla.cho_factor(M)
    except sla.LinAlgError as err:
        raise ComputationError(
            f"the mass matrix is not positive definite ({err}): {param('gauss_points')} = "
            f"{model.gauss_points} under-integrates it; use {param('gauss_points')} = 5 (the "
            "default)") from None
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -sla.cho_solve(cho, K)
    A[n:, n:] = -sla.cho_solve(cho, C)
    if with_modes:
        lam, V = sla.eig(A, check_finite=False)
    else:
        lam, V = sla.eigvals(A, check_finite=False), None
    w, idx = _modes_of(lam)
    modes = None
    if with_modes:
        X = np.zeros((model.pipe.n_coords, idx.size), dtype=complex)
        X[model.free] = V[:n, idx]
        big = np.abs(X).argmax(axis=0)
        X /= X[big, np.arange(idx.size)]
        modes = X
    return Spectrum(w[idx], modes, lam)


def _modes_of(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(w = -i lambda, indices of the modes in lam sorted by Re w then Im w): one per
    oscillatory pair (Re w > 0) and one per real lambda."""
    w = -1j * lam
    scale = max(1.0, float(np.abs(lam).max()))
    keep = (w.real > 1e-9 * scale) | (np.abs(lam.imag) <= 1e-9 * scale)
    idx = np.flatnonzero(keep)
    return w, idx[np.lexsort((w[idx].imag, np.round(w[idx].real, 12)))]


def _spectrum_of(lam: np.ndarray) -> Spectrum:
    w, idx = _modes_of(lam)
    return Spectrum(w[idx], None, lam)


#: Arnoldi: a Ritz value theta counts as converged when its residual estimate is below this,
#: relative to |theta|. The wanted eigenvalues then agree with the dense solve's to about
#: 1e-11 relative (12-element L-pipe, u = 0..12; 1e-12 left 1.3e-10 on the outermost one).
RITZ_TOL = 1e-14
#: Krylov vectors beyond the wanted eigenvalues (and GUARD) at the first check (then 8 more
#: per check): 30 converge the 12-element L-pipe's lowest 14 at the first check.
KRYLOV_EXTRA = 30
#: Eigenvalues computed beyond the k asked for (the outermost Ritz values converge last).
GUARD = 2


def lowest(M: np.ndarray, C: np.ndarray, K: np.ndarray, k: int) -> np.ndarray | None:
    """The k eigenvalues lambda of M x'' + C x' + K x = 0 of smallest |lambda| (eq. 8), with
    the conjugate of the last if it is complex, sorted by |lambda|; None when this path cannot
    give them (the caller then solves densely): K singular, or a problem too small to gain.

    Shift-invert at 0: Arnoldi (arnoldi_extend, CGS2) on
    B = A^-1 = [[-K^-1 C, -K^-1 M], [I, 0]], whose largest eigenvalues 1/lambda are the
    wanted ones; the Krylov space grows until the residual estimate
    |h_{m+1,m} y_m| / |theta| of each of the k + GUARD largest Ritz values theta is below
    RITZ_TOL (the full space 2n, where Arnoldi is exact, at the most). The lowest modes of a
    pipe are well separated from its stiff axial ones, so about k + 30 vectors suffice
    (12-element L-pipe: 44 of 96 for k = 12). Missing an eigenvalue would need a start vector
    without a component along it (a fixed start, not aligned with any mode in practice) or a
    semisimple multiple eigenvalue (a Krylov space holds one eigenvector of it): the tests
    compare with the dense solve across u.
    """
    n = M.shape[0]
    N = 2 * n
    m = min(N, k + GUARD + KRYLOV_EXTRA)
    if m >= N or k < 1:
        return None
    try:
        X = np.linalg.solve(K, np.hstack([C, M]))
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(X)):
        return None
    X = np.ascontiguousarray(-X)
    V = np.zeros((N + 1, N))  # rows: the Krylov vectors
    H = np.zeros((N + 1, N))
    v = np.sin(np.arange(1, N + 1) * 0.7548776662466927) + 0.5  # fixed start, no RNG state
    V[0] = v / np.linalg.norm(v)
    j = 0
    while True:
        j = arnoldi_extend(X, V, H, j, m)
        exact = j < m  # an invariant subspace
        m = j
        theta, Y = np.linalg.eig(H[:m, :m])
        order = np.argsort(-np.abs(theta))
        check = order[:k + GUARD]
        res = np.abs(H[m, m - 1] * Y[m - 1, check]) / np.abs(theta[check])
        if exact or m >= N or np.all(res <= RITZ_TOL):
            break
        m = min(N, m + 8)
    want = order[:k]
    if want.size < k or np.any(theta[want] == 0):
        return None
    last = theta[want[-1]]
    if last.imag != 0.0 and k < order.size and not np.any(theta[want] == last.conjugate()):
        want = order[:k + 1]
    return 1.0 / theta[want]


def track(ws: list[np.ndarray], count: int) -> np.ndarray:
    """Follow the lowest ``count`` branches from the first spectrum by nearest matching.

    Returns (len(ws), count) complex; branch k is 'mode k + 1' (numbered at the first u, by
    Re w). Overdamped pairs split into two imaginary w; the branch follows the nearer one.
    """
    from scipy.optimize import linear_sum_assignment  # 0.4 s to import: only for scans

    out = np.full((len(ws), count), np.nan + 0j)
    prev = ws[0][:count]
    out[0, :prev.size] = prev
    for i in range(1, len(ws)):
        cand = ws[i]
        cost = np.abs(prev[:, None] - cand[None, :])
        rows, cols = linear_sum_assignment(cost)
        cur = prev.copy()
        cur[rows] = cand[cols]
        out[i, :cur.size] = cur
        prev = cur
    return out


@dataclass(frozen=True)
class Stability:
    """Result of a stability scan in u.

    Attributes:
        u_cr: critical flow velocity (None if stable up to u_max), to within ``tol``.
        mode: number of the branch that loses stability (1-based, branches from u_min).
        kind: "flutter" or "divergence" (None if stable).
        omega_cr: Re w of the critical mode at u_cr (0 for divergence).
        u: scanned velocities; w: (n_u, count) tracked branches; q: equilibria (n_u, n).
        newton_residual, newton_relative: largest max |r| (absolute, dimensionless force) and
            largest max |r| / s (statics module docstring) over every equilibrium used.
    """

    u_cr: float | None
    mode: int | None
    kind: str | None
    omega_cr: float | None
    u: np.ndarray
    w: np.ndarray
    q: np.ndarray
    newton_residual: float = float("nan")
    newton_relative: float = float("nan")


def _margin(spec: Spectrum) -> float:
    """Largest Re lambda - GROWTH_TOL max(1, |lambda|): > 0 exactly when ``_unstable``."""
    lam = spec.lam
    return float(np.max(lam.real - GROWTH_TOL * np.maximum(1.0, np.abs(lam))))


def _unstable(spec: Spectrum) -> bool:
    lam = spec.lam
    return bool(np.any(lam.real > GROWTH_TOL * np.maximum(1.0, np.abs(lam))))


def stability(model: Model, u_max: float, u_min: float = D.STABILITY_U_MIN,
              u_step: float = D.U_STEP,
              tol: float = D.STABILITY_TOL, count: int = 6, newton_tol: float = D.NEWTON_TOL,
              progress: Callable[[str], None] | None = None) -> Stability:
    """Scan u from u_min to u_max about the equilibria; refine the first loss of stability.

    The first grid interval where an eigenvalue crosses into Re lambda > 0 is narrowed (each
    point a Newton solve from the lower bracket's equilibrium) until it is shorter than tol:
    a secant step on the growth rate straddled by two points 0.9 tol apart (4-6 solves
    from a 0.25 bracket instead of bisection's 12), bisection when that does not halve it.

    The scan and the bisection solve for the lowest ``count`` modes only
    (``spectrum(count=)``, the shift-invert Arnoldi); every eigenvalue (dense) is checked
    where it decides: at the last stable point (the lower bracket, or u_max when stable
    throughout). Should a higher mode be unstable there (never seen on a pipe: the lowest
    modes flutter or diverge first), the scan is redone with every eigenvalue at every point.
    """
    u_min = checks.option("analysis.stability", "u_min", u_min)
    u_max = checks.number("u_max", u_max, gt=u_min, fix=f"give u_max > u_min = {u_min:g}")
    u_step = checks.option("analysis.stability", "u_step", u_step)
    tol = checks.option("analysis.stability", "tol", tol)
    count = checks.integer("count", count, ge=1)
    grid = np.arange(u_min, u_max, u_step)
    grid = np.r_[grid, u_max] if not grid.size or grid[-1] < u_max else grid  # increasing
    path = continuation(model, grid, u_step=u_step, tol=newton_tol, u_start=0.0)
    residual, relative = [path.residual.max()], [path.relative.max()]
    watch = count
    for dense in (False, True):
        specs = []
        for u, q in zip(grid, path.q):
            specs.append(spectrum(model, q[model.free], u=float(u),
                                  count=None if dense else watch))
            if progress is not None:
                progress(f"stability: u = {u:.3f}")
        first = next((i for i, s in enumerate(specs) if _unstable(s)), None)
        if dense or first == 0:
            break
        last = len(grid) - 1 if first is None else first - 1
        if not _unstable(spectrum(model, path.q[last][model.free], u=float(grid[last]))):
            break
    branches = track([s.w for s in specs], count)
    if first is None or first == 0:
        return Stability(None if first is None else float(grid[0]), None, None, None,
                         grid, branches, path.q, float(residual[0]), float(relative[0]))
    lo, hi = float(grid[first - 1]), float(grid[first])
    q_lo = path.q[first - 1][model.free]
    spec_lo, spec_hi = specs[first - 1], specs[first]

    def at(u: float) -> tuple[Spectrum, np.ndarray]:
        point = continuation(model, [u], u_step=u_step, tol=newton_tol, u_start=lo,
                             q_start=q_lo, start_converged=True)
        residual.append(point.residual.max())
        relative.append(point.relative.max())
        q_u = point.q[0][model.free]
        return spectrum(model, q_u, u=u, count=None if dense else watch), q_u

    secant = True
    while hi - lo > tol:
        # the crossing of the growth rate, by a secant through the bracket (the rate is
        # smooth there), straddled by two points 0.9 tol apart; a bisection after a
        # secant step that did not halve the bracket
        width = hi - lo
        if secant:
            g_lo, g_hi = _margin(spec_lo), _margin(spec_hi)
            u_s = lo + width * g_lo / (g_lo - g_hi) if g_hi > g_lo else 0.5 * (lo + hi)
            pts = [min(max(u_s - 0.45 * tol, lo + 0.05 * tol), hi - 0.95 * tol)]
            pts.append(pts[0] + 0.9 * tol)
        else:
            pts = [0.5 * (lo + hi)]
        for u in pts:
            s_u, q_u = at(u)
            if _unstable(s_u):
                hi, spec_hi = u, s_u
                break
            lo, q_lo, spec_lo = u, q_u, s_u
        secant = hi - lo <= 0.5 * width
    crit = spec_hi.w[np.argmin(spec_hi.w.imag)]
    scale = max(1.0, abs(crit))
    kind = "flutter" if crit.real > 1e-6 * scale else "divergence"
    ref = branches[first]
    mode = int(np.nanargmin(np.abs(ref - crit))) + 1 if np.isfinite(ref).any() else None
    return Stability(0.5 * (lo + hi), mode, kind, float(crit.real) if kind == "flutter" else 0.0,
                     grid, branches, path.q, float(max(residual)), float(max(relative)))
