/* The floor of a one-ended band solve, for bench/bench_catenary.py only: L D L^T of a symmetric
 * band matrix of half-bandwidth 5 (row band storage ab[i*6 + k] = A(i, i+k)), then the forward
 * and backward sweeps with each row's neighbouring term added last, so that every row depends
 * on the previous one through one multiply-add. Plain C, compiled by the bench (gcc -O2). */
#define BW 5

void floor_factor(int n, const double *ab, double *L, double *dinv)
{
    double wq[BW];
    for (int i = 0; i < n; ++i) {
        int q0 = i - BW < 0 ? 0 : i - BW;
        double d = ab[i * (BW + 1)];
        for (int p = q0; p < i; ++p) {
            double a = ab[p * (BW + 1) + (i - p)];
            for (int q = q0; q < p; ++q)
                a -= wq[q - q0] * L[p * BW + (p - q - 1)];
            wq[p - q0] = a;
        }
        for (int k = 0; k < BW; ++k)
            L[i * BW + k] = 0.0;
        for (int p = q0; p < i; ++p) {
            double l = wq[p - q0] * dinv[p];
            L[i * BW + (i - p - 1)] = l;
            d -= l * wq[p - q0];
        }
        dinv[i] = 1.0 / d;
    }
}

void floor_solve(int n, const double *L, const double *dinv, double *x)
{
    int i, k;
    for (i = 0; i < n && i < BW; ++i)            /* the first rows: fewer terms */
        for (k = 1; k <= i; ++k)
            x[i] -= L[i * BW + k - 1] * x[i - k];
    for (; i < n; ++i) {
        const double *l = L + i * BW;
        double s = x[i] - (l[4] * x[i - 5] + l[3] * x[i - 4] + l[2] * x[i - 3] + l[1] * x[i - 2]);
        x[i] = s - l[0] * x[i - 1];
    }
    for (i = n - 1; i >= 0 && i >= n - BW; --i) {   /* the last rows */
        double s = x[i] * dinv[i];
        for (k = 1; i + k < n; ++k)
            s -= L[(i + k) * BW + k - 1] * x[i + k];
        x[i] = s;
    }
    for (; i >= 0; --i) {
        const double *l = L + i * BW;
        double s = x[i] * dinv[i] - (l[29] * x[i + 5] + l[23] * x[i + 4] + l[17] * x[i + 3]
                                     + l[11] * x[i + 2]);
        x[i] = s - l[5] * x[i + 1];
    }
}
