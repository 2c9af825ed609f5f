# SPDX-License-Identifier: MIT
# Included at the end of _core.pyx (same extension module).
"""Arnoldi steps for the shift-invert eigen analysis of eigen.lowest, the loop in C."""

from libc.math cimport sqrt


def arnoldi_extend(double[:, ::1] X, double[:, ::1] V, double[:, ::1] H, int j, int m):
    """Extend an Arnoldi factorisation of B = [[X], [I, 0]] (X: n x 2n) from j to m vectors.

    Rows V[0..j] are orthonormal Krylov vectors (V[0] the start), H (rows >= m + 1, columns
    >= m) the Hessenberg matrix so far; B v = [X v, v[:n]]. Classical Gram-Schmidt with one
    reorthogonalisation (CGS2, Giraud et al. 2005: orthogonal to working precision).
    Returns the number of vectors reached: m, or j + 1 at an invariant subspace (the new
    vector's norm below 1e-14 of its column of H), where the factorisation is exact.
    """
    cdef int n = X.shape[0], N = X.shape[1], i, l, c, r
    cdef double s, beta, big
    if V.shape[1] != N or N != 2 * n or V.shape[0] < m + 1 or H.shape[0] < m + 1 \
            or H.shape[1] < m or j < 0 or m > N:
        raise ValueError("arnoldi_extend: need X n x 2n, V (>= m+1) x 2n, H (>= m+1) x (>= m)")
    cdef double[::1] w = np.empty(N), h = np.empty(N)
    cdef int stop = m
    with nogil:
        while j < m:
            for i in range(n):
                s = 0.0
                for l in range(N):
                    s = s + X[i, l] * V[j, l]
                w[i] = s
            for i in range(n):
                w[n + i] = V[j, i]
            for i in range(j + 1):
                H[i, j] = 0.0
            for r in range(2):  # CGS2
                for c in range(j + 1):
                    s = 0.0
                    for l in range(N):
                        s = s + V[c, l] * w[l]
                    h[c] = s
                for c in range(j + 1):
                    H[c, j] += h[c]
                    for l in range(N):
                        w[l] -= h[c] * V[c, l]
            beta = 0.0
            for l in range(N):
                beta += w[l] * w[l]
            beta = sqrt(beta)
            H[j + 1, j] = beta
            big = beta
            for c in range(j + 1):
                if fabs(H[c, j]) > big:
                    big = fabs(H[c, j])
            if beta <= 1e-14 * big:
                stop = j + 1
                break
            for l in range(N):
                V[j + 1, l] = w[l] / beta
            j += 1
    return stop
