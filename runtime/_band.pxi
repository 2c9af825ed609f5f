# SPDX-License-Identifier: MIT
# Included at the end of _core.pyx.
"""Band factorisations for the Python side: LU with partial pivoting (statics' tangent) and
Cholesky (the mass matrix), so that a run needs no scipy.linalg (100 ms to import).

A pipe's matrices couple only the coordinates of one element, so they are banded in the free
numbering (half-bandwidth kb = 7 for 4 coordinates per node). The algorithms are LAPACK's
(dgbtf2, dgbtrs, dgbcon with Hager and Higham's 1-norm estimator, dpbtf2), written out for
these small bands (kb <= 12): at n = 48 a factorisation takes a few microseconds, against
LAPACK's dense dgetrf at O(n^3).
"""

from libc.math cimport sqrt


cdef inline Py_ssize_t _gb(int kl, int ku, int n, int i, int j) noexcept nogil:
    """Offset of A[i, j] in band LU storage ab[(kl + ku + i - j) * n + j] (rows: the ku
    superdiagonals, kl more for the fill of row interchanges, the diagonal, kl subdiagonals)."""
    return (kl + ku + i - j) * n + j


cdef class BandLU:
    """P A = L U of a banded square matrix by partial pivoting (LAPACK dgbtf2), from the dense
    array; the bandwidths are read off its nonzeros.

    Attributes:
        n, kl, ku: order and lower / upper half-bandwidths of A.
        norm1: ||A||_1. zero_pivot: 1-based column of an exactly zero pivot (0: none).
    """

    cdef double[::1] ab
    cdef int[::1] ipiv
    cdef public int n, kl, ku, zero_pivot
    cdef public double norm1
    cdef double[::1] work, work2

    def __cinit__(self, double[:, ::1] A):
        cdef int n = A.shape[0], i, j, kl = 0, ku = 0, p, c, jp, km, ju
        cdef double big, x, s
        if A.shape[1] != n:
            raise ValueError("BandLU needs a square matrix")
        self.n = n
        for i in range(n):
            for j in range(n):
                if A[i, j] != 0.0:
                    if i - j > kl:
                        kl = i - j
                    if j - i > ku:
                        ku = j - i
        self.kl, self.ku = kl, ku
        self.ab = np.zeros((2 * kl + ku + 1) * max(n, 1))
        self.ipiv = np.zeros(max(n, 1), dtype=np.intc)
        self.work, self.work2 = np.zeros(max(n, 1)), np.zeros(max(n, 1))
        cdef double *ab = &self.ab[0]
        cdef int kk = kl + ku  # upper bandwidth of U after the interchanges
        self.norm1 = 0.0
        self.zero_pivot = 0
        with nogil:
            for j in range(n):
                s = 0.0
                for i in range(max(0, j - ku), min(n, j + kl + 1)):
                    ab[_gb(kl, ku, n, i, j)] = A[i, j]
                    s += fabs(A[i, j])
                if s > self.norm1:
                    self.norm1 = s
            for j in range(n):
                km = min(kl, n - 1 - j)
                jp = j
                big = fabs(ab[_gb(kl, ku, n, j, j)])
                for i in range(j + 1, j + km + 1):
                    x = fabs(ab[_gb(kl, ku, n, i, j)])
                    if x > big:
                        big, jp = x, i
                self.ipiv[j] = jp
                if big == 0.0:
                    if self.zero_pivot == 0:
                        self.zero_pivot = j + 1
                    continue
                ju = min(j + kk, n - 1)
                if jp != j:
                    for c in range(j, ju + 1):
                        x = ab[_gb(kl, ku, n, j, c)]
                        ab[_gb(kl, ku, n, j, c)] = ab[_gb(kl, ku, n, jp, c)]
                        ab[_gb(kl, ku, n, jp, c)] = x
                x = 1.0 / ab[_gb(kl, ku, n, j, j)]
                for i in range(j + 1, j + km + 1):
                    ab[_gb(kl, ku, n, i, j)] *= x
                for c in range(j + 1, ju + 1):
                    s = ab[_gb(kl, ku, n, j, c)]
                    if s != 0.0:
                        for i in range(j + 1, j + km + 1):
                            ab[_gb(kl, ku, n, i, c)] -= ab[_gb(kl, ku, n, i, j)] * s

    cdef void _solve(self, double *b, bint trans) noexcept nogil:
        """b := A^-1 b (trans: A^-T b) in place (LAPACK dgbtrs); needs zero_pivot == 0."""
        cdef int n = self.n, kl = self.kl, ku = self.ku, kk = self.kl + self.ku
        cdef int i, j, p, km
        cdef double s
        cdef const double *ab = &self.ab[0]
        if not trans:
            for j in range(n):  # L^-1 P b, one column of L and one interchange at a time
                p = self.ipiv[j]
                if p != j:
                    b[j], b[p] = b[p], b[j]
                km = min(kl, n - 1 - j)
                for i in range(j + 1, j + km + 1):
                    b[i] -= ab[_gb(kl, ku, n, i, j)] * b[j]
            for i in range(n - 1, -1, -1):  # U x = b
                s = b[i]
                for j in range(i + 1, min(n, i + kk + 1)):
                    s -= ab[_gb(kl, ku, n, i, j)] * b[j]
                b[i] = s / ab[_gb(kl, ku, n, i, i)]
        else:
            for i in range(n):  # U^T z = b
                s = b[i]
                for j in range(max(0, i - kk), i):
                    s -= ab[_gb(kl, ku, n, j, i)] * b[j]
                b[i] = s / ab[_gb(kl, ku, n, i, i)]
            for j in range(n - 1, -1, -1):  # (L^-1 P)^T z
                km = min(kl, n - 1 - j)
                s = b[j]
                for i in range(j + 1, j + km + 1):
                    s -= ab[_gb(kl, ku, n, i, j)] * b[i]
                b[j] = s
                p = self.ipiv[j]
                if p != j:
                    b[j], b[p] = b[p], b[j]

    def solve(self, b, bint trans=False):
        """A^-1 b (trans: A^-T b) for b of shape (n,) or (n, k); a new array."""
        if self.zero_pivot:
            raise ValueError(f"the matrix is singular (zero pivot in column {self.zero_pivot})")
        x = np.array(b, dtype=float, order="F", copy=True)
        if x.shape[0] != self.n:
            raise ValueError(f"b needs {self.n} rows, got {x.shape[0]}")
        cdef double[::1, :] X = x.reshape(self.n, -1, order="F")
        cdef int k
        for k in range(X.shape[1]):
            if self.n:
                self._solve(&X[0, k], trans)
        return np.ascontiguousarray(x)

    def rcond(self) -> float:
        """Estimate of 1 / (||A||_1 ||A^-1||_1), as LAPACK dgbcon: Hager's method (at most 5
        iterations, stopped as dlacn2 stops) and Higham's alternating test vector, the larger
        estimate kept; 0 for an exactly zero pivot. A lower bound of the true 1 / rcond,
        almost always within a factor 3 (Higham, Accuracy and Stability, 2nd ed., 15.3)."""
        if self.zero_pivot:
            return 0.0
        cdef int n = self.n, i, j = -1, jnew, it
        if n == 0 or self.norm1 == 0.0:
            return 0.0
        cdef double *x = &self.work[0]
        cdef double *y = &self.work2[0]
        cdef double est = 0.0, e, alt, ztx, big
        with nogil:
            for i in range(n):
                x[i] = 1.0 / n
            for it in range(5):
                for i in range(n):
                    y[i] = x[i]
                self._solve(y, False)  # y = A^-1 x
                e = 0.0
                for i in range(n):
                    e += fabs(y[i])
                if it > 0 and e <= est:
                    break
                est = e
                for i in range(n):
                    y[i] = 1.0 if y[i] >= 0.0 else -1.0
                self._solve(y, True)  # z = A^-T sign(y)
                ztx = 0.0
                jnew, big = 0, fabs(y[0])
                for i in range(n):
                    ztx += y[i] * x[i]
                    if fabs(y[i]) > big:
                        big, jnew = fabs(y[i]), i
                if it > 0 and (big <= ztx or jnew == j):
                    break
                j = jnew
                for i in range(n):
                    x[i] = 0.0
                x[j] = 1.0
            for i in range(n):  # Higham's alternating vector, against Hager's blind spots
                y[i] = (1.0 if i % 2 == 0 else -1.0) * (1.0 + i / (n - 1.0 if n > 1 else 1.0))
            self._solve(y, False)
            alt = 0.0
            for i in range(n):
                alt += fabs(y[i])
            alt = 2.0 * alt / (3.0 * n)
            if alt > est:
                est = alt
        return 1.0 / (self.norm1 * est) if est > 0.0 else 0.0


def band_cholesky(double[:, ::1] ab):
    """Upper Cholesky factor U (A = U^T U) of a symmetric positive definite band matrix given
    in upper band storage ab[kb + i - j, j] = A[i, j] (i <= j), shape (kb + 1, n); the same
    layout as scipy.linalg.cholesky_banded (LAPACK dpbtrf, upper). Raises ValueError naming
    the first non-positive pivot."""
    cdef int kb = ab.shape[0] - 1, n = ab.shape[1], i, j, k, c
    out = np.array(ab, dtype=float, copy=True)
    cdef double[:, ::1] U = out
    cdef double s
    cdef int bad = -1
    with nogil:
        for j in range(n):
            s = U[kb, j]
            for k in range(max(0, j - kb), j):
                s -= U[kb + k - j, j] * U[kb + k - j, j]
            if not s > 0.0:
                bad = j
                break
            U[kb, j] = sqrt(s)
            for c in range(j + 1, min(n, j + kb + 1)):
                s = U[kb + j - c, c]
                for k in range(max(0, c - kb), j):
                    s -= U[kb + k - j, j] * U[kb + k - c, c]
                U[kb + j - c, c] = s / U[kb, j]
    if bad >= 0:
        raise ValueError(f"the matrix is not positive definite (pivot {bad + 1})")
    return out
