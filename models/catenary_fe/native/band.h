/* Layout of the twisted band factor (band.c; private to the catenary core).
 *
 * A = P D P^T with P unit "twisted" triangular, for a symmetric band matrix of half-bandwidth BW
 * and n rows split at the twist m = band_twist(n):
 *   top    rows [0, m)        factorised from the first row down:  L(i, i-k), k = 1..BW;
 *   twist  rows [m, t)        t = m + band_mid(n): the Schur complement S of both ends (dense
 *                             w x w, w = band_mid(n) <= BW), factorised S = Ls Ds Ls^T;
 *   bottom rows [t, n)        factorised from the last row up:     U(i, i+k), k = 1..BW.
 * Top and bottom do not couple (t - (m - 1) > BW), so each sweep of a solve runs two independent
 * recurrences of about n/2 rows side by side instead of one of n rows: the dependent chain is
 * halved (the recurrence is latency-bound). Storage in band_factor.L (n*BW + BAND_TAIL):
 *   L[i*BW + k-1] = L(i, i-k)   rows i < t (twist rows: only columns below m, else 0)
 *   L[i*BW + k-1] = U(i, i+k)   rows i >= t
 *   Um = L + n*BW: Um[q*BW + k-1] = U(m+q, m+q+k)   (twist rows' columns >= t, else 0)
 *   Sl = Um + BW*BW: Sl[q*BW + p] = Ls(q, p), p < q
 *   dinv[i] = 1 / D(i) (twist rows: 1 / Ds(i - m)).
 * and, for the sweeps, the same coefficients packed by pairs j = 0 .. m-1 of (top row j, bottom
 * row n-1-j), two doubles per coefficient (one vector load), at band_pairs(n) = L + band_pair_
 * offset(n):
 *   F[j*10 + 2k + {0,1}]  forward:  L(j, j-1-k), U(n-1-j, n-k-j)          k = 0..BW-1
 *   Dp[2j + {0,1}]        dinv[j], dinv[n-1-j]
 *   Bt[(j-j0)*10 + 2k + {0,1}]  backward, the pairs j >= j0 = max(0, m - BW) next to the twist:
 *                         L(j+1+k, j), U(n-2-j-k, n-1-j)
 * (F at 0, Dp at 10 m, Bt at 12 m). The backward sweep's other coefficients are the forward's:
 * (L(j+1+k, j), U(n-2-j-k, n-1-j)) = F[(j+1+k)*10 + 2k + {0,1}], read in place (the factor is
 * read once per sweep, and the step's working set stays in the core's L2 cache). When the bottom
 * has one row more than the top (n - BW odd) that row, t, is swept alone. */
#ifndef PCOSIM_BAND_H
#define PCOSIM_BAND_H

#include <string.h>

#define BAND_TAIL (2 * BW * BW)

static inline int band_twist(int n) { return n > BW ? (n - BW) / 2 : 0; }
static inline int band_mid(int n) { return n > BW ? BW : n; }
/* offset of the packed pairs in L (even: 16-byte aligned), and the doubles L holds */
static inline size_t band_pair_offset(int n) { return ((size_t)n * BW + BAND_TAIL + 1) & ~(size_t)1; }
static inline size_t band_factor_size(int n)
{
    return band_pair_offset(n) + 12 * (size_t)band_twist(n) + 10 * BW;
}

/* The twist rows of the forward sweep, after the top and bottom rows: y_t = x_t - L21 y_top -
 * U23 y_bottom (band_forward ends with it; a fused forward sweep calls it the same way). */
void band_forward_twist(const band_factor *f, double *x);
/* y = P^-1 b (forward sweep; y may be b). */
void band_forward_from(const band_factor *f, const double *b, double *y);

/* Two doubles (the two recurrences of a sweep, or two neighbouring rows), with the same IEEE
 * operations lane by lane as scalar code: a vector of the compiler's where it has them (gcc,
 * clang), else a pair (the same bits either way). */
#if defined(__GNUC__) || defined(__clang__)
typedef double pd2 __attribute__((vector_size(16)));
static inline pd2 pd2_set(double a, double b) { pd2 v = {a, b}; return v; }
static inline pd2 pd2_load(const double *p) { pd2 v; memcpy(&v, p, sizeof v); return v; }
static inline void pd2_store(double *p, pd2 v) { memcpy(p, &v, sizeof v); }
#define PD2_MUL(a, b) ((a) * (b))
#define PD2_ADD(a, b) ((a) + (b))
#define PD2_SUB(a, b) ((a) - (b))
#define PD2_LO(v) ((v)[0])
#define PD2_HI(v) ((v)[1])
#if defined(__clang__)
#define PD2_SWAP(v) __builtin_shufflevector((v), (v), 1, 0)
#else
#define PD2_SWAP(v) __builtin_shuffle((v), (__attribute__((vector_size(16))) long long){1, 0})
#endif
#else
typedef struct { double lo, hi; } pd2;
static inline pd2 pd2_set(double a, double b) { pd2 v; v.lo = a; v.hi = b; return v; }
static inline pd2 pd2_load(const double *p) { return pd2_set(p[0], p[1]); }
static inline void pd2_store(double *p, pd2 v) { p[0] = v.lo; p[1] = v.hi; }
static inline pd2 pd2_mul(pd2 a, pd2 b) { return pd2_set(a.lo * b.lo, a.hi * b.hi); }
static inline pd2 pd2_add(pd2 a, pd2 b) { return pd2_set(a.lo + b.lo, a.hi + b.hi); }
static inline pd2 pd2_sub(pd2 a, pd2 b) { return pd2_set(a.lo - b.lo, a.hi - b.hi); }
#define PD2_MUL(a, b) pd2_mul(a, b)
#define PD2_ADD(a, b) pd2_add(a, b)
#define PD2_SUB(a, b) pd2_sub(a, b)
#define PD2_LO(v) ((v).lo)
#define PD2_HI(v) ((v).hi)
#define PD2_SWAP(v) pd2_set((v).hi, (v).lo)
#endif

#endif
