# SPDX-License-Identifier: MIT
"""A meshed pipe bound to the leanest exact element kernels: assembly and linear parts.

Global coordinates: node i holds [x, y, x', y'] at 4i..4i+3 (dimensionless, lengths / L).
The residual of eq. (5) on the full coordinates is
    r(q, qd, qdd, t) = M qdd + C qd + K_u q + f_el(q) + b w_b_dd(t),
with K_u the flow's (follower) stiffness and f_el = dU_el/dq the only nonlinear part.
Supports eliminate coordinates (DofMap); the fixed ones keep their reference values.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from . import _core
from .geometry import Pipe
from .supports import DofMap, Support, build_dofmap


@dataclass(frozen=True)
class Parameters:
    """Dimensionless parameters of eq. (4) and the base excitation w_b = d0 sin(omega t) e."""

    u: float = 0.0
    beta: float = 0.0
    Pi0: float = 1.0e4
    d0: float = 0.0
    omega: float = 0.0
    direction: tuple[float, float] = (1.0, 0.0)

    def vector(self) -> np.ndarray:
        """The kernels' parameter vector (slots AP_P_* of generated/ancfpipe_kernels.h)."""
        ex, ey = self.direction
        return np.array([self.u, self.beta, self.Pi0, self.d0, self.omega, ex, ey], float)


def gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss-Legendre rule on [0, 1] (weights sum to 1)."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1.0) / 2.0, w / 2.0


def variant_name(curved: bool, flow: bool, base: bool) -> str:
    """Name of the generated kernel variant, e.g. ``curved_flow_none``."""
    return "_".join(("curved" if curved else "straight", "flow" if flow else "noflow",
                     "base" if base else "none"))


@dataclass(eq=False)
class Model:
    """Pipe + supports + parameters, with kernels chosen per element.

    Args:
        pipe: meshed reference configuration (dimensionless).
        supports: supports at nodes.
        params: parameters; ``u`` and the excitation may be changed later with ``set``.
        flow: use kernels with flow terms (default: u != 0). Pass True for u-continuation.
        base: use kernels with base excitation (default: d0 != 0).
        gauss_points: quadrature points per element (5 is converged: tests/unit/test_model.py).
    """

    pipe: Pipe
    supports: tuple[Support, ...]
    params: Parameters
    flow: bool | None = None
    base: bool | None = None
    gauss_points: int = 5
    dofmap: DofMap = field(init=False)

    def __post_init__(self) -> None:
        self.flow = bool(self.params.u != 0.0) if self.flow is None else bool(self.flow)
        self.base = bool(self.params.d0 != 0.0) if self.base is None else bool(self.base)
        if self.params.u != 0.0 and not self.flow:
            raise ValueError("u != 0 needs flow kernels (flow=True)")
        self.supports = tuple(self.supports)
        self.dofmap = build_dofmap(self.pipe, self.supports)
        self.variants = [variant_name(bool(c), self.flow, self.base) for c in self.pipe.curved]
        x, w = gauss_rule(self.gauss_points)
        self._asm = _core.Assembly(self.variants, np.ascontiguousarray(self.pipe.element_reference()),
                                   np.ascontiguousarray(self.pipe.element_dofs()),
                                   self.pipe.n_coords, self.params.vector(), x, w)
        self.q0 = self.pipe.reference_coordinates()
        self._mass = self._asm.matrix("jac_qdd")
        self._free = np.array(self.dofmap.free, dtype=np.intp)
        self._mass_chol: np.ndarray | None = None

    # -- parameters -----------------------------------------------------------------------
    def set(self, **changes: float) -> None:
        """Change parameters in place (e.g. ``set(u=7.3)``); kernel variants stay."""
        params = replace(self.params, **changes)
        if params.u != 0.0 and not self.flow:
            raise ValueError("this model was built without flow kernels; build it with flow=True")
        if params.d0 != 0.0 and not self.base:
            raise ValueError("this model was built without excitation kernels; use base=True")
        self.params = params
        self._asm.set_parameters(params.vector())

    @property
    def n_free(self) -> int:
        """Number of free coordinates."""
        return self.dofmap.n_free

    @property
    def free(self) -> np.ndarray:
        """Indices of the free coordinates."""
        return self._free

    def full(self, q_free: np.ndarray) -> np.ndarray:
        """Full coordinates from free ones (fixed ones at their reference values)."""
        return self.dofmap.expand(q_free)

    # -- assembled parts on full coordinates ----------------------------------------------
    def mass(self) -> np.ndarray:
        """M (constant), full coordinates."""
        return self._mass

    def gyroscopic(self) -> np.ndarray:
        """C = u sqrt(beta) [...] (constant), full coordinates."""
        if not self.flow:
            return np.zeros_like(self._mass)
        return self._asm.matrix("jac_qd")

    def flow_stiffness(self) -> np.ndarray:
        """K_u = u^2 [...] (constant), full coordinates."""
        if not self.flow:
            return np.zeros_like(self._mass)
        return self._asm.matrix("flow_stiffness")

    def elastic_force(self, q: np.ndarray) -> np.ndarray:
        """f_el(q) = dU_el/dq, full coordinates."""
        return self._asm.vector("elastic_force", q)

    def elastic_tangent(self, q: np.ndarray) -> np.ndarray:
        """d f_el / dq, full coordinates (symmetric)."""
        return self._asm.matrix("elastic_tangent", q)

    def base_inertia(self) -> np.ndarray:
        """b: load per unit base acceleration along the excitation direction."""
        if not self.base:
            return np.zeros(self.pipe.n_coords)
        return self._asm.vector("base_inertia", self.q0)

    def residual(self, q, qd=None, qdd=None, t: float = 0.0) -> np.ndarray:
        """r of eq. (5) on full coordinates (the generated residual kernel)."""
        return self._asm.vector("residual", q, qd, qdd, t)

    # -- statics and linearisation on free coordinates ------------------------------------
    def static_residual(self, q_free: np.ndarray) -> np.ndarray:
        """K_u q + f_el(q) on the free coordinates (eq. 7)."""
        q = self.full(q_free)
        return (self.flow_stiffness() @ q + self.elastic_force(q))[self._free]

    def static_tangent(self, q_free: np.ndarray) -> np.ndarray:
        """K_u + K_T(q) on the free coordinates (eq. 9)."""
        q = self.full(q_free)
        K = self.flow_stiffness() + self.elastic_tangent(q)
        return K[np.ix_(self._free, self._free)]

    def static_du(self, q_free: np.ndarray) -> np.ndarray:
        """d(static residual)/du at fixed q, from the generated jac_u kernel (free coordinates)."""
        if not self.flow:
            raise ValueError("d/du needs flow kernels")
        q = self.full(q_free)
        return self._asm.vector("jac_u", q)[self._free]

    def linearised(self, q_free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K + K_T) on the free coordinates about a state (eq. 8)."""
        f = np.ix_(self._free, self._free)
        return self._mass[f], self.gyroscopic()[f], self.static_tangent(q_free)

    # -- post-processing ------------------------------------------------------------------
    def tip(self, q_full: np.ndarray) -> np.ndarray:
        """Tip position (X, Y); works on the last axis of stacked states."""
        i = 4 * self.pipe.tip_node
        return np.asarray(q_full)[..., i:i + 2]

    def centreline(self, q_full: np.ndarray, per_element: int = 8) -> np.ndarray:
        """Points (n, 2) on the deformed centre line, Hermite-interpolated per element."""
        xi = np.linspace(0.0, 1.0, per_element, endpoint=False)
        q = np.asarray(q_full).reshape(-1, 4)
        out = []
        for e, l in enumerate(self.pipe.element_length):
            a, b = q[e], q[e + 1]
            N = np.array([1 - 3 * xi**2 + 2 * xi**3, l * (xi - 2 * xi**2 + xi**3),
                          3 * xi**2 - 2 * xi**3, l * (-(xi**2) + xi**3)])
            out.append(N[0][:, None] * a[:2] + N[1][:, None] * a[2:] + N[2][:, None] * b[:2]
                       + N[3][:, None] * b[2:])
        out.append(q[-1, :2][None, :])
        return np.vstack(out)

    # -- stepping -------------------------------------------------------------------------
    def first_order(self) -> _core.FirstOrder:
        """The compiled right-hand side y' = f(t, y), y = [q_free, qd_free] (eq. 5)."""
        from scipy.linalg import cholesky_banded

        f = self._free
        M = self._mass[np.ix_(f, f)]
        C = self.gyroscopic()
        K = self.flow_stiffness()
        kb = band_width(self.pipe, f)
        if self._mass_chol is None:  # M is constant: factorised once per model
            self._mass_chol = np.ascontiguousarray(cholesky_banded(to_band(M, kb, upper=True)))
        fixed = self.dofmap.fixed
        load = K[np.ix_(f, fixed)] @ self.dofmap.fixed_values if fixed.size else np.zeros(f.size)
        base = self.base_inertia()[f]
        return _core.FirstOrder(self._asm, np.array(f, dtype=np.intp),
                                np.array(self.full(self.q0[f]), dtype=float),
                                self._mass_chol,
                                to_band(C[np.ix_(f, f)], kb), to_band(K[np.ix_(f, f)], kb),
                                np.array(load, dtype=float), np.array(base, dtype=float),
                                bool(self.flow), bool(self.base), to_band(M, kb))


def band_width(pipe: Pipe, free: np.ndarray) -> int:
    """Half-bandwidth of element coupling in the free numbering."""
    pos = -np.ones(pipe.n_coords, dtype=int)
    pos[free] = np.arange(free.size)
    kb = 0
    for dofs in pipe.element_dofs():
        p = pos[dofs]
        p = p[p >= 0]
        if p.size:
            kb = max(kb, int(p.max() - p.min()))
    return kb


def to_band(A: np.ndarray, kb: int, upper: bool = False) -> np.ndarray:
    """Band storage ab[kb + i - j, j] = A[i, j]; upper=True keeps rows 0..kb (i <= j)."""
    n = A.shape[0]
    rows = kb + 1 if upper else 2 * kb + 1
    ab = np.zeros((rows, n))
    for d in range(-kb, kb + 1):  # d = i - j
        if upper and d > 0:
            continue
        j = np.arange(max(0, -d), min(n, n - d))
        ab[kb + d, j] = A[j + d, j]
    return np.ascontiguousarray(ab)
