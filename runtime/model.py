# SPDX-License-Identifier: MIT
"""A meshed pipe bound to the leanest exact element kernels: eq. (5) composed by role.

Global coordinates: node i holds [x, y, x', y'] at 4i..4i+3 (dimensionless, lengths / L).
The residual of eq. (5) on the full coordinates is
    r(q, qd, qdd, t) = M qdd + f_pot(q) + f_nc(q, qd) + sum_j b_j g_j(t),
in the roles of the generated contract, composed by ``Assembly``: in the paper's model
f_pot = dU_el/dq (the only nonlinear part), f_nc = K_u q + C qd (the flow) and the one time
load b w_b_dd(t) (the base motion). Supports eliminate coordinates (DofMap); the fixed ones keep
their reference values.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass, field, fields

import numpy as np

from . import checks
from . import defaults as D
from ._core import (
    Assembly,
    FirstOrder,
    band_cholesky,
    find_variant,
    parameters,
    shape_values,
    static_even_in_u,
)
from .errors import ComputationError, InputError, param
from .geometry import Pipe
from .points import PointTerm, rows
from .supports import DofMap, Support, build_dofmap

_PARAMETERS = parameters()  # the generated table: [(name, default, meaning)] by slot
_DEFAULT = {name: default for name, default, _ in _PARAMETERS}
#: Generated parameters that Parameters has no field for: those of terms added in derive/
#: (docs/extending.md), name -> (default, meaning). Scenes accept them in [parameters].
TERM_PARAMETERS = {name: (default, meaning) for name, default, meaning in _PARAMETERS
                   if name not in ("u", "beta", "Pi0", "d0", "omega", "ex", "ey")}


@dataclass(frozen=True)
class Parameters:
    """Dimensionless parameters of eq. (4) and the base excitation w_b = d0 sin(omega t) e.

    Bound to the kernels by the generated names (``parameters()``): each field by its
    own name, ``direction`` as (ex, ey), and ``extra`` holds any further generated parameter
    as ((name, value), ...), e.g. a term added in derive/ (docs/extending.md). Defaults are
    the generated ones.
    """

    u: float = _DEFAULT["u"]
    beta: float = _DEFAULT["beta"]
    Pi0: float = _DEFAULT["Pi0"]
    d0: float = _DEFAULT["d0"]
    omega: float = _DEFAULT["omega"]
    direction: tuple[float, float] = (_DEFAULT["ex"], _DEFAULT["ey"])
    extra: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        # the scene parser's checks (it builds this class), and the library's
        check = checks.number
        object.__setattr__(self, "u", check("u", self.u))
        object.__setattr__(self, "beta", check(
            "beta", self.beta, ge=0.0, lt=1.0,
            fix="beta = M/(M+m) is the fluid mass fraction, in [0, 1)"))
        object.__setattr__(self, "Pi0", check("Pi0", self.Pi0, gt=0.0))
        object.__setattr__(self, "d0", check("d0", self.d0))
        object.__setattr__(self, "omega", check("omega", self.omega, ge=0.0))
        ex, ey = (check(f"direction[{i}]", c) for i, c in enumerate(self.direction))
        if math.hypot(ex, ey) == 0.0:
            raise InputError("direction", "is the zero vector", "give a unit vector (ex, ey)")
        object.__setattr__(self, "direction", (ex, ey))
        object.__setattr__(self, "extra", tuple((str(k), check(str(k), v))
                                                for k, v in self.extra))

    def values(self) -> dict[str, float]:
        """Every given value by its generated name."""
        out = {f.name: float(getattr(self, f.name)) for f in fields(self)
               if f.name not in ("direction", "extra")}
        out["ex"], out["ey"] = (float(c) for c in self.direction)
        for name, value in self.extra:
            if name in out:
                raise InputError(f"parameters.{name}", "is given twice (a field and in extra)",
                                 "give it once")
            out[name] = float(value)
        return out

    def vector(self) -> np.ndarray:
        """The kernels' parameter vector: the values bound to the generated slots by name,
        the generated default where none is given."""
        given = self.values()
        unknown = sorted(set(given) - set(_DEFAULT))
        if unknown:
            raise InputError(f"parameters.{unknown[0]}", "is not a parameter of the compiled "
                             "kernels", f"use one of {', '.join(_DEFAULT)}, or add it in derive/ "
                             "and regenerate (docs/extending.md)")
        return np.array([given.get(name, default) for name, default, _ in _PARAMETERS])

    def replace(self, **changes: float) -> Parameters:
        """A copy with fields or further generated parameters changed, e.g. replace(u=7.3)."""
        own = {f.name for f in fields(self)} - {"extra"}
        extra = dict(self.extra) | {k: float(v) for k, v in changes.items() if k not in own}
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if k in own},
                                   extra=tuple(sorted(extra.items())))


def gauss_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss-Legendre rule on [0, 1] (weights sum to 1)."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1.0) / 2.0, w / 2.0


@dataclass(eq=False)
class Model:
    """Pipe + supports + parameters, with kernels chosen per element.

    Args:
        pipe: meshed reference configuration (dimensionless).
        supports: supports at nodes.
        params: parameters; ``at`` gives the model at other ones (this one never changes).
        flow: use kernels with flow terms: True always (also at u = 0), None (default)
            where u != 0.
        base: use kernels with base excitation: True always, None (default) where d0 != 0.
        gauss_points: quadrature points per element (defaults.GAUSS_POINTS).
        points: springs and lumped masses at nodes (runtime/points.py), assembled after the
            elements; none (the default) leaves the assembly exactly the elements'.
    """

    pipe: Pipe
    supports: tuple[Support, ...]
    params: Parameters
    flow: bool | None = None
    base: bool | None = None
    gauss_points: int = D.GAUSS_POINTS
    points: tuple[PointTerm, ...] = ()
    dofmap: DofMap = field(init=False)

    def __post_init__(self) -> None:
        self._wanted = (self.flow, self.base)  # as asked: True keeps the kernels in ``at``
        self.flow = bool(self.params.u != 0.0) if self.flow is None else bool(self.flow)
        self.base = bool(self.params.d0 != 0.0) if self.base is None else bool(self.base)
        if self.params.u != 0.0 and not self.flow:
            raise ValueError("u != 0 needs flow kernels (flow=True)")
        self.supports = tuple(self.supports)
        self.points = tuple(self.points)
        self.dofmap = build_dofmap(self.pipe, self.supports)
        self._assemble()
        self.q0 = self.pipe.reference_coordinates()
        self._mass = self._asm.part("mass", "qdd")
        self._free = np.array(self.dofmap.free, dtype=np.intp)
        self._mass_chol: np.ndarray | None = None

    def _assemble(self) -> None:
        """The composer for the current kernel choice (flow, base) and parameters."""
        self.variants = [find_variant(bool(c), self.flow, self.base)
                         for c in self.pipe.curved]
        x, w = gauss_rule(self.gauss_points)
        variants, refs, dofs = (self.variants, self.pipe.element_reference(),
                                self.pipe.element_dofs())
        if self.points:  # point terms: one more "element" each, on its node's coordinates
            pv, pr, pd = rows(self.pipe, self.points, self.base)
            variants, refs, dofs = variants + pv, np.vstack([refs, pr]), np.vstack([dofs, pd])
        self._asm = Assembly(variants, np.ascontiguousarray(refs), np.ascontiguousarray(dofs),
                             self.pipe.n_coords, self.params.vector(), x, w)

    # -- parameters -----------------------------------------------------------------------
    def at(self, **changes: float | None) -> Model:
        """This model with parameters changed (``at(u=7.3)``; None values are ignored): a new
        Model, this one unchanged. It shares the mesh, the supports and (while M is the same)
        the factorised mass; its kernels share the compiled tables where the variant is the
        same (``Assembly.with_parameters``). The variant is chosen from the new parameters:
        flow kernels for u != 0 (always, if this model was built with flow=True), excitation
        kernels for d0 != 0 (always, if built with base=True).
        """
        changes = {k: v for k, v in changes.items() if v is not None}
        if not changes:
            return self
        params = self.params.replace(**changes)
        new = copy.copy(self)
        new.params = params
        new.flow = self._wanted[0] is True or params.u != 0.0
        new.base = self._wanted[1] is True or params.d0 != 0.0
        if (new.flow, new.base) == (self.flow, self.base):
            new._asm = self._asm.with_parameters(params.vector())
        else:
            new._assemble()
        new._mass = new._asm.part("mass", "qdd")
        if not np.array_equal(new._mass, self._mass):  # a parameter of the mass changed
            new._mass_chol = None
        return new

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

    # -- assembled parts on full coordinates, by role of eq. (5) ---------------------------
    def mass(self) -> np.ndarray:
        """M (constant), full coordinates."""
        return self._mass

    def nonconservative_damping(self, q: np.ndarray | None = None) -> np.ndarray:
        """d f_nc/d qd at q (default the reference), full coordinates: the flow's gyroscopic
        matrix C in the paper's model (constant), and any dissipation's damping."""
        return self._asm.part("nonconservative", "qd", self.q0 if q is None else q)

    def nonconservative_stiffness(self, q: np.ndarray | None = None) -> np.ndarray:
        """d f_nc/dq at q (default the reference), full coordinates: the flow's (follower)
        stiffness K_u in the paper's model (constant)."""
        return self._asm.part("nonconservative", "q", self.q0 if q is None else q)

    def potential_force(self, q: np.ndarray) -> np.ndarray:
        """f_pot(q): every conservative force (dU_el/dq in the paper's model), full coordinates."""
        return self._asm.part("potential", "none", q)

    def potential_tangent(self, q: np.ndarray) -> np.ndarray:
        """d f_pot / dq, full coordinates (symmetric)."""
        return self._asm.part("potential", "q", q)

    def time_load(self) -> np.ndarray:
        """b: the time loads per unit of their time law, summed (one, the base motion's load
        per unit base acceleration along e, in the paper's model); zeros without one."""
        return sum(self._asm.time_load_vectors().values(), np.zeros(self.pipe.n_coords))

    def residual(self, q, qd=None, qdd=None, t: float = 0.0) -> np.ndarray:
        """r of eq. (5) on full coordinates (the generated residual kernel)."""
        return self._asm.part("residual", "none", q, qd, qdd, t)

    # -- statics and linearisation on free coordinates ------------------------------------
    def static_residual(self, q_free: np.ndarray) -> np.ndarray:
        """f_pot(q) + f_nc(q, 0) on the free coordinates (eq. 7)."""
        return self._asm.force(self.full(q_free))[self._free]

    def static_jacobian(self, q: np.ndarray) -> np.ndarray:
        """d(f_pot + f_nc(q, 0))/dq at full coordinates q, all rows and columns: the static
        tangent (K_u + K_T(q) in the paper's model, eq. 9) before the supports."""
        return self._asm.force_jacobian(q, wrt="q")

    def static_tangent(self, q_free: np.ndarray) -> np.ndarray:
        """d(static residual)/dq = K_u + K_T(q) on the free coordinates (eq. 9)."""
        K = self.static_jacobian(self.full(q_free))
        return K[np.ix_(self._free, self._free)]

    @property
    def static_even_in_u(self) -> bool:
        """The static residual is even in u for the kernels a u != 0 runs on (the generated
        variant flag, derived in derive/lagrange.py): the equilibria at -u are those at u."""
        return all(static_even_in_u(find_variant(c, True, self.base))
                   for c in {bool(c) for c in self.pipe.curved})

    def static_du(self, q_free: np.ndarray) -> np.ndarray:
        """d(static residual)/du at fixed q, from the generated jac_u kernel (free coordinates)."""
        if not self.flow:
            raise ValueError("d/du needs flow kernels")
        return self._asm.part("residual", "u", self.full(q_free))[self._free]

    def linearised(self, q_free: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K + K_T) on the free coordinates about a state at rest (eq. 8)."""
        f = np.ix_(self._free, self._free)
        C = self._asm.force_jacobian(self.full(q_free), wrt="qd")
        return self._mass[f], C[f], self.static_tangent(q_free)

    # -- post-processing ------------------------------------------------------------------
    def tip(self, q_full: np.ndarray) -> np.ndarray:
        """Tip position (X, Y); works on the last axis of stacked states."""
        i = 4 * self.pipe.tip_node
        return np.asarray(q_full)[..., i:i + 2]

    def centreline(self, q_full: np.ndarray, per_element: int = 8) -> np.ndarray:
        """Points (n, 2) on the deformed centre line, Hermite-interpolated per element."""
        xi = np.linspace(0.0, 1.0, per_element, endpoint=False)
        q = np.asarray(q_full).reshape(-1, 4)
        out = [shape_values(xi, float(l)) @ np.r_[q[e], q[e + 1]].reshape(4, 2)
               for e, l in enumerate(self.pipe.element_length)]
        out.append(q[-1, :2][None, :])
        return np.vstack(out)

    # -- stepping -------------------------------------------------------------------------
    def first_order(self) -> FirstOrder:
        """The compiled right-hand side y' = f(t, y), y = [q_free, qd_free] (eq. 5)."""
        f = self._free
        M = self._mass[np.ix_(f, f)]
        kb = band_width(self.pipe, f)
        if self._mass_chol is None:  # M is constant: factorised once per model
            self._mass_chol = _band_cholesky(to_band(M, kb, upper=True), self.gauss_points)
        bands = ()
        if self._asm.has_nc and self._asm.nc_linear:  # f_nc = K q + C qd: from band storage
            K, C = self.nonconservative_stiffness(), self.nonconservative_damping()
            fixed = self.dofmap.fixed
            load = (K[np.ix_(f, fixed)] @ self.dofmap.fixed_values if fixed.size
                    else np.zeros(f.size))
            bands = (to_band(C[np.ix_(f, f)], kb), to_band(K[np.ix_(f, f)], kb),
                     np.array(load, dtype=float))
        return FirstOrder(self._asm, np.array(f, dtype=np.intp),
                                np.array(self.full(self.q0[f]), dtype=float), self._mass_chol,
                                to_band(M, kb), *bands)


def _band_cholesky(ub: np.ndarray, gauss_points: int) -> np.ndarray:
    """Upper band Cholesky factor of the mass matrix (band_cholesky), or a
    ComputationError naming the fix when under-integration leaves it indefinite."""
    try:
        return band_cholesky(ub)
    except ValueError as err:
        raise ComputationError(
            f"the mass matrix is {str(err).removeprefix('the matrix is ')}: "
            f"{param('gauss_points')} = {gauss_points} under-integrates it; use "
            f"{param('gauss_points')} = 5 (the default)") from None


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
