# SPDX-License-Identifier: MIT
# Included at the end of _core.pyx (same extension module: FirstOrder's cdef methods and the
# _band_* helpers are called directly).
"""Generalized-alpha with local error control, the whole loop in C (see genalpha)."""

from libc.math cimport sqrt, pow, ceil


cdef inline void _hermite(double s, double h, const double *q0, const double *v0,
                          const double *q1, const double *v1, int i, double *x,
                          double *xd) noexcept nogil:
    """Cubic Hermite q(t + s h) and its rate from q, v at both ends of a step (coordinate i)."""
    cdef double s2 = s * s, s3 = s * s * s
    x[0] = ((2 * s3 - 3 * s2 + 1) * q0[i] + (s3 - 2 * s2 + s) * h * v0[i]
            + (3 * s2 - 2 * s3) * q1[i] + (s3 - s2) * h * v1[i])
    xd[0] = ((6 * s2 - 6 * s) * q0[i] / h + (3 * s2 - 4 * s + 1) * v0[i]
             + (6 * s - 6 * s2) * q1[i] / h + (3 * s2 - 2 * s) * v1[i])

cdef inline long _samples(long k, long count, double start, double spacing, double t,
                          double t_new, double hs, double t_eps, const double *y,
                          const double *q1, const double *v1, int n, const Py_ssize_t *idx,
                          int nidx, double *T, double *W) noexcept nogil:
    """Samples on the grid start + k spacing (k < count) that fall in the step from t to
    t_new = t + hs (to t_eps), by cubic Hermite interpolation from y = [q, v] at t and q1, v1
    at t_new: T[k] the time and W[k * nidx + j] component idx[j] of the state (a position
    below n, else a rate). Returns the first k not yet reached."""
    cdef double t_k, s_int, x, xd
    cdef int j
    cdef Py_ssize_t c
    while k < count:
        t_k = start + k * spacing
        if t_k > t_new + t_eps:
            break
        s_int = (t_k - t) / hs if hs > 0.0 else 0.0
        if s_int < 0.0:
            s_int = 0.0
        if s_int > 1.0:
            s_int = 1.0
        T[k] = t_k
        for j in range(nidx):
            c = idx[j] if idx[j] < n else idx[j] - n
            _hermite(s_int, hs, y, &y[n], q1, v1, c, &x, &xd)
            W[k * nidx + j] = x if idx[j] < n else xd
        k += 1
    return k


cdef long _grid_count(double start, double spacing, double t_end) noexcept:
    """Points start + k spacing (k >= 0) before t_end (to 1e-9 of a spacing); 0 without a
    spacing."""
    if spacing <= 0.0 or start >= t_end:
        return 0
    return <long> ceil((t_end - start) / spacing - 1e-9)


def genalpha(FirstOrder fo, double[::1] y0, *, double t0, double t_end, double h0,
             double alpha_m, double alpha_f, double gamma, double beta,
             Py_ssize_t[::1] watch, double record_from, double record_dt, double snap_dt,
             double strobe_period, double atol, double rtol, double bound, double newton_tol,
             int max_iter, bint modified, double slow_rate, double refactor_ratio,
             double h_min, double h_max, long max_steps, bint extrapolate, double keep_low,
             double keep_high, bint consistent_force):
    """Generalized-alpha (Chung and Hulbert 1993) for y = [q, v] of eq. (5); no Python per step.

    The one implicit loop: HHT-alpha (alpha_m = 0, alpha_f = -alpha) and Newmark (alpha_m =
    alpha_f = 0) are its special cases, their coefficients mapped once in stepping.py; every
    argument is given there (keywords, the defaults from runtime/defaults.py).

    Per step (residual convention of eq. 2, F = loads, M constant):
        (1 - am) M a_{n+1} + am M a_n + (1 - af) F(q_{n+1}, v_{n+1}, t_{n+1})
            + af F(q_n, v_n, t_n) = 0,
        q_{n+1} = q_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1}),
        v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1}),
    a_0 = -M^-1 F(q_0, v_0, t_0).

    Newton on a_{n+1} with the analytic iteration matrix (1 - am) M + (1 - af) gamma h C +
    (1 - af) beta h^2 K (FirstOrder.tangent_band), banded LU, converged when
    max |beta h^2 delta a| <= newton_tol (dimensionless lengths). ``modified``: the factorised
    matrix is kept across iterations and steps, the iteration stops when the remaining error
    estimated from the contraction theta = |dq_k| / |dq_{k-1}| is small,
    theta / (1 - theta) |dq_k| <= newton_tol (Hairer and Wanner, Solving ODEs II, IV.8; the
    first iteration needs |dq_1| <= newton_tol), and the matrix is rebuilt (at the current
    iterate) only when
    (a) an iteration contracts by less than ``slow_rate`` (theta > slow_rate),
    (b) h differs from the factorised step by more than ``refactor_ratio`` (relative), or
    (c) Newton fails (the step is retried, with a fresh matrix, as below, before it counts
    as a failure). ``modified=False`` rebuilds it every iteration (full Newton).
    Predictor a_{n+1} = a_n, or with ``extrapolate`` and step control the linear
    extrapolation a_n + (a_n - a_{n-1}) h_n / h_{n-1} (7 % fewer iterations at u = 8: the
    error control keeps a smooth); not with a fixed step, where the stiff modes' a may
    alternate from step to step (96 elements: Newton then diverged at the second step). A
    step whose Newton fails is tried again from a_n with a fresh matrix (if it started from
    an extrapolation or a kept matrix), then from the constant-displacement predictor
    q_{n+1} = q_n, a_{n+1} = -(v_n / (beta h) + (1/2 - beta) a_n / beta): after a release from
    a point load (the tip perturbation) a_n is dominated by the stiff modes (|a_0| = 1e5 at
    144 elements), and a_{n+1} = a_n then moves q by h^2 a_n / 2 into the nonlinear range,
    where Newton diverged at the first step on 96 and 144 elements. ``consistent_force``:
    F_{n+1} for the next step from the step's own equation (no evaluation), else evaluated.

    Step control (atol > 0 or rtol > 0; otherwise fixed h0, t_n = t0 + n h0): the local error
    of q is estimated as e = (beta - gamma/2 + 1/12) h^2 (a_{n+1} - a_n), the leading term of
    q_{n+1} minus the exact local solution for a smooth motion (it is Zienkiewicz and Xie's
    estimate (beta - 1/6) h^2 (a_{n+1} - a_n), Earthq. Eng. Struct. Dyn. 20 (1991) 871-887,
    when gamma = 1/2; for am != af, a_n approximates the acceleration at t_n + (am - af) h,
    which gives the -gamma/2 + 1/12). err = RMS_i e_i / (atol + rtol |q_i|); a step with
    err > 1 is rejected; the next step is h * min(2, max(0.2, 0.9 err^(-1/3))) (no growth right
    after a rejection; h kept when the factor is in [keep_low, keep_high], to keep the
    factorisation); at most h_max (0: no limit), at least h_min, at most max_steps steps.
    Steps are clipped so that t_end and, with strobe_period > 0, every t0 + k strobe_period is
    hit exactly: the distance r to the next such time is cut into ceil(r / h) equal steps.

    Records, by cubic Hermite interpolation in the step (positions O(h^4), rates O(h^3);
    exact at the step's ends): the watched components of y on the grid record_from + k
    record_dt and the whole y on record_from + k snap_dt (k = 0, 1, ...; before t_end: the
    window [record_from, t_end) of FirstOrder.rk4's records; spacing 0: none), and the whole
    y at every strobe time t0 + k strobe_period <= t_end (k >= 0).

    Returns a dict: t, watched (records), snap_t, snaps, strobe_t, strobe_y, y (final),
    t_final, steps, rejected, newton (iterations), factorisations, retries (fresh-matrix
    retries), refactor_h and refactor_rate (rebuilds for rules b and a), worst (most
    iterations of a step), err_sum (sum over steps of the RMS local error of q, absolute),
    h_min_used, h_max_used, status (STATUS_NAMES: newton_failed at the smallest step or a
    fixed step, blew_up beyond bound or non-finite, step_limit at max_steps,
    tolerance_not_met at h_min, stopped: fo.stop set from another thread) and t_fail.
    """
    cdef int n = fo.nf, m = 2 * fo.nf, i, it, rows = 2 * fo.kb + 1, kb = fo.kb
    cdef bint adaptive = atol > 0.0 or rtol > 0.0
    if (t_end < t0 or h0 <= 0.0 or y0.shape[0] != m or record_dt < 0.0 or snap_dt < 0.0
            or record_from < t0):
        raise ValueError("need t_end >= t0, h0 > 0, record_dt >= 0, snap_dt >= 0, "
                         "record_from >= t0 and y0 of 2 nf values")
    cdef long n_str = 0, k_rec = 0, k_snap = 0, k_str = 0
    cdef long n_rec = _grid_count(record_from, record_dt, t_end)
    cdef long n_snap = _grid_count(record_from, snap_dt, t_end)
    if strobe_period > 0.0:
        n_str = <long> ((t_end - t0) / strobe_period + 1e-9) + 1
    cdef int nw = watch.shape[0]
    for i in range(nw):
        if watch[i] < 0 or watch[i] >= m:
            raise ValueError("watch indices must be in [0, 2 nf)")
    cdef Py_ssize_t[::1] every_slot = np.arange(m, dtype=np.intp)
    cdef Py_ssize_t[::1] wslot = watch if nw > 0 else every_slot  # a valid pointer
    rt_np, rw_np = np.empty(n_rec), np.empty((n_rec, nw))
    pt_np, py_np = np.empty(n_snap), np.empty((n_snap, m))
    st_np, sy_np = np.empty(n_str), np.empty((n_str, m))
    cdef double[::1] RT = rt_np, ST = st_np, PT = pt_np
    cdef double[:, ::1] RW = rw_np, SY = sy_np, PY = py_np
    cdef double *RWp = &RW[0, 0] if n_rec > 0 and nw > 0 else NULL  # never read if nw = 0
    cdef double *RTp = &RT[0] if n_rec > 0 else NULL
    cdef double *PYp = &PY[0, 0] if n_snap > 0 else NULL
    cdef double *PTp = &PT[0] if n_snap > 0 else NULL
    y_np = np.array(y0, dtype=float)
    cdef double[::1] y = y_np
    cdef double[::1] a = np.zeros(n), a_new = np.zeros(n), q = np.zeros(n), v = np.zeros(n)
    cdef double[::1] a_old = np.zeros(n)
    cdef double h_old = 0.0
    cdef double[::1] F = np.zeros(n), G_old = np.zeros(n), R = np.zeros(n)
    cdef double[::1] Jb = np.zeros(rows * n)
    cdef double cm = 1.0 - alpha_m, cf = 1.0 - alpha_f
    cdef double ce = beta - 0.5 * gamma + 1.0 / 12.0
    cdef double t = t0, h = h0, hs = h0, h_fact = 0.0, t_new, target, r, dq, dqmax, dq_prev
    cdef double err, sc, fac, err_sum = 0.0, t_eps
    cdef double hs_lo = 1e300, hs_hi = 0.0, theta = 0.0, eta = 1.0
    cdef long steps = 0, rejected = 0, total_it = 0, nfact = 0, retries = 0, n_sub
    cdef long by_h = 0, by_rate = 0
    cdef int worst = 0, status = ST_OK, attempt
    cdef bint stale = True, converged = False, after_reject = False, fresh, guess = False
    cdef bint plain_again = False
    cdef long nfixed = <long> ((t_end - t0) / h0 + 0.5) if not adaptive else 0
    with nogil:
        fo.loads(t0, &y[0], &y[n], &G_old[0])
        for i in range(n):
            a[i] = -G_old[i]
        _band_cholesky_solve(&fo.mchol[0, 0], fo.kb, n, &a[0])
        # samples at t0 (a step of length 0: the state itself)
        t_eps = 1e-12 * (fabs(t_end) + 1.0)
        k_rec = _samples(0, n_rec, record_from, record_dt, t0, t0, 1.0, t_eps, &y[0], &y[0],
                         &y[n], n, &wslot[0], nw, RTp, RWp)
        k_snap = _samples(0, n_snap, record_from, snap_dt, t0, t0, 1.0, t_eps, &y[0], &y[0],
                          &y[n], n, &every_slot[0], m, PTp, PYp)
        if n_str > 0:
            ST[0] = t0
            for i in range(m):
                SY[0, i] = y[i]
            k_str = 1
        while True:
            if adaptive:
                if t >= t_end - t_eps:
                    break
            elif steps >= nfixed:
                break
            if steps + rejected >= max_steps:
                status = ST_STEP_LIMIT
                break
            if fo.stop:
                status = ST_STOPPED
                break
            # the step: clipped onto t_end and the next strobe time
            if adaptive:
                if h_max > 0.0 and h > h_max:
                    h = h_max
                target = t_end
                if n_str > 0 and k_str < n_str and t0 + k_str * strobe_period < target:
                    target = t0 + k_str * strobe_period
                r = target - t
                n_sub = <long> ceil(r / h - 1e-9)
                if n_sub < 1:
                    n_sub = 1
                hs = r / n_sub
                t_new = target if n_sub == 1 else t + hs
            else:
                hs = h0
                t_new = t0 + (steps + 1) * h0
            # Newton on a_{n+1}: from a_n (or extrapolated); if that fails, from a_n with a
            # fresh matrix, then from q_{n+1} = q_n (see the docstring)
            converged = False
            plain_again = False
            for attempt in range(3):
                if attempt == 1 and not plain_again:
                    continue
                guess = extrapolate and adaptive and h_old > 0.0 and attempt == 0
                for i in range(n):
                    if attempt == 2:  # q_{n+1} = q_n: the stiff forces stay as they are
                        a_new[i] = -(y[n + i] / (beta * hs) + (0.5 - beta) / beta * a[i])
                    else:
                        a_new[i] = a[i]
                    if guess:
                        a_new[i] += (a[i] - a_old[i]) * hs / h_old
                if modified and not stale and fabs(hs / h_fact - 1.0) > refactor_ratio:
                    stale = True
                    by_h += 1
                fresh = stale
                dq_prev = 0.0
                eta = 1.0  # the first iteration: |dq| itself
                for it in range(max_iter):
                    _newmark(n, hs, beta, gamma, &y[0], &a[0], &a_new[0], &q[0], &v[0])
                    fo.loads(t_new, &q[0], &v[0], &F[0])
                    for i in range(n):
                        R[i] = cf * F[i] + alpha_f * G_old[i]
                        F[i] = cm * a_new[i] + alpha_m * a[i]
                    _rows_matvec_add(&fo.mrow[0, 0], kb, n, &F[0], &R[0])
                    if stale or not modified:
                        fo.tangent_rows(&q[0], &v[0], cm, cf * gamma * hs, cf * beta * hs * hs,
                                        &Jb[0])
                        _rows_lu(&Jb[0], kb, n)
                        nfact += 1
                        h_fact = hs
                        stale = False
                    _rows_lu_solve(&Jb[0], kb, n, &R[0])
                    dqmax = 0.0
                    for i in range(n):
                        a_new[i] -= R[i]
                        dq = fabs(beta * hs * hs * R[i])
                        if dq > dqmax or not isfinite(dq):
                            dqmax = dq if isfinite(dq) else 1e300
                    total_it += 1
                    if modified:  # the remaining error ~ theta / (1 - theta) |dq|
                        if it > 0:
                            theta = dqmax / dq_prev
                            eta = theta / (1.0 - theta) if theta < 0.99 else 1e300
                        if eta * dqmax <= newton_tol:
                            converged = True
                            break
                    elif dqmax <= newton_tol:
                        converged = True
                        break
                    if dqmax >= 1e300:
                        break
                    if modified and it > 0 and theta > slow_rate:
                        stale = True  # converging slowly: a fresh matrix next iteration
                        by_rate += 1
                    dq_prev = dqmax
                if it + 1 > worst:
                    worst = it + 1
                if converged:
                    break
                plain_again = guess or (modified and not fresh)
                stale = True  # the next attempt with a fresh matrix
                retries += 1
            if not converged:
                stale = True
                if adaptive and hs > 2.0 * h_min:
                    rejected += 1
                    h = 0.5 * hs
                    after_reject = True
                    continue
                status = ST_NEWTON_FAILED
                break
            _newmark(n, hs, beta, gamma, &y[0], &a[0], &a_new[0], &q[0], &v[0])
            err = 0.0
            for i in range(n):
                dq = ce * hs * hs * (a_new[i] - a[i])
                err += dq * dq
            err = sqrt(err / n)
            if adaptive:
                sc = 0.0
                for i in range(n):
                    dq = ce * hs * hs * (a_new[i] - a[i]) / (atol + rtol * fabs(q[i]))
                    sc += dq * dq
                sc = sqrt(sc / n)
                if not isfinite(sc):
                    sc = 1e300
                if sc > 1.0 and hs <= 2.0 * h_min:
                    status = ST_TOLERANCE_NOT_MET
                    break
                if sc > 1.0:
                    rejected += 1
                    fac = 0.9 * pow(sc, -1.0 / 3.0)
                    h = hs * (fac if fac > 0.2 else 0.2)
                    after_reject = True
                    continue
                fac = 0.9 * pow(sc, -1.0 / 3.0) if sc > 0.0 else 2.0
                if fac > 2.0:
                    fac = 2.0
                if fac < 0.2:
                    fac = 0.2
                if after_reject and fac > 1.0:
                    fac = 1.0
                if fac < keep_low or fac > keep_high:
                    h = hs * fac
                after_reject = False
            err_sum += err
            # accept: the samples in (t, t_new], then the state
            k_rec = _samples(k_rec, n_rec, record_from, record_dt, t, t_new, hs, t_eps, &y[0],
                             &q[0], &v[0], n, &wslot[0], nw, RTp, RWp)
            k_snap = _samples(k_snap, n_snap, record_from, snap_dt, t, t_new, hs, t_eps, &y[0],
                              &q[0], &v[0], n, &every_slot[0], m, PTp, PYp)
            if consistent_force:  # F_{n+1} from the step's equation: no evaluation
                for i in range(n):
                    F[i] = cm * a_new[i] + alpha_m * a[i]
                    R[i] = 0.0
                _rows_matvec_add(&fo.mrow[0, 0], kb, n, &F[0], &R[0])
                for i in range(n):
                    G_old[i] = -(R[i] + alpha_f * G_old[i]) / cf
            else:
                fo.loads(t_new, &q[0], &v[0], &G_old[0])
            for i in range(n):
                y[i] = q[i]
                y[n + i] = v[i]
                a_old[i] = a[i]
                a[i] = a_new[i]
            h_old = hs
            t = t_new
            steps += 1
            _check_signals(steps)
            if hs < hs_lo:
                hs_lo = hs
            if hs > hs_hi:
                hs_hi = hs
            if k_str < n_str and fabs(t - (t0 + k_str * strobe_period)) <= 1e-9 * hs:
                ST[k_str] = t
                for i in range(m):
                    SY[k_str, i] = y[i]
                k_str += 1
            if not _bounded(&y[0], m, bound):
                status = ST_BLOW_UP
                break
    return {"t": rt_np[:k_rec], "watched": rw_np[:k_rec], "snap_t": pt_np[:k_snap],
            "snaps": py_np[:k_snap], "strobe_t": st_np[:k_str], "strobe_y": sy_np[:k_str],
            "y": y_np, "t_final": t, "steps": steps, "rejected": rejected, "newton": total_it,
            "factorisations": nfact, "retries": retries, "refactor_h": by_h,
            "refactor_rate": by_rate, "worst": worst, "err_sum": err_sum,
            "h_min_used": hs_lo if steps else 0.0, "h_max_used": hs_hi, "status": status,
            "t_fail": t if status else None}
