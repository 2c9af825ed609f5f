# SPDX-License-Identifier: MIT
# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
# cython: initializedcheck=False
"""Compiled core: element kernels by role, assembly over elements, and the stepping loops.

Private module: it holds no physics, only loops. The contract is generated
(generated/ancfpipe_kernels.pxd, cimported below): the parameter table and, per variant, a
table of kernels with their role in eq. (5),

    r = M qdd + F(q, qd, t),   F = f_pot(q) + f_nc(q, qd) + sum_j b_j g_j(p, t),

which ``Assembly`` reads to compose F and its Jacobians (``force``, ``force_jacobian``) and
``FirstOrder`` to step eq. (5). A term added in derive/ lands in one of these roles and so
reaches statics, eigen analysis and every integrator unchanged. Matrices are dense (n x n,
row-major) for the Python side; the stepping loops use band storage (ab[kb + i - j, j] =
A[i, j], half-bandwidth kb) and a banded Cholesky factor of the mass matrix (upper form of
scipy.linalg.cholesky_banded). One module (over 500 lines) so that the loops call the kernels
without Python in between.
"""

import numpy as np
from libc.math cimport isfinite, fabs
from libc.stdlib cimport malloc, calloc, free
from libc.string cimport memset
from cpython.exc cimport PyErr_CheckSignals

from ancfpipe_kernels cimport *

NPARAM = AP_NPARAM
ROLES = tuple(ap_role_names[i].decode() for i in range(AP_NROLES))
WRT = tuple(ap_wrt_names[i].decode() for i in range(AP_NWRT))


def parameters():
    """The generated parameter table in slot order: [(name, default, meaning)]."""
    return [(ap_params[i].name.decode(), ap_params[i].default_value,
             ap_params[i].meaning.decode()) for i in range(AP_NPARAM)]


def variant_names():
    """Names of the compiled element variants, in registry order (the point terms' are
    ``point_variant_names``)."""
    return [ap_variants[i].name.decode() for i in range(AP_NVARIANTS)]


def derive_hash():
    """The derive/ input hash compiled into the kernels (MANIFEST.json inputs_sha256[:16])."""
    return ap_variants[0].derive_hash.decode()


def static_even_in_u(str variant):
    """True if the variant's static residual f_pot(q) + f_nc(q, 0) is even in u (derived in
    derive/lagrange.py, generated into the variant table): the statics at -u are those at u."""
    return bool(_variant(variant).static_even_u)


def find_variant(bint curved, bint flow, bint base):
    """Name of the variant with these flags (reference curved; u kept; d0 kept)."""
    for i in range(AP_NVARIANTS):
        v = ap_variants[i]
        if v.curved == curved and v.flow == flow and v.base == base:
            return v.name.decode()
    raise KeyError(f"no compiled variant with curved={curved}, flow={flow}, base={base}")


def point_variant_names():
    """Names of the compiled point-term variants (springs and lumped masses at a node)."""
    return [ap_point_variants[i].name.decode() for i in range(AP_NPOINT_VARIANTS)]


def find_point_variant(bint base):
    """Name of the point variant with (base) or without the frame's inertial load."""
    for i in range(AP_NPOINT_VARIANTS):
        if ap_point_variants[i].base == base:
            return ap_point_variants[i].name.decode()
    raise KeyError(f"no compiled point variant with base={base}")


def point_ref_names():
    """The names of the 9 slots of a point term's ref: the node's reference coordinates, then
    its constants (kx, ky, k_theta, mass, rotary_inertia; generated/ap_points.c)."""
    return [ap_point_ref_names[i].decode() for i in range(AP_NREF)]


cdef int _variant_index(str name) except -1:
    """Index of a variant by name: element variants first, then the point variants."""
    for i in range(AP_NVARIANTS):
        if ap_variants[i].name.decode() == name:
            return i
    for i in range(AP_NPOINT_VARIANTS):
        if ap_point_variants[i].name.decode() == name:
            return AP_NVARIANTS + i
    raise KeyError(f"unknown kernel variant {name!r}; known: "
                   f"{variant_names() + point_variant_names()}")


cdef const ap_variant *_by_index(int i) noexcept:
    return ap_variants[i] if i < AP_NVARIANTS else ap_point_variants[i - AP_NVARIANTS]


cdef const ap_variant *_variant(str name) except NULL:
    return _by_index(_variant_index(name))


cdef str _wrt_label(const ap_kernel_info *k):
    """'none', 'q', 'qd', 'qdd' or, for a parameter derivative, the parameter's name."""
    if k.wrt == AP_WRT_PARAM:
        return ap_params[k.param].name.decode()
    return ap_wrt_names[k.wrt].decode()


def kernel_table(str variant):
    """The variant's kernels as dicts: name, role, wrt, size, linear, law (has a time law)."""
    cdef const ap_variant *v = _variant(variant)
    cdef int i
    out = []
    for i in range(v.nkernels):
        k = &v.kernels[i]
        out.append({"name": k.name.decode(), "role": ap_role_names[k.role].decode(),
                    "wrt": _wrt_label(k),
                    "size": k.size, "linear": bool(k.linear), "law": k.law != NULL})
    return out


def _registry_names():
    """Every kernel name in the registry (first seen first) and {(role, wrt): name} (time
    loads excepted: a role may hold several)."""
    names, by_role = [], {}
    for v in variant_names() + point_variant_names():
        for k in kernel_table(v):
            if k["name"] not in names:
                names.append(k["name"])
            if k["role"] != "time_load":
                assert by_role.setdefault((k["role"], k["wrt"]), k["name"]) == k["name"]
    return tuple(names), by_role


KERNELS, _BY_ROLE = _registry_names()
_COLUMN = {name: i for i, name in enumerate(KERNELS)}


def kernel_name(str role, str wrt="none"):
    """The kernel that carries a role of eq. (5): e.g. ("potential", "q") -> potential_tangent;
    wrt is none, q, qd, qdd or a parameter name."""
    try:
        return _BY_ROLE[role, wrt]
    except KeyError:
        raise KeyError(f"no kernel with role {role!r} and wrt {wrt!r}; the compiled ones: "
                       f"{sorted(_BY_ROLE)}") from None


cdef const ap_kernel_info *_find(const ap_variant *v, str name):
    """The variant's kernel of that name, or NULL (identically zero there)."""
    cdef int i
    for i in range(v.nkernels):
        if v.kernels[i].name.decode() == name:
            return &v.kernels[i]
    return NULL


_LOOKUP = {}  # (variant, kernel name) -> (variant index, table index or -1)


cdef const ap_kernel_info *_lookup(str variant, str kernel) except? NULL:
    """The kernel (by name) of a variant, or NULL if it has none; KeyError if unknown."""
    key = (variant, kernel)
    if key not in _LOOKUP:
        if kernel not in _COLUMN:
            raise KeyError(f"unknown kernel {kernel!r}; known: {KERNELS}")
        vi = _variant_index(variant)
        k = _find(_by_index(vi), kernel)
        _LOOKUP[key] = (vi, -1 if k == NULL else k - _by_index(vi).kernels)
    vi, ki = _LOOKUP[key]
    return NULL if ki < 0 else &_by_index(vi).kernels[ki]


def available(str variant, str kernel):
    """True if the variant has the kernel (by name; a missing one is zero)."""
    return _lookup(variant, kernel) != NULL


def element_kernel(str variant, str kernel, double[::1] q, double[::1] qd, double[::1] qdd,
                   double[::1] ref, double[::1] p, double t, double[::1] x, double[::1] w):
    """Evaluate one kernel (by name) of one element. Returns 8 or (8, 8)."""
    cdef const ap_kernel_info *k = _lookup(variant, kernel)
    if k == NULL:
        raise KeyError(f"variant {variant} has no {kernel} (identically zero)")
    if (q.shape[0] != AP_NDOF or qd.shape[0] != AP_NDOF or qdd.shape[0] != AP_NDOF
            or ref.shape[0] != AP_NREF):
        raise ValueError(f"q, qd, qdd need {AP_NDOF} values and ref {AP_NREF}")
    if p.shape[0] != AP_NPARAM or x.shape[0] != w.shape[0]:
        raise ValueError(f"p needs {AP_NPARAM} values; x and w the same length")
    cdef ap_rule rule
    rule.n = x.shape[0]
    rule.x = &x[0]
    rule.w = &w[0]
    out = np.empty(k.size)
    cdef double[::1] o = out
    k.fn(&o[0], &q[0], &qd[0], &qdd[0], &ref[0], &p[0], t, &rule)
    return out.reshape(AP_NDOF, AP_NDOF) if k.size == AP_NDOF * AP_NDOF else out


def time_law(str variant, str kernel, double[::1] p, double t):
    """g(p, t) of a time_load kernel: its load at time t is the kernel's output times g."""
    cdef const ap_kernel_info *k = _lookup(variant, kernel)
    if k == NULL or k.law == NULL:
        raise KeyError(f"variant {variant} has no time_load kernel {kernel!r}")
    if p.shape[0] != AP_NPARAM:
        raise ValueError(f"p needs {AP_NPARAM} values")
    return k.law(&p[0], t)


def shape_values(double[::1] xi, double l):
    """Hermite shape functions N_1..N_4 (A.1) at the points xi of an element of length l:
    (len(xi), 4), r = N1 r_a + N2 r_a' + N3 r_b + N4 r_b'."""
    out = np.empty((xi.shape[0], 4))
    cdef double[:, ::1] o = out
    cdef Py_ssize_t i
    for i in range(xi.shape[0]):
        ap_shape(xi[i], l, &o[i, 0])
    return out


# The composition of F in eq. (5) from the roles: which (role, wrt) each part of F is.
cdef enum:
    POT_F, POT_T, NC_F, NC_Q, NC_QD, NPART
cdef int PART_ROLE[5]
cdef int PART_WRT[5]
PART_ROLE[:] = [AP_ROLE_POTENTIAL, AP_ROLE_POTENTIAL, AP_ROLE_NONCONSERVATIVE,
                AP_ROLE_NONCONSERVATIVE, AP_ROLE_NONCONSERVATIVE]
PART_WRT[:] = [AP_WRT_NONE, AP_WRT_Q, AP_WRT_NONE, AP_WRT_Q, AP_WRT_QD]


cdef class Assembly:
    """Loops the element kernels over a mesh, scatters into global coordinates, and composes
    F(q, qd, t) = f_pot + f_nc + sum_j b_j g_j of eq. (5) from the roles of the contract.

    Args:
        variants: kernel variant name per element (a point term is one more "element": its
            point variant, its node's coordinates in dofs, its constants in refs).
        refs: (n_el, 9) reference q0 and length per element.
        dofs: (n_el, 8) global coordinate indices per element.
        n: number of global coordinates.
        p: parameter vector (AP_NPARAM, slots as in the header).
        x, w: quadrature points and weights on [0, 1].

    Attributes:
        time_loads: names of the time_load kernels of the mesh (each with its time law).
        has_nc: some element has a non-conservative force; nc_linear: every such force is
            linear in (q, qd) (F = K q + C qd exactly: the steppers may precompute K and C).
    """

    cdef const ap_variant **var
    cdef const ap_kernel_info **col    # (len(KERNELS), n_el): kernel by name, NULL if absent
    cdef const ap_kernel_info **parts  # (NPART, n_el): kernel by part of F
    cdef ap_law **law                  # (n_load,): the time law of each time load
    cdef double[:, ::1] refs
    cdef Py_ssize_t[:, ::1] dofs
    cdef double[::1] p
    cdef double[::1] x, w
    cdef ap_rule rule
    cdef public int n, n_el, n_load
    cdef public bint has_nc, nc_linear
    cdef public tuple time_loads
    cdef Assembly tables  # the Assembly whose kernel tables this one shares (None: its own)
    cdef bint shared      # the tables are another's (not freed here)

    def __cinit__(self, variants, double[:, ::1] refs, Py_ssize_t[:, ::1] dofs, int n,
                  double[::1] p, double[::1] x, double[::1] w, Assembly share=None):
        cdef int e, c
        cdef const ap_kernel_info *k
        if share is not None:  # with_parameters: the same mesh and kernels, another p
            self._share(share, p)
            return
        self.n_el = refs.shape[0]
        if dofs.shape[0] != self.n_el or len(variants) != self.n_el or refs.shape[1] != AP_NREF:
            raise ValueError(f"variants, refs (n_el, {AP_NREF}) and dofs (n_el, {AP_NDOF}) must "
                             "agree")
        if p.shape[0] != AP_NPARAM:
            raise ValueError(f"p needs {AP_NPARAM} values")
        self.var = <const ap_variant **> malloc(self.n_el * sizeof(ap_variant *))
        self.col = <const ap_kernel_info **> calloc(len(KERNELS) * self.n_el,
                                                    sizeof(ap_kernel_info *))
        self.parts = <const ap_kernel_info **> calloc(NPART * self.n_el, sizeof(ap_kernel_info *))
        names = []
        for e, name in enumerate(variants):
            self.var[e] = _variant(name)
            for c in range(self.var[e].nkernels):
                k = &self.var[e].kernels[c]
                self.col[_COLUMN[k.name.decode()] * self.n_el + e] = k
                if k.role == AP_ROLE_TIME_LOAD and k.name.decode() not in names:
                    names.append(k.name.decode())
                for j in range(NPART):
                    if k.role == PART_ROLE[j] and k.wrt == PART_WRT[j]:
                        self.parts[j * self.n_el + e] = k
        self.time_loads = tuple(names)
        self.n_load = len(names)
        self.law = <ap_law **> calloc(max(1, self.n_load), sizeof(ap_law *))
        for j, name in enumerate(names):
            for e in range(self.n_el):
                k = self.col[_COLUMN[name] * self.n_el + e]
                if k != NULL:
                    if self.law[j] != NULL and self.law[j] != k.law:
                        raise ValueError(f"time load {name} has two time laws in one mesh")
                    self.law[j] = k.law
        self.has_nc, self.nc_linear = False, True
        for e in range(self.n_el):
            k = self.parts[NC_F * self.n_el + e]
            if k != NULL:
                self.has_nc = True
                self.nc_linear = self.nc_linear and k.linear
        self.refs, self.dofs, self.n = refs, dofs, n
        self.p = p.copy()
        self.x, self.w = x.copy(), w.copy()
        self.rule.n = x.shape[0]
        self.rule.x = &self.x[0]
        self.rule.w = &self.w[0]

    cdef void _share(self, Assembly other, double[::1] p) except *:
        """Point at other's kernel tables and mesh (kept alive by a reference), own p."""
        if p.shape[0] != AP_NPARAM:
            raise ValueError(f"p needs {AP_NPARAM} values")
        self.tables = other if other.tables is None else other.tables
        self.shared = True
        self.var, self.col, self.parts, self.law = other.var, other.col, other.parts, other.law
        self.refs, self.dofs, self.x, self.w, self.rule = (other.refs, other.dofs, other.x,
                                                           other.w, other.rule)
        self.n, self.n_el, self.n_load = other.n, other.n_el, other.n_load
        self.has_nc, self.nc_linear, self.time_loads = (other.has_nc, other.nc_linear,
                                                        other.time_loads)
        self.p = p.copy()

    def __dealloc__(self):
        if self.shared:  # the owner frees them
            return
        free(self.var)
        free(self.col)
        free(self.parts)
        free(self.law)

    def with_parameters(self, double[::1] p):
        """The same assembly with the parameter vector p (AP_NPARAM values): a new
        Assembly sharing this one's kernel tables and mesh (this one is unchanged)."""
        return Assembly(None, self.refs, self.dofs, self.n, p, self.x, self.w, share=self)

    @property
    def parameters(self):
        """The parameter vector (a copy)."""
        return np.array(self.p)

    cdef inline void _element(self, const ap_kernel_info *k, int e, const double *q,
                              const double *qd, const double *qdd, double t,
                              double *buf) noexcept nogil:
        """Gather element e's coordinates and call kernel k into buf."""
        cdef double qe[AP_NDOF]
        cdef double qde[AP_NDOF]
        cdef double qdde[AP_NDOF]
        cdef int i
        for i in range(AP_NDOF):
            qe[i] = q[self.dofs[e, i]]
            qde[i] = qd[self.dofs[e, i]]
            qdde[i] = qdd[self.dofs[e, i]]
        k.fn(buf, qe, qde, qdde, &self.refs[e, 0], &self.p[0], t, &self.rule)

    cdef void _vector_add(self, const ap_kernel_info **ks, const double *q, const double *qd,
                          const double *qdd, double t, double *out) noexcept nogil:
        """out += the assembled vector kernels ks[e] (NULL: nothing) over the elements."""
        cdef double buf[AP_NDOF]
        cdef int e, i
        for e in range(self.n_el):
            if ks[e] == NULL:
                continue
            self._element(ks[e], e, q, qd, qdd, t, buf)
            for i in range(AP_NDOF):
                out[self.dofs[e, i]] += buf[i]

    cdef void _matrix_add(self, const ap_kernel_info **ks, const double *q, const double *qd,
                          const double *qdd, double t, double *out) noexcept nogil:
        """out (n x n) += the assembled matrix kernels ks[e]."""
        cdef double buf[AP_NDOF * AP_NDOF]
        cdef int e, i, j
        for e in range(self.n_el):
            if ks[e] == NULL:
                continue
            self._element(ks[e], e, q, qd, qdd, t, buf)
            for i in range(AP_NDOF):
                for j in range(AP_NDOF):
                    out[self.dofs[e, i] * self.n + self.dofs[e, j]] += buf[AP_NDOF * i + j]

    cdef void _band_add(self, const ap_kernel_info **ks, const double *q, const double *qd,
                        double coeff, const Py_ssize_t *pos, int kb, int nf,
                        double *J, bint rows=False) noexcept nogil:
        """J += coeff * the matrix kernels ks[e] on the free coordinates (pos[i] >= 0), in
        band storage J[(kb + i - j) * nf + j], or with ``rows`` in row band storage
        J[i * (2 kb + 1) + kb + j - i]."""
        cdef double buf[AP_NDOF * AP_NDOF]
        cdef int e, a, b, ia, jb
        cdef long off = kb if rows else <long> kb * nf
        cdef long si = 2 * kb if rows else nf
        cdef long sj = 1 if rows else 1 - nf
        for e in range(self.n_el):
            if ks[e] == NULL:
                continue
            self._element(ks[e], e, q, qd, qd, 0.0, buf)
            for a in range(AP_NDOF):
                ia = pos[self.dofs[e, a]]
                if ia < 0:
                    continue
                for b in range(AP_NDOF):
                    jb = pos[self.dofs[e, b]]
                    if jb >= 0:
                        J[off + ia * si + jb * sj] += coeff * buf[AP_NDOF * a + b]

    cdef inline const ap_kernel_info **_part(self, int j) noexcept nogil:
        return &self.parts[j * self.n_el]

    cdef void _force(self, const double *q, const double *qd, double *out) noexcept nogil:
        """out = f_pot(q) + f_nc(q, qd), full coordinates (no time loads)."""
        memset(out, 0, self.n * sizeof(double))
        self._vector_add(self._part(POT_F), q, qd, qd, 0.0, out)
        self._vector_add(self._part(NC_F), q, qd, qd, 0.0, out)

    def vector(self, str kernel, double[::1] q, double[::1] qd=None, double[::1] qdd=None,
               double t=0.0):
        """An assembled vector kernel by name (e.g. residual, potential_force), (n,)."""
        cdef const ap_kernel_info **ks = self._column(kernel, AP_NDOF)
        q, qd, qdd = self._states(q, qd, qdd)
        out = np.zeros(self.n)
        cdef double[::1] o = out, a = q, b = qd, c = qdd
        self._vector_add(ks, &a[0], &b[0], &c[0], t, &o[0])
        return out

    def matrix(self, str kernel, double[::1] q=None, double[::1] qd=None, double[::1] qdd=None,
               double t=0.0):
        """An assembled matrix kernel by name (e.g. mass, jac_q), (n, n)."""
        cdef const ap_kernel_info **ks = self._column(kernel, AP_NDOF * AP_NDOF)
        q, qd, qdd = self._states(q, qd, qdd)
        out = np.zeros((self.n, self.n))
        cdef double[:, ::1] o = out
        cdef double[::1] a = q, b = qd, c = qdd
        self._matrix_add(ks, &a[0], &b[0], &c[0], t, &o[0, 0])
        return out

    def part(self, str role, str wrt="none", q=None, qd=None, qdd=None, double t=0.0):
        """The assembled kernel of a role of eq. (5) (see kernel_name): (n,) or (n, n); zero
        where the mesh has none (e.g. the non-conservative force without flow)."""
        name = kernel_name(role, wrt)
        if wrt in ("q", "qd", "qdd"):
            return self.matrix(name, q, qd, qdd, t)
        return self.vector(name, np.zeros(self.n) if q is None else q, qd, qdd, t)

    def force(self, double[::1] q, double[::1] qd=None, t=None):
        """F = f_pot(q) + f_nc(q, qd) (+ sum_j b_j g_j(p, t) if t is given): everything of
        eq. (5) but M qdd, full coordinates (n,)."""
        q, qd, _ = self._states(q, qd, None)
        out = np.zeros(self.n)
        cdef double[::1] o = out, a = q, b = qd
        self._force(&a[0], &b[0], &o[0])
        if t is not None:
            for name, vec in self.time_load_vectors().items():
                out += vec * self.time_law(name, t)
        return out

    def force_jacobian(self, double[::1] q, double[::1] qd=None, str wrt="q"):
        """dF/dq (wrt="q": potential tangent + d f_nc/dq) or dF/dqd (wrt="qd"), (n, n)."""
        if wrt not in ("q", "qd"):
            raise ValueError(f"wrt must be 'q' or 'qd', not {wrt!r}")
        q, qd, _ = self._states(q, qd, None)
        out = np.zeros((self.n, self.n))
        cdef double[:, ::1] o = out
        cdef double[::1] a = q, b = qd
        if wrt == "q":
            self._matrix_add(self._part(POT_T), &a[0], &b[0], &b[0], 0.0, &o[0, 0])
        self._matrix_add(self._part(NC_Q if wrt == "q" else NC_QD), &a[0], &b[0], &b[0], 0.0,
                         &o[0, 0])
        return out

    def time_load_vectors(self):
        """{name: b_j} of the time loads (state-independent), full coordinates."""
        z = np.zeros(self.n)
        return {name: self.vector(name, z) for name in self.time_loads}

    def time_law(self, str name, double t):
        """g_j(p, t) of a time load of the mesh."""
        j = self.time_loads.index(name)
        return self.law[j](&self.p[0], t)

    cdef const ap_kernel_info **_column(self, str kernel, int size) except NULL:
        if kernel not in _COLUMN:
            raise KeyError(f"unknown kernel {kernel!r}; known: {KERNELS}")
        cdef const ap_kernel_info **ks = &self.col[_COLUMN[kernel] * self.n_el]
        cdef int e
        for e in range(self.n_el):
            if ks[e] != NULL and ks[e].size != size:
                raise ValueError(f"{kernel} has {ks[e].size} outputs, not {size}: use "
                                 f"{'matrix' if ks[e].size == AP_NDOF * AP_NDOF else 'vector'}()")
        return ks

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


cdef extern from "_rows.h" nogil:
    void _rows_lu "ap_rows_lu" (double *J, int kb, int n) noexcept
    void _rows_lu_solve "ap_rows_lu_solve" (const double *J, int kb, int n,
                                            double *x) noexcept
    void _rows_matvec_add "ap_rows_matvec_add" (const double *rb, int kb, int n,
                                                const double *x, double *y) noexcept
    void _rows_matvec2_add "ap_rows_matvec2_add" (const double *ra, const double *x,
                                                  const double *rc, const double *z, int kb,
                                                  int n, double *y) noexcept


def rows_of_band(double[:, ::1] ab):
    """Row band storage (n, 2 kb + 1), rb[i, kb + j - i] = A[i, j], of a band-stored ab
    ((2 kb + 1, n), ab[kb + i - j, j] = A[i, j]); entries outside the matrix are 0."""
    cdef int rows = ab.shape[0], n = ab.shape[1], kb = (ab.shape[0] - 1) // 2, i, k, j
    out = np.zeros((n, rows))
    cdef double[:, ::1] rb = out
    for i in range(n):
        for k in range(rows):
            j = i - kb + k
            if 0 <= j < n:
                rb[i, k] = ab[kb + i - j, j]
    return out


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


# How a stepping loop ended: the "status" of rk4 and genalpha (stepping.Status reads the names).
cdef enum:
    ST_OK, ST_NEWTON_FAILED, ST_BLOW_UP, ST_STEP_LIMIT, ST_TOLERANCE_NOT_MET, ST_STOPPED
STATUS_NAMES = ("ok", "newton_failed", "blew_up", "step_limit", "tolerance_not_met", "stopped")


cdef class _Record:
    """Output buffers of a fixed-step loop, each sample taken at the start of a step: y[watch]
    every `every` steps and the whole y every `snap_every` steps from step `start` on, and
    the whole y every `strobe_every` steps from step 0 on (the state at t0 + k period, the
    final state included: ``close``); 0: never."""

    cdef Py_ssize_t[::1] watch
    cdef long start, every, snap_every, strobe_every, nw, ns, nt
    cdef int m
    cdef double[:, ::1] W, S, Z
    cdef double[::1] TW, TS, TZ
    cdef object times, watched, snap_times, snaps, strobe_times, strobes

    def __cinit__(self, long nsteps, Py_ssize_t[::1] watch, long every, long snap_every,
                  long strobe_every, long start, int m):
        cdef long n_rec = nsteps - start if nsteps > start else 0
        self.watch, self.start, self.every, self.snap_every, self.m = watch, start, every, \
            snap_every, m
        self.strobe_every = strobe_every
        self.times = np.empty(n_rec // every + 1 if every > 0 else 0)
        self.watched = np.empty((self.times.shape[0], watch.shape[0]))
        self.snap_times = np.empty(n_rec // snap_every + 1 if snap_every > 0 else 0)
        self.snaps = np.empty((self.snap_times.shape[0], m))
        self.strobe_times = np.empty(nsteps // strobe_every + 1 if strobe_every > 0 else 0)
        self.strobes = np.empty((self.strobe_times.shape[0], m))
        self.TW, self.W, self.TS, self.S = self.times, self.watched, self.snap_times, self.snaps
        self.TZ, self.Z = self.strobe_times, self.strobes
        self.nw = self.ns = self.nt = 0

    cdef inline void take(self, long s, double t, const double *y) noexcept nogil:
        cdef int i
        if self.strobe_every > 0 and s % self.strobe_every == 0:
            self.TZ[self.nt] = t
            for i in range(self.m):
                self.Z[self.nt, i] = y[i]
            self.nt += 1
        if s < self.start:
            return
        if self.every > 0 and (s - self.start) % self.every == 0:
            self.TW[self.nw] = t
            for i in range(self.watch.shape[0]):
                self.W[self.nw, i] = y[self.watch[i]]
            self.nw += 1
        if self.snap_every > 0 and (s - self.start) % self.snap_every == 0:
            self.TS[self.ns] = t
            for i in range(self.m):
                self.S[self.ns, i] = y[i]
            self.ns += 1

    cdef inline void close(self, long done, long nsteps, double t, const double *y) noexcept nogil:
        """The final state as a strobe sample, if the run went through and ends on one."""
        cdef int i
        if self.strobe_every > 0 and done == nsteps and done % self.strobe_every == 0:
            self.TZ[self.nt] = t
            for i in range(self.m):
                self.Z[self.nt, i] = y[i]
            self.nt += 1

    def result(self):
        """The samples as the loops' dict entries (t, watched, snap_t, snaps, strobe_t,
        strobe_y)."""
        return {"t": self.times[:self.nw], "watched": self.watched[:self.nw],
                "snap_t": self.snap_times[:self.ns], "snaps": self.snaps[:self.ns],
                "strobe_t": self.strobe_times[:self.nt], "strobe_y": self.strobes[:self.nt]}


cdef class FirstOrder:
    """y' = f(t, y) for y = [q_free, qd_free]: M a = -F(q, qd, t) (eq. 5), F composed by the
    Assembly from the roles of the contract.

    When the contract marks the non-conservative force linear (``asm.nc_linear``, the flow of
    the paper's model) and ``c_band``/``k_band`` are given, f_nc = K q + C qd is applied from
    band storage; otherwise its kernels are evaluated at every step (any nonlinear term).

    Args:
        asm: the Assembly.
        free: free coordinate indices (sorted); the others keep q_fixed and zero rate.
        q_full0: full coordinates holding the fixed values.
        mass_chol: upper banded Cholesky factor of M_ff, shape (kb + 1, nf).
        m_band: M_ff in band storage (2 kb + 1, nf), for the implicit steps (genalpha).
        c_band, k_band: d f_nc/dqd and d f_nc/dq on the free coordinates in band storage,
            (2 kb + 1, nf), or None for the kernel path.
        load: with the bands, the fixed coordinates' pull K_fc q_c on the free ones.
    """

    cdef Assembly asm
    cdef Py_ssize_t[::1] free
    cdef double[::1] qfull, vfull, fel, load
    cdef double[:, ::1] mchol, cband, kband, mband, B
    cdef double[:, ::1] mrow, krow, crow  # the same in row band storage (the loops' products)
    cdef Py_ssize_t[::1] pos
    cdef public int nf, kb
    cdef public bint banded
    cdef public long evaluations
    cdef public bint stop  # set from another thread: genalpha ends within a step (stopped)

    def __cinit__(self, Assembly asm, Py_ssize_t[::1] free, double[::1] q_full0,
                  double[:, ::1] mass_chol, double[:, ::1] m_band, double[:, ::1] c_band=None,
                  double[:, ::1] k_band=None, double[::1] load=None):
        self.asm, self.free = asm, free
        self.nf = free.shape[0]
        self.kb = mass_chol.shape[0] - 1
        rows = 2 * self.kb + 1
        if mass_chol.shape[1] != self.nf or m_band.shape[0] != rows or m_band.shape[1] != self.nf:
            raise ValueError("mass_chol (kb + 1, nf) and m_band (2 kb + 1, nf) must agree")
        self.banded = c_band is not None
        if self.banded:
            if not asm.nc_linear:
                raise ValueError("the non-conservative force is not linear: no band path")
            if k_band is None or any(b.shape[0] != rows or b.shape[1] != self.nf
                                     for b in (np.asarray(c_band), np.asarray(k_band))):
                raise ValueError("c_band and k_band need shape (2 kb + 1, nf)")
            if load is None or load.shape[0] != self.nf:
                raise ValueError("load needs nf values")
            self.cband, self.kband, self.load = c_band, k_band, load
            self.krow, self.crow = rows_of_band(k_band), rows_of_band(c_band)
        self.mchol, self.mband = mass_chol, m_band
        self.mrow = rows_of_band(m_band)
        self.qfull = np.array(q_full0, dtype=float)
        self.vfull = np.zeros(asm.n)
        self.fel = np.zeros(asm.n)
        pos = np.full(asm.n, -1, dtype=np.intp)
        pos[np.asarray(free)] = np.arange(self.nf)
        self.pos = pos
        idx = np.asarray(free)
        self.B = np.ascontiguousarray([vec[idx] for vec in asm.time_load_vectors().values()]
                                      or np.zeros((1, self.nf)))
        self.evaluations = 0
        self.stop = False

    cdef void rhs(self, double t, const double *y, double *dy) noexcept nogil:
        """dy = [qd, a] with M a = -F(q, qd, t) (eq. 5)."""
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

    def rk4(self, double[::1] y0, *, double t0, double dt, long nsteps, Py_ssize_t[::1] watch,
            long every, long snap_every, long strobe_every, long start, double bound):
        """Classical RK4 with fixed step; no Python per step (stepping.run calls it).

        Records y[watch] every `every` steps and the whole y every `snap_every` steps (0:
        never) from step `start` on, and the whole y every `strobe_every` steps from step 0
        (_Record). Stops early if y turns non-finite or a coordinate leaves [-bound, bound]
        (checked every 64 steps). Returns a dict: the records (_Record.result), y (final),
        t_final, steps (done) and status (STATUS_NAMES: ok or blew_up).
        """
        cdef int m = 2 * self.nf, i
        cdef long s
        cdef _Record rec = _Record(nsteps, watch, every, snap_every, strobe_every, start, m)
        y_np = np.array(y0, dtype=float)
        cdef double[::1] y = y_np
        cdef double[::1] k1 = np.empty(m), k2 = np.empty(m), k3 = np.empty(m), k4 = np.empty(m)
        cdef double[::1] tmp = np.empty(m)
        cdef double t = t0, h2 = 0.5 * dt, h6 = dt / 6.0
        cdef int status = ST_OK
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
                _check_signals(s)
                if s % 64 == 0 and not _bounded(&y[0], m, bound):
                    status = ST_BLOW_UP
                    break
        done = s + 1 if nsteps > 0 else 0
        rec.close(done, nsteps, t, &y[0])
        return rec.result() | {"y": y_np, "t_final": t, "steps": done, "status": status}

    cdef void loads(self, double t, const double *q, const double *v, double *F) noexcept nogil:
        """F(q, v, t) = f_pot(q) + f_nc(q, v) + sum_j b_j g_j(p, t) on the free coordinates:
        every term of the residual of eq. (5) but M a."""
        cdef int i, j, nf = self.nf
        cdef double g
        for i in range(nf):
            self.qfull[self.free[i]] = q[i]
        memset(&self.fel[0], 0, self.asm.n * sizeof(double))
        self.asm._vector_add(self.asm._part(POT_F), &self.qfull[0], &self.vfull[0],
                             &self.vfull[0], t, &self.fel[0])
        if self.asm.has_nc and not self.banded:
            for i in range(nf):
                self.vfull[self.free[i]] = v[i]
            self.asm._vector_add(self.asm._part(NC_F), &self.qfull[0], &self.vfull[0],
                                 &self.vfull[0], t, &self.fel[0])
        for i in range(nf):
            F[i] = self.fel[self.free[i]]
        if self.banded:
            for i in range(nf):
                F[i] += self.load[i]
        for j in range(self.asm.n_load):
            g = self.asm.law[j](&self.asm.p[0], t)
            for i in range(nf):
                F[i] += self.B[j, i] * g
        if self.banded:
            _rows_matvec2_add(&self.krow[0, 0], q, &self.crow[0, 0], v, self.kb, nf, F)

    cdef void tangent_band(self, const double *q, const double *v, double cm, double cc,
                           double ck, double *J) noexcept nogil:
        """J = cm M + cc dF/dv + ck dF/dq on the free coordinates, band storage."""
        self._tangent(q, v, cm, cc, ck, J, False)

    cdef void tangent_rows(self, const double *q, const double *v, double cm, double cc,
                           double ck, double *J) noexcept nogil:
        """tangent_band in row band storage (the stepping loops' iteration matrix)."""
        self._tangent(q, v, cm, cc, ck, J, True)

    cdef void _tangent(self, const double *q, const double *v, double cm, double cc,
                       double ck, double *J, bint rows) noexcept nogil:
        cdef int i, kb = self.kb, nf = self.nf, size = (2 * self.kb + 1) * self.nf
        cdef const double *M = &self.mrow[0, 0] if rows else &self.mband[0, 0]
        cdef const double *K
        cdef const double *C
        if self.banded:
            K = &self.krow[0, 0] if rows else &self.kband[0, 0]
            C = &self.crow[0, 0] if rows else &self.cband[0, 0]
            for i in range(size):
                J[i] = cm * M[i] + ck * K[i]
                J[i] += cc * C[i]
        else:
            for i in range(size):
                J[i] = cm * M[i]
        for i in range(nf):
            self.qfull[self.free[i]] = q[i]
        self.asm._band_add(self.asm._part(POT_T), &self.qfull[0], &self.vfull[0], ck,
                           &self.pos[0], kb, nf, J, rows)
        if self.asm.has_nc and not self.banded:
            for i in range(nf):
                self.vfull[self.free[i]] = v[i]
            self.asm._band_add(self.asm._part(NC_Q), &self.qfull[0], &self.vfull[0], ck,
                               &self.pos[0], kb, nf, J, rows)
            self.asm._band_add(self.asm._part(NC_QD), &self.qfull[0], &self.vfull[0], cc,
                               &self.pos[0], kb, nf, J, rows)


cdef inline void _newmark(int n, double h, double bet, double gam, const double *y,
                          const double *a, const double *a_new, double *q,
                          double *v) noexcept nogil:
    """Newmark update from y = [q_n, v_n], a_n and a_{n+1}: q_{n+1}, v_{n+1}."""
    cdef int i
    for i in range(n):
        q[i] = y[i] + h * y[n + i] + h * h * ((0.5 - bet) * a[i] + bet * a_new[i])
        v[i] = y[n + i] + h * ((1.0 - gam) * a[i] + gam * a_new[i])


cdef inline bint _bounded(const double *y, int m, double bound) noexcept nogil:
    """Every y[i] finite and within [-bound, bound]."""
    cdef int i
    for i in range(m):
        if not isfinite(y[i]) or fabs(y[i]) > bound:
            return False
    return True



cdef enum:
    SIGNAL_EVERY = 2048  # steps between two checks for a pending signal (Ctrl-C)


cdef inline int _check_signals(long s) except -1 nogil:
    """Every SIGNAL_EVERY steps, let Python run its signal handlers, so that Ctrl-C stops a
    long integration at once (KeyboardInterrupt propagates out of the loop). One GIL round
    trip per SIGNAL_EVERY steps."""
    if s % SIGNAL_EVERY == SIGNAL_EVERY - 1:
        with gil:
            PyErr_CheckSignals()
    return 0

include "_integrate.pxi"
include "_variational.pxi"
include "_arnoldi.pxi"
include "_band.pxi"
