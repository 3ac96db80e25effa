/* Plain C reference cell list for the benchmark (not part of uavswarm): net repulsion
 *   F_i = sum_{j != i, d_ij <= d0} eta(d_ij) (1/d_ij - 1/d0) / d_ij^3 (p_i - p_j)
 * of one 2-D swarm, eta piecewise affine (eta = a[k] + b[k] d on (edges[k-1], edges[k]]).
 * Textbook layout: cells of side d0 over the bounding box, counting sort of the UAVs by cell
 * (positions copied in cell order), every UAV scans the 3 x 3 neighbouring cells; OpenMP over
 * UAVs, each writes only its own force (no atomics).  Build: gcc -O3 -march=native -fopenmp. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

void repulsion_celllist(const double *p, long n, const double *edges, const double *a,
                        const double *b, long m, double *out)
{
    const double d0 = edges[m - 1], d02 = d0 * d0, inv_d0 = 1.0 / d0;
    double lox = INFINITY, loy = INFINITY, hix = -INFINITY, hiy = -INFINITY;
    for (long i = 0; i < n; i++) {
        lox = fmin(lox, p[2 * i]); hix = fmax(hix, p[2 * i]);
        loy = fmin(loy, p[2 * i + 1]); hiy = fmax(hiy, p[2 * i + 1]);
    }
    const double h = d0 * (1.0 + 1e-9);
    const long nx = (long)((hix - lox) / h) + 1, ny = (long)((hiy - loy) / h) + 1;
    long *cell = malloc(n * sizeof(long)), *start = calloc(nx * ny + 1, sizeof(long));
    long *order = malloc(n * sizeof(long));
    double *xs = malloc(n * sizeof(double)), *ys = malloc(n * sizeof(double));
    double *fx = malloc(n * sizeof(double)), *fy = malloc(n * sizeof(double));
    for (long i = 0; i < n; i++) {
        long cx = (long)((p[2 * i] - lox) / h), cy = (long)((p[2 * i + 1] - loy) / h);
        cell[i] = cx * ny + cy;
        start[cell[i] + 1]++;
    }
    for (long c = 0; c < nx * ny; c++) start[c + 1] += start[c];
    long *fill = malloc((nx * ny) * sizeof(long));
    memcpy(fill, start, (nx * ny) * sizeof(long));
    for (long i = 0; i < n; i++) {
        long s = fill[cell[i]]++;
        order[s] = i; xs[s] = p[2 * i]; ys[s] = p[2 * i + 1];
    }
    #pragma omp parallel for schedule(static)
    for (long s = 0; s < n; s++) {
        const double xi = xs[s], yi = ys[s];
        const long cx = (long)((xi - lox) / h), cy = (long)((yi - loy) / h);
        double ax = 0.0, ay = 0.0;
        for (long gx = cx - 1; gx <= cx + 1; gx++) {
            if (gx < 0 || gx >= nx) continue;
            for (long gy = cy - 1; gy <= cy + 1; gy++) {
                if (gy < 0 || gy >= ny) continue;
                const long c = gx * ny + gy;
                for (long t = start[c]; t < start[c + 1]; t++) {
                    const double dx = xi - xs[t], dy = yi - ys[t];
                    const double d2 = dx * dx + dy * dy;
                    if (d2 > d02 || t == s) continue;
                    const double d = sqrt(d2);
                    long k = 0;
                    while (k < m && edges[k] < d) k++;
                    const double eta = a[k] + b[k] * d, inv = 1.0 / d;
                    const double w = eta * (inv - inv_d0) * (inv * inv * inv);
                    ax += w * dx; ay += w * dy;
                }
            }
        }
        fx[s] = ax; fy[s] = ay;
    }
    for (long s = 0; s < n; s++) { out[2 * order[s]] = fx[s]; out[2 * order[s] + 1] = fy[s]; }
    free(cell); free(start); free(order); free(fill); free(xs); free(ys); free(fx); free(fy);
}
