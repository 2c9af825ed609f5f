/* SPDX-License-Identifier: MIT */
/* Row band kernels of the stepping loops (runtime/_core.pyx, _integrate.pxi): a band matrix
   stored by rows, rb[i * (2 kb + 1) + kb + j - i] = A[i, j], each row contiguous. Written in
   C for the SIMD pragmas (-fopenmp-simd: no OpenMP runtime, only vectorisation), the one
   place where the loops' arithmetic is laid out for the machine rather than for reading. */
#ifndef ANCFPIPE_ROWS_H
#define ANCFPIPE_ROWS_H

/* Matrix-vector products in row band storage rb[i * (2 kb + 1) + kb + j - i] = A[i, j]
   (each row contiguous) for the stepping loops: the row's dot product is a SIMD
   reduction (-fopenmp-simd), 3 times faster than the same sum in column band storage,
   where it was a chain of dependent additions (12-element L-pipe, n = 48, kb = 7). */
static inline void ap_rows_matvec_add(const double *rb, int kb, int n, const double *x,
                                      double *y) {
    const int w = 2 * kb + 1;
    for (int i = 0; i < n; i++) {
        const int k0 = i < kb ? kb - i : 0, k1 = n + kb - i < w ? n + kb - i : w;
        const double *r = rb + (long) i * w + k0, *xx = x + (i - kb + k0);
        const int m = k1 - k0;
        double s = 0.0;
        #pragma omp simd reduction(+:s)
        for (int k = 0; k < m; k++) s += r[k] * xx[k];
        y[i] += s;
    }
}
/* y += A x + C z, both in row band storage. */
static inline void ap_rows_matvec2_add(const double *ra, const double *x, const double *rc,
                                       const double *z, int kb, int n, double *y) {
    const int w = 2 * kb + 1;
    for (int i = 0; i < n; i++) {
        const int k0 = i < kb ? kb - i : 0, k1 = n + kb - i < w ? n + kb - i : w;
        const double *a = ra + (long) i * w + k0, *c = rc + (long) i * w + k0;
        const double *xx = x + (i - kb + k0), *zz = z + (i - kb + k0);
        const int m = k1 - k0;
        double s = 0.0;
        #pragma omp simd reduction(+:s)
        for (int k = 0; k < m; k++) s += a[k] * xx[k] + c[k] * zz[k];
        y[i] += s;
    }
}
/* In-place L U (no pivoting) of a row band matrix, L unit lower, the diagonal holding
   1 / U_ii: the iteration matrix of the implicit steps, dominated by its mass term. Each
   elimination is a contiguous row update. */
static inline void ap_rows_lu(double *J, int kb, int n) {
    const int w = 2 * kb + 1;
    for (int k = 0; k < n; k++) {
        double *rk = J + (long) k * w;
        const double piv = rk[kb];
        const int last = k + kb < n - 1 ? k + kb : n - 1, m = last - k;
        for (int i = k + 1; i <= last; i++) {
            double *ri = J + (long) i * w;
            const double l = ri[kb + k - i] / piv;
            double *dst = ri + (kb + k + 1 - i);
            const double *src = rk + (kb + 1);
            ri[kb + k - i] = l;
            #pragma omp simd
            for (int t = 0; t < m; t++) dst[t] -= l * src[t];
        }
        rk[kb] = 1.0 / piv;
    }
}
/* Solve L U x = b in place after ap_rows_lu. Scalar, the newest unknown last: each row
   waits on the one before only through its last term (2.5 times faster than a SIMD dot,
   whose vector load of the unknown just stored stalled the chain). */
static inline void ap_rows_lu_solve(const double *J, int kb, int n, double *x) {
    const int w = 2 * kb + 1;
    for (int i = 0; i < n; i++) {
        const int m = i > kb ? kb : i;
        const double *r = J + (long) i * w + kb;  /* r[-t] = L[i, i - t] */
        double s = x[i];
        for (int t = m; t >= 1; t--) s -= r[-t] * x[i - t];
        x[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
        const int m = i + kb < n - 1 ? kb : n - 1 - i;
        const double *r = J + (long) i * w + kb;  /* r[t] = U[i, i + t], r[0] = 1 / U_ii */
        double s = x[i];
        for (int t = m; t >= 1; t--) s -= r[t] * x[i + t];
        x[i] = s * r[0];
    }
}

#endif
