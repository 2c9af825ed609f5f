# SPDX-License-Identifier: MIT
# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True, initializedcheck=False
"""Compiled core: element kernels, assembly over elements, and the RK4 stepping loop.

Private module: it holds no physics, only loops. Matrices are dense (n x n, row-major) for the
Python side; the stepping loop uses band storage (ab[kb + i - j, j] = A[i, j], half-bandwidth
kb) and a banded Cholesky factor of the mass matrix (upper form of scipy.linalg.cholesky_banded).
"""

import numpy as np
from libc.math cimport sin, isfinite, fabs
from libc.stdlib cimport malloc, free
from libc.string cimport memset

# The C contract: declarations of generated/ancfpipe_kernels.h (tests/unit/test_abi.py checks them).
cdef extern from "ancfpipe_kernels.h" nogil:
    enum:
        AP_P_U
        AP_P_BETA
        AP_P_PI0
        AP_P_D0
        AP_P_OMEGA
        AP_P_EX
        AP_P_EY
        AP_NPARAM
        AP_NDOF
        AP_NREF
        AP_NVARIANTS

    ctypedef struct ap_rule:
        int n
        const double *x
        const double *w

    ctypedef void ap_kernel(double *out, const double *q, const double *qd, const double *qdd,
                            const double *ref, const double *p, double t,
                            const ap_rule *rule) noexcept nogil

    ctypedef struct ap_variant:
        const char *name
        int curved, flow, base
        ap_kernel *residual
        ap_kernel *jac_q
        ap_kernel *jac_qd
        ap_kernel *jac_qdd
        ap_kernel *jac_u
        ap_kernel *elastic_force
        ap_kernel *elastic_tangent
        ap_kernel *flow_stiffness
        ap_kernel *base_inertia
        const char *derive_hash

    const ap_variant *ap_variants[]


KERNELS = ("residual", "jac_q", "jac_qd", "jac_qdd", "jac_u", "elastic_force",
           "elastic_tangent", "flow_stiffness", "base_inertia")
NPARAM = AP_NPARAM


cdef ap_kernel *_slot(const ap_variant *v, int k) noexcept nogil:
    if k == 0: return v.residual
    if k == 1: return v.jac_q
    if k == 2: return v.jac_qd
    if k == 3: return v.jac_qdd
    if k == 4: return v.jac_u
    if k == 5: return v.elastic_force
    if k == 6: return v.elastic_tangent
    if k == 7: return v.flow_stiffness
    if k == 8: return v.base_inertia
    return NULL


def variant_names():
    """Names of the compiled variants, in registry order."""
    return [ap_variants[i].name.decode() for i in range(AP_NVARIANTS)]


def derive_hash():
    """The derive/ input hash compiled into the kernels (MANIFEST.json inputs_sha256[:16])."""
    return ap_variants[0].derive_hash.decode()


def available(str variant, str kernel):
    """True if the variant has the kernel (a missing one is identically zero)."""
    cdef int vi = _variant_index(variant)
    return _slot(ap_variants[vi], KERNELS.index(kernel)) != NULL


cdef int _variant_index(str name) except -1:
    for i in range(AP_NVARIANTS):
        if ap_variants[i].name.decode() == name:
            return i
    raise KeyError(f"unknown kernel variant {name!r}; known: {variant_names()}")


def element_kernel(str variant, str kernel, double[::1] q, double[::1] qd, double[::1] qdd,
                   double[::1] ref, double[::1] p, double t, double[::1] x, double[::1] w):
    """Evaluate one kernel of one element (testing and inspection). Returns 8 or (8, 8)."""
    cdef int vi = _variant_index(variant)
    cdef int k = KERNELS.index(kernel)
    cdef ap_kernel *f = _slot(ap_variants[vi], k)
    if f == NULL:
        raise KeyError(f"variant {variant} has no {kernel} (identically zero)")
    if q.shape[0] != 8 or qd.shape[0] != 8 or qdd.shape[0] != 8 or ref.shape[0] != 9:
        raise ValueError("q, qd, qdd need 8 values and ref 9")
    if p.shape[0] != AP_NPARAM or x.shape[0] != w.shape[0]:
        raise ValueError(f"p needs {AP_NPARAM} values; x and w the same length")
    cdef ap_rule rule
    rule.n = x.shape[0]
    rule.x = &x[0]
    rule.w = &w[0]
    size = 64 if kernel in ("jac_q", "jac_qd", "jac_qdd", "elastic_tangent", "flow_stiffness") else 8
    out = np.empty(size)
    cdef double[::1] o = out
    f(&o[0], &q[0], &qd[0], &qdd[0], &ref[0], &p[0], t, &rule)
    return out.reshape(8, 8) if size == 64 else out


cdef class Assembly:
    """Loops the element kernels over a mesh and scatters into global coordinates.

    Args:
        variants: kernel variant name per element.
        refs: (n_el, 9) reference q0 and length per element.
        dofs: (n_el, 8) global coordinate indices per element.
        n: number of global coordinates.
        p: parameter vector (AP_NPARAM, slots as in the header).
        x, w: quadrature points and weights on [0, 1].
    """

    cdef const ap_variant **var
    cdef double[:, ::1] refs
    cdef Py_ssize_t[:, ::1] dofs
    cdef double[::1] p
    cdef double[::1] x, w
    cdef ap_rule rule
    cdef public int n, n_el

    def __cinit__(self, variants, double[:, ::1] refs, Py_ssize_t[:, ::1] dofs, int n,
                  double[::1] p, double[::1] x, double[::1] w):
        self.n_el = refs.shape[0]
        if dofs.shape[0] != self.n_el or len(variants) != self.n_el or refs.shape[1] != 9:
            raise ValueError("variants, refs (n_el, 9) and dofs (n_el, 8) must agree")
        if p.shape[0] != AP_NPARAM:
            raise ValueError(f"p needs {AP_NPARAM} values")
        self.var = <const ap_variant **> malloc(self.n_el * sizeof(ap_variant *))
        for e, name in enumerate(variants):
            self.var[e] = ap_variants[_variant_index(name)]
        self.refs, self.dofs, self.n = refs, dofs, n
        self.p = p.copy()
        self.x, self.w = x.copy(), w.copy()
        self.rule.n = x.shape[0]
        self.rule.x = &self.x[0]
        self.rule.w = &self.w[0]

    def __dealloc__(self):
        free(self.var)

    def set_parameters(self, double[::1] p):
        """Replace the parameter vector (e.g. a new u in a continuation)."""
        self.p[:] = p

    cdef inline void _element(self, ap_kernel *f, int e, const double *q, const double *qd,
                              const double *qdd, double t, double *buf) noexcept nogil:
        """Gather element e's coordinates and call kernel f into buf."""
        cdef double qe[8]
        cdef double qde[8]
        cdef double qdde[8]
        cdef int i
        for i in range(8):
            qe[i] = q[self.dofs[e, i]]
            qde[i] = qd[self.dofs[e, i]]
            qdde[i] = qdd[self.dofs[e, i]]
        f(buf, qe, qde, qdde, &self.refs[e, 0], &self.p[0], t, &self.rule)

    cdef void _vector(self, int k, const double *q, const double *qd, const double *qdd,
                      double t, double *out) noexcept nogil:
        cdef double buf[8]
        cdef int e, i
        cdef ap_kernel *f
        memset(out, 0, self.n * sizeof(double))
        for e in range(self.n_el):
            f = _slot(self.var[e], k)
            if f == NULL:
                continue
            self._element(f, e, q, qd, qdd, t, buf)
            for i in range(8):
                out[self.dofs[e, i]] += buf[i]

    cdef void _matrix(self, int k, const double *q, const double *qd, const double *qdd,
                      double t, double *out) noexcept nogil:
        cdef double buf[64]
        cdef int e, i, j
        cdef ap_kernel *f
        memset(out, 0, self.n * self.n * sizeof(double))
        for e in range(self.n_el):
            f = _slot(self.var[e], k)
            if f == NULL:
                continue
            self._element(f, e, q, qd, qdd, t, buf)
            for i in range(8):
                for j in range(8):
                    out[self.dofs[e, i] * self.n + self.dofs[e, j]] += buf[8 * i + j]

    def vector(self, str kernel, double[::1] q, double[::1] qd=None, double[::1] qdd=None,
               double t=0.0):
        """Assembled vector kernel (residual, jac_u, elastic_force, base_inertia), shape (n,)."""
        cdef int k = KERNELS.index(kernel)
        q, qd, qdd = self._states(q, qd, qdd)
        out = np.zeros(self.n)
        cdef double[::1] o = out, a = q, b = qd, c = qdd
        self._vector(k, &a[0], &b[0], &c[0], t, &o[0])
        return out

    def matrix(self, str kernel, double[::1] q=None, double[::1] qd=None, double[::1] qdd=None,
               double t=0.0):
        """Assembled matrix kernel (jac_q, jac_qd, jac_qdd, elastic_tangent, flow_stiffness)."""
        cdef int k = KERNELS.index(kernel)
        q, qd, qdd = self._states(q, qd, qdd)
        out = np.zeros((self.n, self.n))
        cdef double[:, ::1] o = out
        cdef double[::1] a = q, b = qd, c = qdd
        self._matrix(k, &a[0], &b[0], &c[0], t, &o[0, 0])
        return out

    def _states(self, q, qd, qdd):
        z = np.zeros(self.n)
        q = z if q is None else np.ascontiguousarray(q, dtype=float)
        qd = z if qd is None else np.ascontiguousarray(qd, dtype=float)
        qdd = z if qdd is None else np.ascontiguousarray(qdd, dtype=float)
        for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
            if arr.shape[0] != self.n:
                raise ValueError(f"{name} needs {self.n} values, got {arr.shape[0]}")
        return q, qd, qdd


cdef inline void _band_matvec_add(const double *ab, int kb, int n, const double *x,
                                  double *y) noexcept nogil:
    """y += A x with A in band storage ab[(kb + i - j) * n + j]."""
    cdef int i, j, j0, j1
    cdef double s
    for i in range(n):
        j0 = i - kb if i > kb else 0
        j1 = i + kb if i + kb < n - 1 else n - 1
        s = 0.0
        for j in range(j0, j1 + 1):
            s += ab[(kb + i - j) * n + j] * x[j]
        y[i] += s


cdef inline void _band_cholesky_solve(const double *ub, int kb, int n, double *x) noexcept nogil:
    """Solve U^T U x = b in place; U upper band ub[(kb + i - j) * n + j] (i <= j)."""
    cdef int i, j, j0, j1
    cdef double s
    for j in range(n):  # U^T z = b
        j0 = j - kb if j > kb else 0
        s = x[j]
        for i in range(j0, j):
            s -= ub[(kb + i - j) * n + j] * x[i]
        x[j] = s / ub[kb * n + j]
    for i in range(n - 1, -1, -1):  # U x = z
        j1 = i + kb if i + kb < n - 1 else n - 1
        s = x[i]
        for j in range(i + 1, j1 + 1):
            s -= ub[(kb + i - j) * n + j] * x[j]
        x[i] = s / ub[kb * n + i]


cdef inline void _band_lu(double *ab, int kb, int n) noexcept nogil:
    """In-place LU without pivoting of a band matrix ab[(kb + i - j) * n + j] (diagonally
    dominated here: the mass term dominates the HHT iteration matrix)."""
    cdef int k, i, j, i1, j1
    cdef double piv, lik
    for k in range(n):
        piv = ab[kb * n + k]
        i1 = k + kb if k + kb < n - 1 else n - 1
        for i in range(k + 1, i1 + 1):
            lik = ab[(kb + i - k) * n + k] / piv
            ab[(kb + i - k) * n + k] = lik
            j1 = k + kb if k + kb < n - 1 else n - 1
            for j in range(k + 1, j1 + 1):
                ab[(kb + i - j) * n + j] -= lik * ab[(kb + k - j) * n + j]


cdef inline void _band_lu_solve(const double *ab, int kb, int n, double *x) noexcept nogil:
    """Solve L U x = b in place after _band_lu (L unit lower)."""
    cdef int i, j, j0, j1
    cdef double s
    for i in range(n):
        j0 = i - kb if i > kb else 0
        s = x[i]
        for j in range(j0, i):
            s -= ab[(kb + i - j) * n + j] * x[j]
        x[i] = s
    for i in range(n - 1, -1, -1):
        j1 = i + kb if i + kb < n - 1 else n - 1
        s = x[i]
        for j in range(i + 1, j1 + 1):
            s -= ab[(kb + i - j) * n + j] * x[j]
        x[i] = s / ab[kb * n + i]


cdef class _Record:
    """Output buffers of a stepping loop: y[watch] every `every` steps and the whole y every
    `snap_every` steps (0: never), from step `start` on."""

    cdef Py_ssize_t[::1] watch
    cdef long start, every, snap_every, nw, ns
    cdef int m
    cdef double[:, ::1] W, S
    cdef double[::1] TW
    cdef object times, watched, snaps

    def __cinit__(self, long nsteps, Py_ssize_t[::1] watch, long every, long snap_every,
                  long start, int m):
        cdef long n_rec = nsteps - start if nsteps > start else 0
        self.watch, self.start, self.every, self.snap_every, self.m = watch, start, every, \
            snap_every, m
        self.times = np.empty(n_rec // every + 1 if every > 0 else 0)
        self.watched = np.empty((self.times.shape[0], watch.shape[0]))
        self.snaps = np.empty((n_rec // snap_every + 1 if snap_every > 0 else 0, m))
        self.TW, self.W, self.S = self.times, self.watched, self.snaps
        self.nw = self.ns = 0

    cdef inline void take(self, long s, double t, const double *y) noexcept nogil:
        cdef int i
        if s < self.start:
            return
        if self.every > 0 and (s - self.start) % self.every == 0:
            self.TW[self.nw] = t
            for i in range(self.watch.shape[0]):
                self.W[self.nw, i] = y[self.watch[i]]
            self.nw += 1
        if self.snap_every > 0 and (s - self.start) % self.snap_every == 0:
            for i in range(self.m):
                self.S[self.ns, i] = y[i]
            self.ns += 1

    def result(self):
        return self.times[:self.nw], self.watched[:self.nw], self.snaps[:self.ns]


cdef class FirstOrder:
    """y' = f(t, y) for y = [q_free, qd_free]: M a = -(C qd + K q + N(q) + b w_b_dd(t)) (eq. 5).

    Args:
        asm: the Assembly (elastic force kernels).
        free: free coordinate indices (sorted); the others keep q_fixed and zero rate.
        q_full0: full coordinates holding the fixed values.
        mass_chol: upper banded Cholesky factor of M_ff, shape (kb + 1, nf).
        m_band: M_ff in band storage (2 kb + 1, nf), for the implicit (HHT) steps.
        c_band, k_band: C_ff and K_ff (flow) in band storage, shape (2 kb + 1, nf).
        load: constant load on the free coordinates (K_fc q_c: the fixed coordinates' pull).
        base: base inertia vector on the free coordinates (times w_b_dd(t)), or zeros.
    """

    cdef Assembly asm
    cdef Py_ssize_t[::1] free
    cdef double[::1] qfull, qdfull, fel, load, base
    cdef double[:, ::1] mchol, cband, kband, mband
    cdef Py_ssize_t[::1] pos
    cdef public int nf, kb
    cdef double d0, omega
    cdef int has_c, has_base
    cdef public long evaluations

    def __cinit__(self, Assembly asm, Py_ssize_t[::1] free, double[::1] q_full0,
                  double[:, ::1] mass_chol, double[:, ::1] c_band, double[:, ::1] k_band,
                  double[::1] load, double[::1] base, bint has_c, bint has_base,
                  double[:, ::1] m_band):
        self.asm, self.free = asm, free
        self.nf = free.shape[0]
        self.kb = mass_chol.shape[0] - 1
        if mass_chol.shape[1] != self.nf or k_band.shape[1] != self.nf:
            raise ValueError("band matrices must have nf columns")
        if c_band.shape[0] != 2 * self.kb + 1 or k_band.shape[0] != 2 * self.kb + 1:
            raise ValueError("c_band and k_band need 2 kb + 1 rows")
        self.qfull = np.array(q_full0, dtype=float)
        self.qdfull = np.zeros(asm.n)
        self.fel = np.zeros(asm.n)
        self.mchol, self.cband, self.kband, self.mband = mass_chol, c_band, k_band, m_band
        pos = np.full(asm.n, -1, dtype=np.intp)
        pos[np.asarray(free)] = np.arange(self.nf)
        self.pos = pos
        self.load, self.base = load, base
        self.has_c, self.has_base = has_c, has_base
        self.d0 = asm.p[AP_P_D0]
        self.omega = asm.p[AP_P_OMEGA]
        self.evaluations = 0

    cdef void rhs(self, double t, const double *y, double *dy) noexcept nogil:
        """dy = [qd, a] with M a = -(F(q, t) + C qd) (eq. 5)."""
        cdef int i, nf = self.nf
        for i in range(nf):
            dy[i] = y[nf + i]
        self.loads(t, y, &y[nf], &dy[nf])
        for i in range(nf):
            dy[nf + i] = -dy[nf + i]
        _band_cholesky_solve(&self.mchol[0, 0], self.kb, nf, &dy[nf])
        self.evaluations += 1

    def __call__(self, double t, double[::1] y):
        """f(t, y) as a NumPy array (for tests and SciPy integrators)."""
        if y.shape[0] != 2 * self.nf:
            raise ValueError(f"y needs {2 * self.nf} values")
        out = np.empty(2 * self.nf)
        cdef double[::1] o = out
        self.rhs(t, &y[0], &o[0])
        return out

    def rk4(self, double[::1] y0, double t0, double dt, long nsteps, Py_ssize_t[::1] watch,
            long watch_every, long snap_every, long record_from, double bound):
        """Classical RK4 with fixed step; no Python per step.

        Records y[watch] every `watch_every` steps and the whole y every `snap_every` steps
        (0: never), from step `record_from` on. Stops early if y turns non-finite or a
        coordinate leaves [-bound, bound]. Returns (t, watched, snaps, y_final, steps_done, ok).
        """
        cdef int m = 2 * self.nf, i
        cdef long s
        cdef _Record rec = _Record(nsteps, watch, watch_every, snap_every, record_from, m)
        y_np = np.array(y0, dtype=float)
        cdef double[::1] y = y_np
        cdef double[::1] k1 = np.empty(m), k2 = np.empty(m), k3 = np.empty(m), k4 = np.empty(m)
        cdef double[::1] tmp = np.empty(m)
        cdef double t = t0, h2 = 0.5 * dt, h6 = dt / 6.0
        cdef bint ok = True
        with nogil:
            for s in range(nsteps):
                rec.take(s, t, &y[0])
                self.rhs(t, &y[0], &k1[0])
                for i in range(m):
                    tmp[i] = y[i] + h2 * k1[i]
                self.rhs(t + h2, &tmp[0], &k2[0])
                for i in range(m):
                    tmp[i] = y[i] + h2 * k2[i]
                self.rhs(t + h2, &tmp[0], &k3[0])
                for i in range(m):
                    tmp[i] = y[i] + dt * k3[i]
                self.rhs(t + dt, &tmp[0], &k4[0])
                for i in range(m):
                    y[i] += h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
                t = t0 + (s + 1) * dt
                if s % 64 == 0:
                    for i in range(m):
                        if not isfinite(y[i]) or fabs(y[i]) > bound:
                            ok = False
                            break
                    if not ok:
                        break
        done = s + 1 if nsteps > 0 else 0
        return (*rec.result(), y_np, done, bool(ok))

    cdef void loads(self, double t, const double *q, const double *v, double *F) noexcept nogil:
        """F = K_u q + load + f_el(q) + b w_b_dd(t) + C v on the free coordinates: every term
        of the residual of eq. (5) but M a."""
        cdef int i, nf = self.nf
        cdef double wbdd
        for i in range(nf):
            self.qfull[self.free[i]] = q[i]
        self.asm._vector(5, &self.qfull[0], &self.qdfull[0], &self.qdfull[0], t, &self.fel[0])
        for i in range(nf):
            F[i] = self.fel[self.free[i]] + self.load[i]
        if self.has_base:
            wbdd = -self.d0 * self.omega * self.omega * sin(self.omega * t)
            for i in range(nf):
                F[i] += self.base[i] * wbdd
        _band_matvec_add(&self.kband[0, 0], self.kb, nf, q, F)
        if self.has_c:
            _band_matvec_add(&self.cband[0, 0], self.kb, nf, v, F)

    cdef void tangent_band(self, const double *q, double cm, double cc, double ck,
                           double *J) noexcept nogil:
        """J = cm M + cc C + ck (K_u + K_el(q)) on the free coordinates, band storage."""
        cdef int i, j, e, a, b, ia, jb, kb = self.kb, nf = self.nf, rows = 2 * self.kb + 1
        cdef double buf[64]
        cdef double qe[8]
        cdef ap_kernel *f
        for i in range(rows * nf):
            J[i] = cm * (&self.mband[0, 0])[i] + ck * (&self.kband[0, 0])[i]
            if self.has_c:
                J[i] += cc * (&self.cband[0, 0])[i]
        for i in range(nf):
            self.qfull[self.free[i]] = q[i]
        for e in range(self.asm.n_el):
            f = _slot(self.asm.var[e], 6)
            for a in range(8):
                qe[a] = self.qfull[self.asm.dofs[e, a]]
            f(buf, qe, qe, qe, &self.asm.refs[e, 0], &self.asm.p[0], 0.0, &self.asm.rule)
            for a in range(8):
                ia = self.pos[self.asm.dofs[e, a]]
                if ia < 0:
                    continue
                for b in range(8):
                    jb = self.pos[self.asm.dofs[e, b]]
                    if jb >= 0:
                        J[(kb + ia - jb) * nf + jb] += ck * buf[8 * a + b]

    def hht(self, double[::1] y0, double t0, double dt, long nsteps, Py_ssize_t[::1] watch,
            long watch_every, long snap_every, long record_from, double bound,
            double alpha=-0.1, double tol=1e-10, int max_iter=12):
        """HHT-alpha (Hilber-Hughes-Taylor) with Newton on the accelerations; no Python per step.

        alpha in [-1/3, 0]: gamma = 1/2 - alpha, beta = (1 - alpha)^2 / 4; second order,
        unconditionally stable for linear systems, damps the stiff axial modes. Newton stops
        when max |delta q| <= tol (dimensionless lengths). Same records and result as rk4,
        plus (newton_iterations_total, worst_iterations) and ok = False also on a Newton
        failure.
        """
        cdef int n = self.nf, m = 2 * self.nf, i, it, rows = 2 * self.kb + 1
        cdef double gam = 0.5 - alpha, bet = 0.25 * (1.0 - alpha) * (1.0 - alpha)
        cdef long s, total_it = 0
        cdef int worst = 0
        cdef _Record rec = _Record(nsteps, watch, watch_every, snap_every, record_from, m)
        y_np = np.array(y0, dtype=float)
        cdef double[::1] y = y_np
        cdef double[::1] a = np.zeros(n), a_new = np.zeros(n), q = np.zeros(n), v = np.zeros(n)
        cdef double[::1] F = np.zeros(n), G_old = np.zeros(n), R = np.zeros(n)
        cdef double[::1] Jb = np.zeros(rows * n)
        cdef double t = t0, h = dt, dq, dqmax, h2 = dt * dt
        cdef bint ok = True
        # initial acceleration: M a0 = -(C v0 + F(q0, t0))
        with nogil:
            self.loads(t0, &y[0], &y[n], &G_old[0])
            for i in range(n):
                a[i] = -G_old[i]
            _band_cholesky_solve(&self.mchol[0, 0], self.kb, n, &a[0])
            for s in range(nsteps):
                rec.take(s, t, &y[0])
                for i in range(n):  # predictor: a_new = a_n
                    a_new[i] = a[i]
                for it in range(max_iter):
                    for i in range(n):
                        q[i] = y[i] + h * y[n + i] + h2 * ((0.5 - bet) * a[i] + bet * a_new[i])
                        v[i] = y[n + i] + h * ((1.0 - gam) * a[i] + gam * a_new[i])
                    self.loads(t + h, &q[0], &v[0], &F[0])
                    # R = M a_new + (1 + alpha)(C v + F)_{n+1} - alpha (C v + F)_n
                    for i in range(n):
                        R[i] = (1.0 + alpha) * F[i] - alpha * G_old[i]
                    _band_matvec_add(&self.mband[0, 0], self.kb, n, &a_new[0], &R[0])
                    self.tangent_band(&q[0], 1.0, (1.0 + alpha) * gam * h,
                                      (1.0 + alpha) * bet * h2, &Jb[0])
                    _band_lu(&Jb[0], self.kb, n)
                    _band_lu_solve(&Jb[0], self.kb, n, &R[0])
                    dqmax = 0.0
                    for i in range(n):
                        a_new[i] -= R[i]
                        dq = fabs(bet * h2 * R[i])
                        if dq > dqmax or not isfinite(dq):
                            dqmax = dq if isfinite(dq) else 1e300
                    total_it += 1
                    if dqmax <= tol:
                        break
                if it + 1 > worst:
                    worst = it + 1
                if dqmax > tol:
                    ok = False
                    break
                # accept: state, and G_n = C v + F for the next step
                for i in range(n):
                    q[i] = y[i] + h * y[n + i] + h2 * ((0.5 - bet) * a[i] + bet * a_new[i])
                    v[i] = y[n + i] + h * ((1.0 - gam) * a[i] + gam * a_new[i])
                self.loads(t + h, &q[0], &v[0], &G_old[0])
                for i in range(n):
                    y[i] = q[i]
                    y[n + i] = v[i]
                    a[i] = a_new[i]
                t = t0 + (s + 1) * h
                for i in range(m):
                    if not isfinite(y[i]) or fabs(y[i]) > bound:
                        ok = False
                        break
                if not ok:
                    break
        done = s + 1 if nsteps > 0 else 0
        return (*rec.result(), y_np, done, bool(ok), (int(total_it), int(worst)))
