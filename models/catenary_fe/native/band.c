/* Symmetric band matrices of half-bandwidth BW: twisted (two-ended) LDL^T factorisation, solve,
 * products. The factor's layout: band.h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "cat_internal.h"
#include "band.h"

#if defined(__clang__)            /* no fused multiply-add: the same bits on every path */
#pragma STDC FP_CONTRACT OFF
#endif

int band_factor_alloc(band_factor *f, int n)
{
    f->n = n;
    f->L = calloc(band_factor_size(n), sizeof(double));
    f->dinv = calloc((size_t)n, sizeof(double));
    return (f->L && f->dinv) ? 0 : -1;
}

void band_factor_free(band_factor *f)
{
    free(f->L);
    free(f->dinv);
    f->L = f->dinv = NULL;
}

#define AB(i, j) ab[(size_t)(i) * BS + ((j) - (i))]    /* A(i, j), i <= j <= i + BW */

/* The sweeps' packed coefficients (band.h) from the row storage. */
static void pack_pairs(band_factor *f)
{
    const int n = f->n, m = band_twist(n), t = m + band_mid(n);
    const double *L = f->L, *Um = L + (size_t)n * BW;
    double *F = f->L + band_pair_offset(n), *Dp = F + 10 * (size_t)m, *Bt = Dp + 2 * (size_t)m;
    int j, k, j0 = m - BW > 0 ? m - BW : 0;
    for (j = 0; j < m; ++j) {
        int ib = n - 1 - j;
        for (k = 0; k < BW; ++k) {
            F[(size_t)j * 10 + 2 * k] = L[(size_t)j * BW + k];
            F[(size_t)j * 10 + 2 * k + 1] = L[(size_t)ib * BW + k];
            if (j >= j0) {
                int p = ib - 1 - k;                    /* U(p, ib): row p (twist rows: Um) */
                Bt[(size_t)(j - j0) * 10 + 2 * k] = L[(size_t)(j + 1 + k) * BW + k];
                Bt[(size_t)(j - j0) * 10 + 2 * k + 1] = p >= t ? L[(size_t)p * BW + k]
                                                              : Um[(p - m) * BW + k];
            }
        }
        Dp[2 * j] = f->dinv[j];
        Dp[2 * j + 1] = f->dinv[ib];
    }
}

/* A = P D P^T twisted (band.h): the top rows by L D L^T from the first row (Golub & Van Loan,
 * alg. 4.1.2 restricted to the band), the bottom rows by U D U^T from the last row (the same
 * recurrence mirrored), the twist rows' Schur complement S = A22 - L21 D1 L21^T - U23 D3 U23^T
 * by a dense L D L^T. ab: row band storage. Returns 0, or 1 + a row where a pivot is not
 * positive. */
int band_factorise(band_factor *f, const double *ab)
{
    const int n = f->n, m = band_twist(n), w = band_mid(n), t = m + w;
    double *L = f->L, *d = f->dinv;   /* d holds D first, inverted at the end */
    double *Um = L + (size_t)n * BW, *Sl = Um + BW * BW;
    double wq[BW + 1], S[BW][BW];
    int i, p, q, r, s;
    memset(L, 0, sizeof(double) * band_factor_size(n));
    for (i = 0; i < t; ++i) {                          /* top rows; twist rows' columns < m */
        int q0 = i - BW < 0 ? 0 : i - BW, pe = i < m ? i : m;
        double di = AB(i, i);
        for (p = q0; p < pe; ++p) {
            /* L(i,p) D(p) = A(p,i) - sum_{q<p} L(i,q) D(q) L(p,q) */
            double a = AB(p, i);
            for (q = q0; q < p; ++q)
                a -= wq[q - q0] * L[(size_t)p * BW + (p - q - 1)];
            wq[p - q0] = a;
        }
        for (p = q0; p < pe; ++p) {
            double l = wq[p - q0] / d[p];
            L[(size_t)i * BW + (i - p - 1)] = l;
            di -= l * wq[p - q0];
        }
        if (i < m) {
            if (!(di > 0.0))
                return i + 1;
            d[i] = di;
        }
    }
    for (i = n - 1; i >= m; --i) {                     /* bottom rows; twist rows' columns >= t */
        int q1 = i + BW > n - 1 ? n - 1 : i + BW, pe = i < t ? t - 1 : i;
        double di = AB(i, i);
        for (p = q1; p > pe; --p) {
            /* U(i,p) D(p) = A(i,p) - sum_{q>p} U(i,q) D(q) U(p,q) */
            double a = AB(i, p);
            for (q = q1; q > p; --q)
                a -= wq[q1 - q] * L[(size_t)p * BW + (q - p - 1)];
            wq[q1 - p] = a;
        }
        for (p = q1; p > pe; --p) {
            double u = wq[q1 - p] / d[p];
            if (i >= t)
                L[(size_t)i * BW + (p - i - 1)] = u;
            else
                Um[(i - m) * BW + (p - i - 1)] = u;
            di -= u * wq[q1 - p];
        }
        if (i >= t) {
            if (!(di > 0.0))
                return i + 1;
            d[i] = di;
        }
    }
    for (r = 0; r < w; ++r)                            /* S = A22 - L21 D1 L21^T - U23 D3 U23^T */
        for (s = 0; s <= r; ++s) {
            int ir = m + r, is = m + s;
            double a = AB(is, ir);
            for (p = ir - BW > 0 ? ir - BW : 0; p < m; ++p)
                a -= L[(size_t)ir * BW + (ir - p - 1)] * d[p] * L[(size_t)is * BW + (is - p - 1)];
            for (p = t; p <= is + BW && p < n; ++p)
                a -= Um[r * BW + (p - ir - 1)] * d[p] * Um[s * BW + (p - is - 1)];
            S[r][s] = a;
        }
    for (r = 0; r < w; ++r) {                          /* S = Ls Ds Ls^T (dense) */
        double di = S[r][r];
        for (s = 0; s < r; ++s) {
            double a = S[r][s];
            for (q = 0; q < s; ++q)
                a -= Sl[r * BW + q] * d[m + q] * Sl[s * BW + q];
            Sl[r * BW + s] = a / d[m + s];
        }
        for (q = 0; q < r; ++q)
            di -= Sl[r * BW + q] * Sl[r * BW + q] * d[m + q];
        if (!(di > 0.0))
            return m + r + 1;
        d[m + r] = di;
    }
    for (i = 0; i < n; ++i)
        d[i] = 1.0 / d[i];
    pack_pairs(f);
    return 0;
}

/* One row of the bottom forward sweep, rows i+1 .. n-1 known (its first rows). */
static double bot_fwd_generic(const double *L, const double *x, int i, int n)
{
    double s = x[i];
    int k;
    for (k = BW; k >= 2; --k)
        if (i + k < n)
            s -= L[(size_t)i * BW + k - 1] * x[i + k];
    if (i + 1 < n)
        s -= L[(size_t)i * BW] * x[i + 1];
    return s;
}

/* The twist rows of the forward sweep: y_t = x_t - L21 y_top - U23 y_bottom. */
void band_forward_twist(const band_factor *f, double *x)
{
    const int n = f->n, m = band_twist(n), w = band_mid(n), t = m + w;
    const double *L = f->L, *Um = L + (size_t)n * BW;
    int q, k;
    for (q = 0; q < w; ++q) {
        int i = m + q;
        double s = x[i];
        for (k = BW; k >= 1; --k)
            if (i - k >= 0 && i - k < m)
                s -= L[(size_t)i * BW + k - 1] * x[i - k];
        for (k = BW; k >= 1; --k)
            if (i + k >= t && i + k < n)
                s -= Um[q * BW + k - 1] * x[i + k];
        x[i] = s;
    }
}

/* r - (c4 a5 + c3 a4 + c2 a3 + c1 a2) - c0 a1 for both recurrences at once: the term of the
 * neighbouring row last, so each row depends on the previous one through one multiply-add. */
#define PD2_ROW5(r, c0, c1, c2, c3, c4, a1, a2, a3, a4, a5)                                    \
    PD2_SUB(PD2_SUB((r), PD2_ADD(PD2_ADD(PD2_ADD(PD2_MUL(pd2_load(c4), (a5)),                 \
                                                 PD2_MUL(pd2_load(c3), (a4))),                 \
                                         PD2_MUL(pd2_load(c2), (a3))),                         \
                                 PD2_MUL(pd2_load(c1), (a2)))),                                \
            PD2_MUL(pd2_load(c0), (a1)))
#define PD2_ROW(r, c, a1, a2, a3, a4, a5)                                                      \
    PD2_ROW5(r, (c), (c) + 2, (c) + 4, (c) + 6, (c) + 8, a1, a2, a3, a4, a5)

/* Forward sweep y = P^-1 b (y may be b): the top rows from the first and the bottom rows from
 * the last side by side (pairs j: rows j and n-1-j), the bottom's extra row, the twist rows. The
 * last BW values of both recurrences stay in registers. */
void band_forward_from(const band_factor *f, const double *b, double *y)
{
    const int n = f->n, m = band_twist(n), w = band_mid(n), t = m + w;
    const double *F = f->L + band_pair_offset(n);
    pd2 a1 = pd2_set(0.0, 0.0), a2 = a1, a3 = a1, a4 = a1, a5 = a1;
    int j, q;
    for (j = 0; j < m; ++j) {
        pd2 r = PD2_ROW(pd2_set(b[j], b[n - 1 - j]), F + (size_t)j * 10, a1, a2, a3, a4, a5);
        a5 = a4;
        a4 = a3;
        a3 = a2;
        a2 = a1;
        a1 = r;
        y[j] = PD2_LO(r);
        y[n - 1 - j] = PD2_HI(r);
    }
    if (n - t > m) {                                   /* the bottom's extra row, t */
        y[t] = b[t];
        y[t] = bot_fwd_generic(f->L, y, t, n);
    }
    for (q = 0; q < w; ++q)
        y[m + q] = b[m + q];
    band_forward_twist(f, y);
}

/* Forward sweep P y = x in place (rows before ``first`` are zero: the sweep starts at the first
 * row whatever ``first``, the zeros cost only their rows). */
void band_forward(const band_factor *f, double *x, int first)
{
    (void)first;
    band_forward_from(f, x, x);
}

/* The twist block: x_t <- Ls^-T Ds^-1 Ls^-1 x_t. */
static void twist_solve(const band_factor *f, double *x)
{
    const int n = f->n, m = band_twist(n), w = band_mid(n);
    const double *Sl = f->L + (size_t)n * BW + BW * BW, *di = f->dinv;
    double *z = x + m;
    int q, p;
    for (q = 1; q < w; ++q)
        for (p = 0; p < q; ++p)
            z[q] -= Sl[q * BW + p] * z[p];
    for (q = 0; q < w; ++q)
        z[q] *= di[m + q];
    for (q = w - 2; q >= 0; --q)
        for (p = w - 1; p > q; --p)
            z[q] -= Sl[p * BW + q] * z[p];
}

/* U(i-k, i) x_{i-k} summed over k for bottom row i (generic: the first BW rows below the
 * twist, whose U(i-k, i) of twist rows are in Um), the term k = 1 last. */
static double bot_back_generic(const double *L, const double *Um, const double *x, int i,
                               int m, int t, double s)
{
    int k;
    for (k = BW; k >= 1; --k) {
        int p = i - k;
        if (p >= t)
            s -= L[(size_t)p * BW + k - 1] * x[p];
        else if (p >= m)
            s -= Um[(p - m) * BW + k - 1] * x[p];
    }
    return s;
}

/* Backward sweep with the scaling: x <- P^-T D^-1 x in place: the twist block first, the
 * bottom's extra row, then the top rows up and the bottom rows down side by side (pairs j from
 * m-1 down to 0). */
void band_backward(const band_factor *f, double *x)
{
    const int n = f->n, m = band_twist(n), t = m + band_mid(n);
    const double *L = f->L, *Um = L + (size_t)n * BW, *di = f->dinv;
    const double *F = f->L + band_pair_offset(n), *Dp = F + 10 * (size_t)m;
    const double *Bt = Dp + 2 * (size_t)m;
    pd2 a1, a2, a3, a4, a5;
    int j, j0 = m - BW > 0 ? m - BW : 0;
    twist_solve(f, x);
    if (n - t > m)
        x[t] = bot_back_generic(L, Um, x, t, m, t, x[t] * di[t]);
    if (m > 0) {
        a1 = pd2_set(x[m], x[n - 1 - m]);
        a2 = pd2_set(x[m + 1], x[n - 2 - m]);
        a3 = pd2_set(x[m + 2], x[n - 3 - m]);
        a4 = pd2_set(x[m + 3], x[n - 4 - m]);
        a5 = pd2_set(x[m + 4], x[n - 5 - m]);
        for (j = m - 1; j >= 0; --j) {
            pd2 xd = PD2_MUL(pd2_set(x[j], x[n - 1 - j]), pd2_load(Dp + 2 * (size_t)j));
            const double *c = F + (size_t)j * 10;      /* (L(j+1+k, j), U(.., n-1-j)) */
            pd2 r = j >= j0 ? PD2_ROW(xd, Bt + (size_t)(j - j0) * 10, a1, a2, a3, a4, a5)
                            : PD2_ROW5(xd, c + 10, c + 22, c + 34, c + 46, c + 58,
                                       a1, a2, a3, a4, a5);
            a5 = a4;
            a4 = a3;
            a3 = a2;
            a2 = a1;
            a1 = r;
            x[j] = PD2_LO(r);
            x[n - 1 - j] = PD2_HI(r);
        }
    }
}

/* x <- A^-1 x = P^-T D^-1 P^-1 x (rows before ``first`` of x are zero). */
void band_solve_from(const band_factor *f, double *x, int first)
{
    band_forward(f, x, first);
    band_backward(f, x);
}

void band_solve(const band_factor *f, double *x)
{
    band_solve_from(f, x, 0);
}

/* Full rows Arow[i*(2BW+1) + (j-i+BW)] of a symmetric row band matrix. */
void band_to_rows(int n, const double *ab, double *Arow)
{
    int i, k;
    memset(Arow, 0, sizeof(double) * (size_t)n * (2 * BW + 1));
    for (i = 0; i < n; ++i)
        for (k = 0; k <= BW && i + k < n; ++k) {
            double a = ab[(size_t)i * BS + k];
            Arow[(size_t)i * (2 * BW + 1) + BW + k] = a;
            Arow[(size_t)(i + k) * (2 * BW + 1) + BW - k] = a;
        }
}

/* y = A x with A in full rows (one pass, 11 products per row). */
void band_matvec_rows(int n, const double *Arow, const double *x, double *y)
{
    const int w = 2 * BW + 1;
    int i, k;
    for (i = 0; i < n && i < BW; ++i) {
        double s = 0.0;
        for (k = -BW; k <= BW; ++k)
            if (i + k >= 0 && i + k < n)
                s += Arow[(size_t)i * w + BW + k] * x[i + k];
        y[i] = s;
    }
    for (; i < n - BW; ++i) {
        const double *a = Arow + (size_t)i * w;
        const double *xx = x + i - BW;
        y[i] = ((a[0] * xx[0] + a[1] * xx[1]) + (a[2] * xx[2] + a[3] * xx[3]))
             + ((a[4] * xx[4] + a[5] * xx[5]) + (a[6] * xx[6] + a[7] * xx[7]))
             + ((a[8] * xx[8] + a[9] * xx[9]) + a[10] * xx[10]);
    }
    for (; i < n; ++i) {
        double s = 0.0;
        if (i < BW)
            continue;
        for (k = -BW; k <= BW; ++k)
            if (i + k < n)
                s += Arow[(size_t)i * w + BW + k] * x[i + k];
        y[i] = s;
    }
}

/* y = A x from the row band storage of a symmetric matrix. */
void band_matvec_sym(int n, const double *ab, const double *x, double *y)
{
    int i, k;
    for (i = 0; i < n; ++i)
        y[i] = 0.0;
    for (i = 0; i < n; ++i) {
        y[i] += ab[(size_t)i * BS] * x[i];
        for (k = 1; k <= BW && i + k < n; ++k) {
            double a = ab[(size_t)i * BS + k];
            y[i] += a * x[i + k];
            y[i + k] += a * x[i];
        }
    }
}


/* x <- A^-1 x for a right-hand side that is zero outside [i0, i0 + BW]: the sweeps stop where
 * BW consecutive rows have fallen below ``cut`` times the largest value so far (K_eff^-1
 * columns decay exponentially away from their DOF), so the cost follows the column's extent,
 * not n. With the twisted factor (band.h) a column far from the twist stays on its side: its
 * forward sweep fades before the twist rows, which then stay zero; otherwise the twist block is
 * solved and the backward sweeps run from it to both sides. x must be zero outside
 * [i0, i0 + BW] on entry; on return it is zero outside [lo, hi). */
void band_solve_local(const band_factor *f, double *x, int i0, double cut, int *lo, int *hi)
{
    const int n = f->n, m = band_twist(n), w = band_mid(n), t = m + w;
    const double *L = f->L, *Um = L + (size_t)n * BW, *di = f->dinv;
    const int b = i0 + BW + 1 < n ? i0 + BW + 1 : n;   /* right-hand side on [i0, b) */
    int i, k, quiet, tend = i0, bstart = b, twist = i0 < t && b > m;
    int top_lo = n, top_hi = -1, bot_lo = n, bot_hi = -1;
    double peak;
    if (i0 < m) {                                      /* top forward from i0 */
        peak = 0.0;
        quiet = 0;
        for (i = i0; i < m; ++i) {
            double s = x[i];
            for (k = BW; k >= 1; --k)
                if (i - k >= i0)
                    s -= L[(size_t)i * BW + k - 1] * x[i - k];
            x[i] = s;
            if (fabs(s) > peak)
                peak = fabs(s);
            quiet = (i > i0 + BW && fabs(s) <= cut * peak) ? quiet + 1 : 0;
            if (quiet >= BW) {
                ++i;
                break;
            }
        }
        tend = i;
        if (tend >= m)
            twist = 1;
    }
    if (b - 1 >= t) {                                  /* bottom forward from b - 1 */
        int top = b - 1;
        peak = 0.0;
        quiet = 0;
        for (i = top; i >= t; --i) {
            double s = x[i];
            for (k = BW; k >= 1; --k)
                if (i + k <= top)
                    s -= L[(size_t)i * BW + k - 1] * x[i + k];
            x[i] = s;
            if (fabs(s) > peak)
                peak = fabs(s);
            quiet = (i < i0 && fabs(s) <= cut * peak) ? quiet + 1 : 0;
            if (quiet >= BW) {
                --i;
                break;
            }
        }
        bstart = i + 1;
        if (bstart <= t)
            twist = 1;
    }
    if (twist) {                                       /* the twist rows couple both sides */
        band_forward_twist(f, x);
        twist_solve(f, x);
    }
    for (i = i0; i < tend; ++i)                        /* D^-1 y on the sides' computed rows */
        x[i] *= di[i];
    for (i = bstart; i < b; ++i)
        x[i] *= di[i];
    /* top backward: from the twist rows if they are nonzero, else from the forward's end */
    if (i0 < m || twist) {
        int start = twist ? m - 1 : tend - 1;
        peak = 0.0;
        quiet = 0;
        for (i = start; i >= 0; --i) {
            double s = (i >= i0 && i < tend) ? x[i] : 0.0;
            for (k = BW; k >= 1; --k)
                s -= L[(size_t)(i + k) * BW + k - 1] * x[i + k];
            x[i] = s;
            if (fabs(s) > peak)
                peak = fabs(s);
            quiet = (i < i0 && fabs(s) <= cut * peak) ? quiet + 1 : 0;
            if (quiet >= BW)
                break;
        }
        top_lo = i < 0 ? 0 : i;
        top_hi = start + 1;
    }
    if (b - 1 >= t || twist) {                         /* bottom backward, mirrored */
        int start = twist ? t : bstart;
        peak = 0.0;
        quiet = 0;
        for (i = start; i < n; ++i) {
            double s = (i >= bstart && i < b) ? x[i] : 0.0;
            s = bot_back_generic(L, Um, x, i, m, t, s);
            x[i] = s;
            if (fabs(s) > peak)
                peak = fabs(s);
            quiet = (i >= b && fabs(s) <= cut * peak) ? quiet + 1 : 0;
            if (quiet >= BW) {
                ++i;
                break;
            }
        }
        bot_lo = start;
        bot_hi = i > n ? n : i;
    }
    *lo = top_lo;
    *hi = bot_hi;
    if (twist) {
        if (*lo > m)
            *lo = m;
        if (*hi < t)
            *hi = t;
    }
    if (top_hi < 0)                                    /* no top part */
        *lo = twist ? m : bot_lo;
    if (bot_hi < 0)
        *hi = twist ? t : top_hi;
}
