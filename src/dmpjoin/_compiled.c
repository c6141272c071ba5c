/*
 * dmpjoin._compiled: compiled twins of the two hot loops of a rollout.
 *
 *   recurrence   x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1] along every row (Eqs. 1-2
 *                discretised; dmpjoin.engine.run_recurrence is the caller).
 *   kernel_sums  sum_i psi_i(x) w_i / sum_j psi_j(x) per sample, the banded normalised
 *                kernel-weighted sum of Eqs. 5, 9, 10 (dmpjoin.kernels.kernel_sums).
 *
 * Plain C against the Python C API and the buffer protocol only (no numpy headers, no
 * private API). The Python wrappers validate shapes and dtypes; the checks here only
 * keep memory safe. Both are tested against tests/reference.py as the numpy paths are.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

/* Work (rows x samples) above which the loops release the GIL. */
#define RELEASE_GIL_WORK 16384

/* A float64 buffer of `ndim` dimensions whose last axis is contiguous (2-D) or any
 * strides (1-D). Returns 0 on success, -1 with an exception set. */
static int
get_buffer(PyObject *obj, Py_buffer *view, int ndim, int writable, const char *name)
{
    int flags = PyBUF_STRIDES | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) {
        return -1;
    }
    const char *format = view->format;
    if (format != NULL && (format[0] == '@' || format[0] == '=' || format[0] == '<')) {
        format++;
    }
    if (view->ndim != ndim || view->itemsize != 8 || format == NULL || strcmp(format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a %d-D float64 array", name, ndim);
        PyBuffer_Release(view);
        return -1;
    }
    if (ndim == 2 && view->shape[1] > 1 && view->strides[1] != 8) {
        PyErr_Format(PyExc_ValueError, "%s must have contiguous rows", name);
        PyBuffer_Release(view);
        return -1;
    }
    return 0;
}

#define AT1(view, i) (*(const double *)((const char *)(view).buf + (i) * (view).strides[0]))
#define ROW(view, r) ((double *)((char *)(view).buf + (r) * (view).strides[0]))

static PyObject *
recurrence(PyObject *self, PyObject *args)
{
    PyObject *o_phi, *o_g0, *o_g1, *o_y0, *o_z0, *o_u, *o_y, *o_z;
    if (!PyArg_ParseTuple(args, "OOOOOOOO:recurrence", &o_phi, &o_g0, &o_g1, &o_y0, &o_z0,
                          &o_u, &o_y, &o_z)) {
        return NULL;
    }
    (void)self;
    Py_buffer phi, g0, g1, y0, z0, u, y, z;
    int held = 0, has_z = o_z != Py_None;
    PyObject *result = NULL;
    if (get_buffer(o_phi, &phi, 2, 0, "phi") < 0) goto done;
    held = 1;
    if (get_buffer(o_g0, &g0, 1, 0, "g0") < 0) goto done;
    held = 2;
    if (get_buffer(o_g1, &g1, 1, 0, "g1") < 0) goto done;
    held = 3;
    if (get_buffer(o_y0, &y0, 1, 0, "y0") < 0) goto done;
    held = 4;
    if (get_buffer(o_z0, &z0, 1, 0, "z0") < 0) goto done;
    held = 5;
    if (get_buffer(o_u, &u, 2, 0, "u") < 0) goto done;
    held = 6;
    if (get_buffer(o_y, &y, 2, 1, "y") < 0) goto done;
    held = 7;
    if (has_z) {
        if (get_buffer(o_z, &z, 2, 1, "z") < 0) goto done;
        held = 8;
    }
    Py_ssize_t n_rows = u.shape[0], n_steps = u.shape[1];
    if (phi.shape[0] != 2 || phi.shape[1] != 2 || g0.shape[0] != 2 || g1.shape[0] != 2 ||
        y0.shape[0] != n_rows || z0.shape[0] != n_rows || y.shape[0] != n_rows ||
        y.shape[1] < n_steps || (has_z && (z.shape[0] != n_rows || z.shape[1] < n_steps))) {
        PyErr_SetString(PyExc_ValueError, "recurrence: arrays of inconsistent shapes");
        goto done;
    }
    {
        const double *p0 = ROW(phi, 0), *p1 = ROW(phi, 1);
        const double a00 = p0[0], a01 = p0[1], a10 = p1[0], a11 = p1[1];
        const double h0 = AT1(g0, 0), h1 = AT1(g0, 1), k0 = AT1(g1, 0), k1 = AT1(g1, 1);
        int release = n_rows * n_steps >= RELEASE_GIL_WORK;
        PyThreadState *state = release ? PyEval_SaveThread() : NULL;
        /* rows in pairs (two independent recurrences interleave: their latencies
         * overlap), then a last odd row alone. u may be the first columns of y itself:
         * each row's u[k] is read before its y[k] is written. */
        Py_ssize_t r = 0;
        for (; r + 1 < n_rows && n_steps > 0; r += 2) {
            const double *ur[2] = {ROW(u, r), ROW(u, r + 1)};
            double *yr[2] = {ROW(y, r), ROW(y, r + 1)};
            double *zr[2] = {has_z ? ROW(z, r) : NULL, has_z ? ROW(z, r + 1) : NULL};
            double yk[2] = {AT1(y0, r), AT1(y0, r + 1)}, zk[2] = {AT1(z0, r), AT1(z0, r + 1)};
            double uk[2] = {ur[0][0], ur[1][0]};
            for (int i = 0; i < 2; i++) {
                yr[i][0] = yk[i];
                if (has_z) zr[i][0] = zk[i];
            }
            for (Py_ssize_t k = 1; k < n_steps; k++) {
                for (int i = 0; i < 2; i++) {
                    const double un = ur[i][k];
                    const double yn = a00 * yk[i] + a01 * zk[i] + h0 * uk[i] + k0 * un;
                    const double zn = a10 * yk[i] + a11 * zk[i] + h1 * uk[i] + k1 * un;
                    yr[i][k] = yn;
                    if (has_z) zr[i][k] = zn;
                    yk[i] = yn;
                    zk[i] = zn;
                    uk[i] = un;
                }
            }
        }
        if (r < n_rows && n_steps > 0) {
            const double *ur = ROW(u, r);
            double *yr = ROW(y, r), *zr = has_z ? ROW(z, r) : NULL;
            double yk = AT1(y0, r), zk = AT1(z0, r), uk = ur[0];
            yr[0] = yk;
            if (zr) zr[0] = zk;
            for (Py_ssize_t k = 1; k < n_steps; k++) {
                const double un = ur[k];
                const double yn = a00 * yk + a01 * zk + h0 * uk + k0 * un;
                const double zn = a10 * yk + a11 * zk + h1 * uk + k1 * un;
                yr[k] = yn;
                if (zr) zr[k] = zn;
                yk = yn;
                zk = zn;
                uk = un;
            }
        }
        if (release) PyEval_RestoreThread(state);
    }
    result = Py_None;
    Py_INCREF(result);
done:
    switch (held) {
    case 8: PyBuffer_Release(&z); /* fall through */
    case 7: PyBuffer_Release(&y); /* fall through */
    case 6: PyBuffer_Release(&u); /* fall through */
    case 5: PyBuffer_Release(&z0); /* fall through */
    case 4: PyBuffer_Release(&y0); /* fall through */
    case 3: PyBuffer_Release(&g1); /* fall through */
    case 2: PyBuffer_Release(&g0); /* fall through */
    case 1: PyBuffer_Release(&phi); /* fall through */
    default: break;
    }
    return result;
}

#if defined(__GNUC__) || defined(__clang__)
#define ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define ALWAYS_INLINE inline
#endif

/* Up to PACKED - 1 dimensions, each kernel's weights and a one fill PACKED numbers
 * (zero padded): the sums are a fixed-length loop the compiler keeps in vector
 * registers. More dimensions take loops of any length. */
#define PACKED 4

/* Largest error, in the exponent, that treating the centres as exactly evenly spaced may
 * add to a kernel's value relative to its neighbours' (the even branch below). */
#define EVEN_EXPONENT_TOLERANCE 1e-13
/* Samples normalised together (after their sums: the divisions pipeline; the scratch
 * stays small however long x is). */
#define NORMALISE_BLOCK 256
/* Samples of the even branch between two evaluations of r and l by exp (each step adds
 * a few roundings to them: at most ~4 RESEED ulps, 3e-14 relative). */
#define RESEED 32

/* The kernels of one call, contiguous. */
typedef struct {
    const double *centre;    /* c_i */
    const double *curvature; /* 1 / (2 sigma_i^2) */
    const double *weight;    /* weight[i * columns + d]: w[i, d], then 1, then zeros */
    double *exponent;        /* scratch, n_kernels */
    Py_ssize_t n_kernels, columns;
    /* the even branch: spacing, exp(-2 a dc^2) and the coefficient tables (see below) */
    double a, dc, inverse_dc, step;
    const double *to_right, *to_left;
    Py_ssize_t reach; /* kernels the tables hold on either side */
} Kernels;

/* One sample's sums over the band first <= i < last: sum_i psi_i w[i, d] into sums[d]
 * for d < columns (column n_dims, of ones, gives sum_i psi_i), relative to one kernel's
 * psi (normalisation divides it out). dims = PACKED is a constant once inlined; dims = 0
 * means kn->columns.
 *
 * m >= 0 (the even branch): evenly spaced centres of one width, x inside their span,
 * m the nearest centre. With d = x - c_m and r = exp(a dc (2 d - dc)), psi_(m+j) / psi_m =
 * r^j q^(j (j - 1) / 2), q = exp(-2 a dc^2) (to the left likewise with
 * l = exp(-a dc (2 d + dc)) = q / r, both given by the caller). The tables hold
 * q^(j (j - 1) / 2) w[m +- j, d] for j <= reach (zero past the ends), so each side of
 * the band is a polynomial in r (l): powers of r, then one multiply-add per kernel.
 * Otherwise (m < 0) one exponential per kernel of [first, last), shifted by the largest
 * exponent (no underflow). */
static ALWAYS_INLINE void
sample_sums(const Kernels *kn, double x, Py_ssize_t first, Py_ssize_t last, Py_ssize_t m,
            double r, double l, const int dims, double *sums)
{
    const Py_ssize_t columns = dims > 0 ? dims : kn->columns;
    const double *w = kn->weight;
    double acc[PACKED];
    for (Py_ssize_t d = 0; d < columns; d++) {
        if (dims > 0) acc[d] = 0.0; else sums[d] = 0.0;
    }
    if (m >= 0) {
        const Py_ssize_t to_right = last - 1 - m, to_left = m - first;
        {
            const Py_ssize_t row = (kn->reach + 1) * columns;
            const double *right = kn->to_right + m * row, *left = kn->to_left + m * row;
            double more[PACKED];
            for (Py_ssize_t d = 0; d < columns; d++) {
                if (dims > 0) more[d] = 0.0;
                else sums[d] = w[m * columns + d];
            }
            double up = r, down = l;
            for (Py_ssize_t j = 1; j <= to_right; j++) {
                for (Py_ssize_t d = 0; d < columns; d++) {
                    if (dims > 0) acc[d] += up * right[j * columns + d];
                    else sums[d] += up * right[j * columns + d];
                }
                up *= r;
            }
            for (Py_ssize_t j = 1; j <= to_left; j++) {
                for (Py_ssize_t d = 0; d < columns; d++) {
                    if (dims > 0) more[d] += down * left[j * columns + d];
                    else sums[d] += down * left[j * columns + d];
                }
                down *= l;
            }
            if (dims > 0) {
                for (int d = 0; d < dims; d++) sums[d] = w[m * dims + d] + acc[d] + more[d];
            }
            return;
        }
    }
    double *e = kn->exponent, largest = -INFINITY;
    for (Py_ssize_t i = first; i < last; i++) {
        const double di = x - kn->centre[i];
        e[i] = -di * di * kn->curvature[i];
        largest = fmax(largest, e[i]);
    }
    for (Py_ssize_t i = first; i < last; i++) {
        const double value = exp(e[i] - largest);
        for (Py_ssize_t d = 0; d < columns; d++) {
            if (dims > 0) acc[d] += value * w[i * columns + d];
            else sums[d] += value * w[i * columns + d];
        }
    }
    if (dims > 0) {
        for (int d = 0; d < dims; d++) sums[d] = acc[d];
    }
}

static PyObject *
kernel_sums(PyObject *self, PyObject *args)
{
    PyObject *o_x, *o_c, *o_s, *o_w, *o_scale, *o_out;
    double band;
    if (!PyArg_ParseTuple(args, "OOOdOOO:kernel_sums", &o_x, &o_c, &o_s, &band, &o_w, &o_scale,
                          &o_out)) {
        return NULL;
    }
    (void)self;
    Py_buffer x, c, s, w, scale, out;
    int held = 0, has_scale = o_scale != Py_None;
    double *work = NULL, *tables = NULL;
    PyObject *result = NULL;
    if (get_buffer(o_x, &x, 1, 0, "x") < 0) goto done;
    held = 1;
    if (get_buffer(o_c, &c, 1, 0, "centres") < 0) goto done;
    held = 2;
    if (get_buffer(o_s, &s, 1, 0, "sigmas") < 0) goto done;
    held = 3;
    if (get_buffer(o_w, &w, 2, 0, "weights") < 0) goto done;
    held = 4;
    if (get_buffer(o_out, &out, 2, 1, "out") < 0) goto done;
    held = 5;
    if (has_scale) {
        if (get_buffer(o_scale, &scale, 1, 0, "scale") < 0) goto done;
        held = 6;
    }
    const Py_ssize_t n = x.shape[0], n_kernels = c.shape[0], n_dims = w.shape[1];
    /* numbers per kernel: the weights, a one (for sum_i psi_i) and zeros to PACKED */
    const Py_ssize_t columns = n_dims + 1 <= PACKED ? PACKED : n_dims + 1;
    if (n_kernels < 1 || s.shape[0] != n_kernels || w.shape[0] != n_kernels ||
        out.shape[0] != n_dims || out.shape[1] != n || (has_scale && scale.shape[0] != n)) {
        PyErr_SetString(PyExc_ValueError, "kernel_sums: arrays of inconsistent shapes");
        goto done;
    }
    /* work, contiguous: the exponents of one sample's band (scratch), the centres, the
     * curvatures, the band limits (n_kernels each), the weights and a column of ones
     * (n_kernels x columns), one sample's sums (columns) and a block's totals */
    work = PyMem_Malloc(sizeof(double) *
                        (size_t)((5 + columns) * n_kernels + columns + NORMALISE_BLOCK));
    if (work == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    {
        double *centre = work + n_kernels, *curvature = work + 2 * n_kernels;
        double *end_by = work + 3 * n_kernels, *begin_by = work + 4 * n_kernels;
        double *weight = work + 5 * n_kernels, *sums = weight + columns * n_kernels;
        double *totals = sums + columns;
        for (Py_ssize_t i = 0; i < n_kernels; i++) {
            const double si = AT1(s, i);
            centre[i] = AT1(c, i);
            curvature[i] = 0.5 / (si * si);
            const double *wi = ROW(w, i);
            for (Py_ssize_t d = 0; d < columns; d++) {
                weight[i * columns + d] = d < n_dims ? wi[d] : d == n_dims ? 1.0 : 0.0;
            }
        }
        /* kernels.band_edges and band_reach: kernel i's band is `band` widths about c_i
         * and at least up to the neighbouring centres, the first one's unbounded below,
         * the last one's above; end_by[i] (begin_by[i]) is where kernel i's band or an
         * earlier (a later) one's ends (begins) */
        for (Py_ssize_t i = 0; i < n_kernels; i++) {
            const double reach = band * AT1(s, i);
            const double right =
                i + 1 < n_kernels ? centre[i] + fmax(reach, centre[i + 1] - centre[i]) : INFINITY;
            end_by[i] = i > 0 ? fmax(end_by[i - 1], right) : right;
        }
        for (Py_ssize_t i = n_kernels - 1; i >= 0; i--) {
            const double reach = band * AT1(s, i);
            const double left =
                i > 0 ? centre[i] - fmax(reach, centre[i] - centre[i - 1]) : -INFINITY;
            begin_by[i] = i + 1 < n_kernels ? fmin(begin_by[i + 1], left) : left;
        }
        Kernels kn = {centre, curvature, weight, work, n_kernels, columns,
                      curvature[0], 0.0, 0.0, 0.0, NULL, NULL, 0};
        const double c0 = centre[0], s0 = AT1(s, 0), a = kn.a;
        const double dc =
            n_kernels > 1 ? (centre[n_kernels - 1] - c0) / (double)(n_kernels - 1) : 0.0;
        /* the even branch (inside the centres' span): every band reaches at most `reach`
         * from its centre, so at most `reach / dc + 1/2` kernels either side of the
         * nearest; its tables take (reach + 1) columns per kernel and side, built only
         * when that costs less than the samples' work */
        const double reach = fmax(band * s0, dc);
        int even = n_kernels > 1 && dc > 0.0 && isfinite(dc) && isfinite(reach);
        if (even) {
            const double allowed = EVEN_EXPONENT_TOLERANCE / (2.0 * a * (reach + dc));
            for (Py_ssize_t i = 0; i < n_kernels && even; i++) {
                if (AT1(s, i) != s0 || !(fabs(centre[i] - (c0 + (double)i * dc)) <= allowed)) {
                    even = 0;
                }
            }
        }
        if (even && reach / dc < 1024.0) {
            kn.reach = (Py_ssize_t)(reach / dc + 0.5) + 1;
            even = n_kernels * (kn.reach + 1) <= 4 * n + 4096;
        } else {
            even = 0;
        }
        if (even) {
            const Py_ssize_t row = (kn.reach + 1) * columns;
            tables = PyMem_Malloc(sizeof(double) * (size_t)(2 * n_kernels * row));
            if (tables == NULL) {
                PyErr_NoMemory();
                goto done;
            }
            kn.dc = dc;
            kn.inverse_dc = 1.0 / dc;
            kn.step = exp(-2.0 * a * dc * dc);
            /* to_right[m][j][d] = q^(j (j - 1) / 2) w[m + j, d], 0 past the last kernel;
             * to_left likewise with w[m - j, d] */
            double *to_right = tables, *to_left = tables + n_kernels * row;
            for (Py_ssize_t m = 0; m < n_kernels; m++) {
                double factor = 1.0, ratio = 1.0;
                for (Py_ssize_t j = 0; j <= kn.reach; j++) {
                    for (Py_ssize_t d = 0; d < columns; d++) {
                        to_right[m * row + j * columns + d] =
                            m + j < n_kernels ? factor * weight[(m + j) * columns + d] : 0.0;
                        to_left[m * row + j * columns + d] =
                            m - j >= 0 ? factor * weight[(m - j) * columns + d] : 0.0;
                    }
                    factor *= ratio; /* q^(j (j + 1) / 2) for the next j */
                    ratio *= kn.step;
                }
            }
            kn.to_right = to_right;
            kn.to_left = to_left;
        }
        int release = n * n_kernels >= RELEASE_GIL_WORK;
        PyThreadState *state = release ? PyEval_SaveThread() : NULL;
        Py_ssize_t first = 0, last = 0; /* the band of the previous sample */
        double previous = -INFINITY;
        /* the even branch's run (see below): its nearest centre (-1: none), the previous
         * sample and its r and l, the step factor rho of the run */
        Py_ssize_t run = -1, since = 0;
        int have_rho = 0;
        double run_x = 0.0, run_r = 0.0, run_l = 0.0, rho = 1.0, inverse_rho = 1.0;
        double rho_exponent = 0.0;
        const double coupling = 2.0 * a * dc;
        /* r l = exp(-2 a dc^2) and both are <= 1, so neither falls below it: far from
         * underflow, r and l keep their precision through the updates */
        const int incremental = even && kn.step > 1e-150;
        for (Py_ssize_t begin = 0; begin < n; begin += NORMALISE_BLOCK) {
            const Py_ssize_t end = n - begin < NORMALISE_BLOCK ? n : begin + NORMALISE_BLOCK;
            for (Py_ssize_t k = begin; k < end; k++) {
                const double xk = AT1(x, k);
                if (!(xk >= previous)) { /* not sorted here: search from the start */
                    first = 0;
                    last = 0;
                }
                previous = xk;
                /* first kernel whose band ends at or after x; one past the last that begins by x */
                while (first < n_kernels && end_by[first] < xk) first++;
                if (last < first) last = first;
                while (last < n_kernels && begin_by[last] <= xk) last++;
                if (last <= first) { /* only for NaN: no kernel */
                    for (Py_ssize_t d = 0; d < n_dims; d++) ROW(out, d)[k] = NAN;
                    totals[k - begin] = NAN;
                    continue;
                }
                /* past the end centres the band's cut is not bounded (a far sample's kernels
                 * fall off slowly relative to each other): there every kernel counts */
                const int inside = xk >= c0 && xk <= centre[n_kernels - 1];
                const Py_ssize_t lo = inside ? first : 0, hi = inside ? last : n_kernels;
                Py_ssize_t m = -1;
                double r = 0.0, l = 0.0;
                if (even && inside) {
                    const double t = (xk - c0) * kn.inverse_dc + 0.5;
                    m = first;
                    if (t >= (double)(last - 1)) {
                        m = last - 1;
                    } else if (t > (double)first) {
                        m = (Py_ssize_t)t; /* the nearest centre (the band holds it) */
                    }
                    if (last - 1 - m > kn.reach || m - first > kn.reach) {
                        m = -1; /* not in the tables (cannot happen for an even layout) */
                    }
                }
                if (m < 0) {
                    run = -1;
                } else {
                    /* along a run of samples with the same nearest centre, r(x') / r(x) =
                     * exp(2 a dc (x' - x)) (l: its inverse): the run's first step sets rho,
                     * later steps differ from it by e (rounding of an even grid), taken to
                     * second order (|e| <= 1e-5: the third is below 2e-16). A new run, an
                     * uneven step, RESEED steps or kernels so narrow that r or l could be
                     * subnormal: r and l by their exponentials. */
                    int fresh = 1;
                    if (m == run && since < RESEED && incremental) {
                        const double exponent = coupling * (xk - run_x);
                        if (!have_rho) {
                            rho = exp(exponent);
                            inverse_rho = 1.0 / rho;
                            rho_exponent = exponent;
                            have_rho = 1;
                            r = run_r * rho;
                            l = run_l * inverse_rho;
                            fresh = 0;
                        } else {
                            const double e = exponent - rho_exponent;
                            if (fabs(e) <= 1e-5) {
                                const double second = 0.5 * e * e;
                                r = run_r * rho * (1.0 + e + second);
                                l = run_l * inverse_rho * (1.0 - e + second);
                                fresh = 0;
                            }
                        }
                    }
                    if (fresh) {
                        const double dm = xk - centre[m];
                        r = exp(a * dc * (2.0 * dm - dc)); /* <= 1 inside the span, as l */
                        l = exp(-a * dc * (2.0 * dm + dc));
                        run = m;
                        have_rho = 0;
                        since = 0;
                    } else {
                        since++;
                    }
                    run_x = xk;
                    run_r = r;
                    run_l = l;
                }
                if (columns == PACKED) { /* a fixed count of sums, kept in registers */
                    sample_sums(&kn, xk, lo, hi, m, r, l, PACKED, sums);
                } else {
                    sample_sums(&kn, xk, lo, hi, m, r, l, 0, sums);
                }
                for (Py_ssize_t d = 0; d < n_dims; d++) ROW(out, d)[k] = sums[d];
                totals[k - begin] = sums[n_dims];
            }
            /* normalisation (Eqs. 5, 10) and the scale, apart: the divisions pipeline */
            for (Py_ssize_t k = begin; k < end; k++) {
                totals[k - begin] = (has_scale ? AT1(scale, k) : 1.0) / totals[k - begin];
            }
            for (Py_ssize_t d = 0; d < n_dims; d++) {
                double *row = ROW(out, d);
                for (Py_ssize_t k = begin; k < end; k++) row[k] *= totals[k - begin];
            }
        }
        if (release) PyEval_RestoreThread(state);
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyMem_Free(tables);
    PyMem_Free(work);
    switch (held) {
    case 6: PyBuffer_Release(&scale); /* fall through */
    case 5: PyBuffer_Release(&out); /* fall through */
    case 4: PyBuffer_Release(&w); /* fall through */
    case 3: PyBuffer_Release(&s); /* fall through */
    case 2: PyBuffer_Release(&c); /* fall through */
    case 1: PyBuffer_Release(&x); /* fall through */
    default: break;
    }
    return result;
}

static PyMethodDef methods[] = {
    {"recurrence", recurrence, METH_VARARGS,
     "recurrence(phi, g0, g1, y0, z0, u, y, z): x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1] "
     "along every row of u (n_rows, n_steps); writes y and z (None: positions only)."},
    {"kernel_sums", kernel_sums, METH_VARARGS,
     "kernel_sums(x, centres, sigmas, band, weights, scale, out): scale * sum_i psi_i w_i / "
     "sum_j psi_j over each sample's band (band widths) into out (n_dims, n)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_compiled",
    "Compiled twins of dmpjoin's recurrence and banded kernel sums (see engine, kernels).", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC
PyInit__compiled(void)
{
    return PyModule_Create(&module);
}
