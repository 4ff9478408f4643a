/* The Galerkin equations of a vibrating scale beam and their integration, in C.
 *
 * This is ordinary code: no formula of the model is written here.  The moment and
 * energy terms are the generated array loops of scalebeam.c (or of a scene's law),
 * reached through function pointers with their arguments bound by name on the Python
 * side (scalebeam_sym.numerics.compiled.modal); what is here is the arithmetic of
 * scalebeam_sym.numerics.vibration (engagement roots, span panels cut at them,
 * Gauss-Kronrod 15 with its G7 estimate, modal sums, dissipated power) and the
 * integrator of scalebeam_sym.loads.ringdown (DOP853 with dense output, events at the
 * extrema of mid-span psi, restarts at the switches where the force has a kink, a
 * terminal event at a bound of the terms' domain).  The Dormand-Prince 8(5,3) tableau
 * is handed in from scipy's, so both paths use one set of coefficients, and the step
 * control and event location follow scipy's solve_ivp, so the two paths agree to the
 * tolerance (tests hold them to it).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define SB_MAXARGS 24
#define SB_STAGES 12
#define SB_STAGES_EXT 16
#define SB_DENSE 7
#define SB_EPS 2.220446049250313e-16
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

enum { SB_END = 0, SB_DOMAIN = 1, SB_SMALL_STEP = 2, SB_BUDGET = 3, SB_ABORTED = 4,
       SB_EVENTS_FULL = 5, SB_NO_MEMORY = 6, SB_STUCK = 7 };

/* a run that comes to rest this many times in a row within SB_STICK_SPAN of tau (a
 * thousandth of a period) is held at rest by its film's yield stress: the velocity
 * returns to zero at once after each restart, and integrating on would take ever
 * shorter segments (a Zeno sequence) */
#define SB_STICK_RESTARTS 50
#define SB_STICK_SPAN 6.283185307179586e-3

/* one generated array loop: argument i is psi (-1), the rate psidot (-2) or the shared
 * parameter pars[src[i]] (stride 0) */
typedef struct {
    void *fn;
    int nargs;
    int src[SB_MAXARGS];
} sb_call;

typedef struct {
    sb_call moment, energy;
    int engaged_only, dissipated, clipped, stored;
} sb_term;

typedef struct {
    int modes, panels, engaged, clip, nterms, harmonics, progress_every, forced, rest_kink;
    double omega_n, psi_e, clip_lo, clip_hi, dom_lo, dom_hi, force, ratio, k1;
    const double *k, *c, *s_mid, *pars;
    const sb_term *terms;
} sb_modal;

typedef struct {
    const double *A, *B, *C, *E3, *E5, *D;
} sb_tableau;

typedef int (*sb_callback)(double tau);

/* ------------------------------------------------------------------ workspace */
typedef struct {
    const sb_modal *md;
    int m, ny;
    /* the slow event's velocity: mid-span psi' this small is at rest to the integrator */
    double v_tol;
    long nmax, ngrid;
    /* the current layout's nodes: positions, K15 and G7 weights, sin(k pi xi) */
    long n;
    double *xi, *wk, *wg, *S;
    /* the uncut layout, kept */
    long plain_n;
    double *p_xi, *p_wk, *p_wg, *p_S;
    double *psi, *psip, *rate, *M, *Md, *g1, *g2, *o, *u;
    long *idx;
    double *grid, *Cg, *Sg, *xs, *gx, *ext, *roots, *brk, *tmp;
    /* the Gauss-Kronrod rule on [-1, 1]: nodes, K15 and G7 weights */
    const double *x15, *wk15, *wg7;
    long n_rhs, budget;
    double max_quad, fail_tau;
    int fail;
    sb_callback cb;
} sb_ws;

#define SB_T1 const double *, long
#define SB_A1 p[0], s[0]
#define SB_T2 SB_T1, const double *, long
#define SB_A2 SB_A1, p[1], s[1]
#define SB_T3 SB_T2, const double *, long
#define SB_A3 SB_A2, p[2], s[2]
#define SB_T4 SB_T3, const double *, long
#define SB_A4 SB_A3, p[3], s[3]
#define SB_T5 SB_T4, const double *, long
#define SB_A5 SB_A4, p[4], s[4]
#define SB_T6 SB_T5, const double *, long
#define SB_A6 SB_A5, p[5], s[5]
#define SB_T7 SB_T6, const double *, long
#define SB_A7 SB_A6, p[6], s[6]
#define SB_T8 SB_T7, const double *, long
#define SB_A8 SB_A7, p[7], s[7]
#define SB_T9 SB_T8, const double *, long
#define SB_A9 SB_A8, p[8], s[8]
#define SB_T10 SB_T9, const double *, long
#define SB_A10 SB_A9, p[9], s[9]
#define SB_T11 SB_T10, const double *, long
#define SB_A11 SB_A10, p[10], s[10]
#define SB_T12 SB_T11, const double *, long
#define SB_A12 SB_A11, p[11], s[11]
#define SB_T13 SB_T12, const double *, long
#define SB_A13 SB_A12, p[12], s[12]
#define SB_T14 SB_T13, const double *, long
#define SB_A14 SB_A13, p[13], s[13]
#define SB_T15 SB_T14, const double *, long
#define SB_A15 SB_A14, p[14], s[14]
#define SB_T16 SB_T15, const double *, long
#define SB_A16 SB_A15, p[15], s[15]
#define SB_T17 SB_T16, const double *, long
#define SB_A17 SB_A16, p[16], s[16]
#define SB_T18 SB_T17, const double *, long
#define SB_A18 SB_A17, p[17], s[17]
#define SB_T19 SB_T18, const double *, long
#define SB_A19 SB_A18, p[18], s[18]
#define SB_T20 SB_T19, const double *, long
#define SB_A20 SB_A19, p[19], s[19]
#define SB_T21 SB_T20, const double *, long
#define SB_A21 SB_A20, p[20], s[20]
#define SB_T22 SB_T21, const double *, long
#define SB_A22 SB_A21, p[21], s[21]
#define SB_T23 SB_T22, const double *, long
#define SB_A23 SB_A22, p[22], s[22]
#define SB_T24 SB_T23, const double *, long
#define SB_A24 SB_A23, p[23], s[23]
#define SB_CASE(N) case N: ((void (*)(long, SB_T##N, double *))c->fn)(n, SB_A##N, out); break;

/* out[0:n] = the loop of c at psi[0:n], psidot[0:n] */
static void sb_call_array(const sb_call *c, const double *pars, long n, const double *psi,
                          const double *psidot, double *out)
{
    const double *p[SB_MAXARGS];
    long s[SB_MAXARGS];
    for (int i = 0; i < c->nargs; ++i) {
        if (c->src[i] == -1) { p[i] = psi; s[i] = 1; }
        else if (c->src[i] == -2) { p[i] = psidot; s[i] = 1; }
        else { p[i] = pars + c->src[i]; s[i] = 0; }
    }
    switch (c->nargs) {
        SB_CASE(1) SB_CASE(2) SB_CASE(3) SB_CASE(4) SB_CASE(5) SB_CASE(6) SB_CASE(7)
        SB_CASE(8) SB_CASE(9) SB_CASE(10) SB_CASE(11) SB_CASE(12) SB_CASE(13) SB_CASE(14)
        SB_CASE(15) SB_CASE(16) SB_CASE(17) SB_CASE(18) SB_CASE(19) SB_CASE(20)
        SB_CASE(21) SB_CASE(22) SB_CASE(23) SB_CASE(24)
        default: for (long i = 0; i < n; ++i) out[i] = NAN;
    }
}

/* sin(k pi xi) of the odd modes k = 1, 3, ... (md->k holds them in this order) by the
 * recurrence
 * s_{k+2} = 2 cos(2 pi xi) s_k - s_{k-2} (one sin per node instead of one per mode) */
static void sb_sines(int m, double xi, double *out)
{
    const double s1 = sin(M_PI * xi);
    const double c2 = 1.0 - 2.0 * s1 * s1;
    double prev = -s1, cur = s1;
    for (int j = 0; j < m; ++j) {
        out[j] = cur;
        const double next = 2.0 * c2 * cur - prev;
        prev = cur;
        cur = next;
    }
}

static void *sb_alloc(long count, int *bad)
{
    void *p = calloc((size_t)(count > 0 ? count : 1), sizeof(double));
    if (!p) *bad = 1;
    return p;
}

static void sb_ws_free(sb_ws *w)
{
    double **arrays[] = {&w->xi, &w->wk, &w->wg, &w->S, &w->p_xi, &w->p_wk, &w->p_wg,
                         &w->p_S, &w->psi, &w->psip, &w->rate, &w->M, &w->Md, &w->g1,
                         &w->g2, &w->o, &w->u, &w->grid, &w->Cg, &w->Sg, &w->xs, &w->gx,
                         &w->ext, &w->roots, &w->brk, &w->tmp};
    for (size_t i = 0; i < sizeof arrays / sizeof arrays[0]; ++i) {
        free(*arrays[i]);
        *arrays[i] = NULL;
    }
    free(w->idx);
    w->idx = NULL;
}

static void sb_plain_layout(sb_ws *w, const double *x, const double *wk15, const double *wg7);

static int sb_ws_init(sb_ws *w, const sb_modal *md, int ny, const double *x,
                      const double *wk15, const double *wg7)
{
    int bad = 0;
    memset(w, 0, sizeof *w);
    w->md = md;
    w->m = md->modes;
    w->ny = ny;
    w->ngrid = 16L * md->modes + 1;
    w->nmax = 15L * (md->panels + 2 * w->ngrid + 2);
    const long n = w->nmax, m = md->modes;
    w->xi = sb_alloc(n, &bad); w->wk = sb_alloc(n, &bad); w->wg = sb_alloc(n, &bad);
    w->S = sb_alloc(n * m, &bad);
    w->p_xi = sb_alloc(n, &bad); w->p_wk = sb_alloc(n, &bad); w->p_wg = sb_alloc(n, &bad);
    w->p_S = sb_alloc(n * m, &bad);
    w->psi = sb_alloc(n, &bad); w->psip = sb_alloc(n, &bad); w->rate = sb_alloc(n, &bad);
    w->M = sb_alloc(n, &bad); w->Md = sb_alloc(n, &bad); w->g1 = sb_alloc(n, &bad);
    w->g2 = sb_alloc(n, &bad); w->o = sb_alloc(n, &bad); w->u = sb_alloc(n, &bad);
    w->idx = calloc((size_t)n, sizeof(long));
    if (!w->idx) bad = 1;
    const long g = w->ngrid;
    w->grid = sb_alloc(g, &bad); w->Cg = sb_alloc(g * m, &bad); w->Sg = sb_alloc(g * m, &bad);
    w->xs = sb_alloc(2 * g, &bad); w->gx = sb_alloc(2 * g, &bad); w->ext = sb_alloc(g, &bad);
    w->roots = sb_alloc(2 * g, &bad);
    w->brk = sb_alloc(md->panels + 2 * g + 2, &bad);
    w->tmp = sb_alloc(4 * m + 8, &bad);
    if (bad) {
        sb_ws_free(w);
        return SB_NO_MEMORY;
    }
    for (long i = 0; i < g; ++i) {
        w->grid[i] = 0.5 * (double)i / (double)(g - 1);
        for (long j = 0; j < m; ++j) {
            w->Cg[i * m + j] = cos(M_PI * w->grid[i] * md->k[j]);
            w->Sg[i * m + j] = sin(M_PI * w->grid[i] * md->k[j]);
        }
    }
    w->x15 = x;
    w->wk15 = wk15;
    w->wg7 = wg7;
    sb_plain_layout(w, x, wk15, wg7);
    return SB_END;
}

/* ------------------------------------------------------------------ span quadrature */
/* the 15 nodes and weights of each panel between consecutive breaks into the arrays */
static long sb_fill(const sb_ws *w, const double *brk, long nb, const double *x,
                    const double *wk15, const double *wg7, double *xi, double *wk, double *wg,
                    double *S)
{
    long n = 0;
    for (long p = 0; p + 1 < nb; ++p) {
        const double lo = brk[p], hi = brk[p + 1];
        if (!(hi > lo)) continue;
        const double half = 0.5 * (hi - lo), mid = 0.5 * (lo + hi);
        for (int j = 0; j < 15; ++j, ++n) {
            xi[n] = mid + half * x[j];
            wk[n] = half * wk15[j];
            wg[n] = half * wg7[j];
            sb_sines(w->m, xi[n], S + n * w->m);
        }
    }
    return n;
}

static void sb_plain_layout(sb_ws *w, const double *x, const double *wk15, const double *wg7)
{
    const int P = w->md->panels;
    for (int i = 0; i <= P; ++i) w->brk[i] = 0.5 * (double)i / (double)P;
    w->plain_n = sb_fill(w, w->brk, P + 1, x, wk15, wg7, w->p_xi, w->p_wk, w->p_wg, w->p_S);
}

/* sum_k coef_k d^deriv/dxi^deriv sin(k pi xi) and its derivative in xi */
static void sb_series(const sb_ws *w, const double *coef, double x, int deriv, double *f,
                      double *df)
{
    double a = 0.0, b = 0.0;
    for (int j = 0; j < w->m; ++j) {
        const double kp = M_PI * w->md->k[j], s = sin(kp * x), c = cos(kp * x);
        if (deriv == 0) { a += coef[j] * s; b += coef[j] * kp * c; }
        else { a += coef[j] * kp * c; b -= coef[j] * kp * kp * s; }
    }
    *f = a;
    *df = b;
}

/* the root in [lo, hi] of series = target (the sign at lo is glo's): safeguarded Newton,
 * as ModalModel._newton */
static double sb_newton(const sb_ws *w, const double *coef, double lo, double hi, double glo,
                        double target, int deriv)
{
    double x = 0.5 * (lo + hi);
    for (int it = 0; it < 60; ++it) {
        double f, df;
        sb_series(w, coef, x, deriv, &f, &df);
        f -= target;
        if ((f > 0) == (glo > 0)) lo = x; else hi = x;
        const double step = x - f / df;
        const int ok = isfinite(step) && step >= lo && step <= hi;
        const double next = f == 0 ? x : ok ? step : 0.5 * (lo + hi);
        const int done = fabs(next - x) <= 4e-16;
        x = next;
        if (done) break;
    }
    return x;
}

/* the roots in (0, 1/2) of psi(xi) = psi_e, sorted (ModalModel.engagement_roots) */
static long sb_engagement_roots(sb_ws *w, const double *a)
{
    const sb_modal *md = w->md;
    if (!md->engaged || !isfinite(md->psi_e)) return 0;
    const int m = w->m;
    const double pe = md->psi_e;
    const long g = w->ngrid;
    long nx = 0;
    if (m > 1) {
        double *kpa = w->tmp;
        for (int j = 0; j < m; ++j) kpa[j] = M_PI * md->k[j] * a[j];
        long ne = 0;
        double prev = 0.0;
        for (long i = 0; i < g; ++i) {
            double gd = 0.0;
            for (int j = 0; j < m; ++j) gd += w->Cg[i * m + j] * kpa[j];
            if (i > 0 && ((gd > 0) != (prev > 0)))
                w->ext[ne++] = sb_newton(w, a, w->grid[i - 1], w->grid[i], prev, 0.0, 1);
            prev = gd;
        }
        /* the grid and the extrema, merged in order (both are sorted) */
        long i = 0, e = 0;
        while (i < g || e < ne) {
            if (e >= ne || (i < g && w->grid[i] <= w->ext[e])) {
                w->xs[nx] = w->grid[i];
                double v = 0.0;
                for (int j = 0; j < m; ++j) v += w->Sg[i * m + j] * a[j];
                w->gx[nx++] = v - pe;
                ++i;
            } else {
                double v, dv;
                sb_series(w, a, w->ext[e], 0, &v, &dv);
                w->xs[nx] = w->ext[e];
                w->gx[nx++] = v - pe;
                ++e;
            }
        }
    } else {
        for (long i = 0; i < g; ++i) {
            w->xs[nx] = w->grid[i];
            w->gx[nx++] = w->Sg[i * m] * a[0] - pe;
        }
    }
    if (pe == 0.0) {
        /* psi(0) = 0 at the support: the side of psi_e just inside is the slope's */
        double s = 0.0;
        for (int j = 0; j < m; ++j) s += md->k[j] * a[j];
        w->gx[0] = s;
    }
    long nr = 0;
    for (long i = 0; i + 1 < nx; ++i) {
        if ((w->gx[i] > 0) != (w->gx[i + 1] > 0))
            w->roots[nr++] = sb_newton(w, a, w->xs[i], w->xs[i + 1], w->gx[i], pe, 0);
    }
    return nr;
}

/* the layout of the fixed panels cut at the roots of psi = psi_e at state a */
static void sb_layout(sb_ws *w, const double *a)
{
    const long nr = sb_engagement_roots(w, a);
    if (nr == 0) {
        w->n = w->plain_n;
        memcpy(w->xi, w->p_xi, (size_t)w->n * sizeof(double));
        memcpy(w->wk, w->p_wk, (size_t)w->n * sizeof(double));
        memcpy(w->wg, w->p_wg, (size_t)w->n * sizeof(double));
        memcpy(w->S, w->p_S, (size_t)(w->n * w->m) * sizeof(double));
        return;
    }
    const int P = w->md->panels;
    long nb = 0, r = 0;
    for (int i = 0; i <= P || r < nr;) {
        const double fixed = i <= P ? 0.5 * (double)i / (double)P : INFINITY;
        double next;
        if (r < nr && w->roots[r] < fixed) next = w->roots[r++];
        else { next = fixed; ++i; }
        if (nb == 0 || next > w->brk[nb - 1]) w->brk[nb++] = next;
    }
    w->n = sb_fill(w, w->brk, nb, w->x15, w->wk15, w->wg7, w->xi, w->wk, w->wg, w->S);
}

/* psi and rate at the nodes of the current layout */
static void sb_nodes_state(sb_ws *w, const double *a, const double *adot)
{
    const int m = w->m;
    for (long i = 0; i < w->n; ++i) {
        double p = 0.0, q = 0.0;
        const double *s = w->S + i * m;
        for (int j = 0; j < m; ++j) { p += s[j] * a[j]; q += s[j] * adot[j]; }
        w->psi[i] = p;
        w->psip[i] = q;
        w->rate[i] = w->md->omega_n * q;
    }
}

static void sb_terms(sb_ws *w)
{
    const sb_modal *md = w->md;
    const long n = w->n;
    memset(w->M, 0, (size_t)n * sizeof(double));
    memset(w->Md, 0, (size_t)n * sizeof(double));
    long ne = -1;
    for (int t = 0; t < md->nterms; ++t) {
        const sb_term *term = md->terms + t;
        if (term->engaged_only) {
            if (!md->engaged || !isfinite(md->psi_e)) continue;
            if (ne < 0) {
                ne = 0;
                for (long i = 0; i < n; ++i) {
                    if (w->psi[i] >= md->psi_e && w->psi[i] > 0) {
                        w->idx[ne] = i;
                        w->g1[ne] = w->psi[i];
                        w->g2[ne] = w->rate[i];
                        ++ne;
                    }
                }
            }
            if (ne == 0) continue;
            sb_call_array(&term->moment, md->pars, ne, w->g1, w->g2, w->o);
            for (long q = 0; q < ne; ++q) {
                w->M[w->idx[q]] += w->o[q];
                if (term->dissipated) w->Md[w->idx[q]] += w->o[q];
            }
            continue;
        }
        const double *at = w->psi;
        if (md->clip && term->clipped) {
            /* the clipped copy lives in u: g1 may hold the engaged nodes */
            for (long i = 0; i < n; ++i)
                w->u[i] = fmin(fmax(w->psi[i], md->clip_lo), md->clip_hi);
            at = w->u;
        }
        sb_call_array(&term->moment, md->pars, n, at, w->rate, w->o);
        for (long i = 0; i < n; ++i) {
            w->M[i] += w->o[i];
            if (term->dissipated) w->Md[i] += w->o[i];
        }
    }
}

/* F_k = int_0^1 M sin(k pi xi), the dissipated power and the relative quadrature
 * estimate at the state (ModalModel.forces) */
static void sb_forces(sb_ws *w, const double *a, const double *adot, double *F,
                      double *power, double *rel)
{
    const int m = w->m;
    sb_layout(w, a);
    sb_nodes_state(w, a, adot);
    sb_terms(w);
    double *err = w->tmp + m, *scale = w->tmp + 2 * m, *fk = w->tmp + 3 * m;
    for (int j = 0; j < m; ++j) { F[j] = 0.0; err[j] = 0.0; scale[j] = 0.0; }
    double pw = 0.0;
    for (long p0 = 0; p0 < w->n; p0 += 15) {
        for (int j = 0; j < m; ++j) fk[j] = 0.0;
        double *fg = w->tmp;  /* reused: the G7 sums of this panel (kpa is not live) */
        for (int j = 0; j < m; ++j) fg[j] = 0.0;
        for (long i = p0; i < p0 + 15; ++i) {
            const double Mi = w->M[i];
            const double *s = w->S + i * m;
            for (int j = 0; j < m; ++j) {
                const double ms = Mi * s[j];
                fk[j] += w->wk[i] * ms;
                fg[j] += w->wg[i] * ms;
                scale[j] += w->wk[i] * fabs(ms);
            }
            pw += w->wk[i] * w->Md[i] * w->psip[i];
        }
        for (int j = 0; j < m; ++j) {
            F[j] += 2.0 * fk[j];
            err[j] += 2.0 * fabs(fk[j] - fg[j]);
        }
    }
    double top = 0.0, worst = 0.0;
    for (int j = 0; j < m; ++j) {
        scale[j] *= 2.0;
        if (scale[j] > top) top = scale[j];
        if (err[j] > worst) worst = err[j];
    }
    *power = 2.0 * pw;
    *rel = top > 0 ? worst / top : 0.0;
}

/* the stored energy int_0^1 U dxi of the stored terms at the state (ModalModel.stored) */
static double sb_stored(sb_ws *w, const double *a)
{
    const sb_modal *md = w->md;
    const int m = w->m;
    sb_layout(w, a);
    for (long i = 0; i < w->n; ++i) {
        double p = 0.0;
        for (int j = 0; j < m; ++j) p += w->S[i * m + j] * a[j];
        w->psi[i] = p;
        w->rate[i] = 0.0;
        w->u[i] = 0.0;
    }
    for (int t = 0; t < md->nterms; ++t) {
        const sb_term *term = md->terms + t;
        if (!term->stored) continue;
        if (term->engaged_only) {
            if (!md->engaged || !isfinite(md->psi_e)) continue;
            long ne = 0;
            for (long i = 0; i < w->n; ++i) {
                if (w->psi[i] >= md->psi_e && w->psi[i] > 0) {
                    w->idx[ne] = i;
                    w->g1[ne] = w->psi[i];
                    w->g2[ne] = 0.0;
                    ++ne;
                }
            }
            if (ne == 0) continue;
            sb_call_array(&term->energy, md->pars, ne, w->g1, w->g2, w->o);
            for (long q = 0; q < ne; ++q) w->u[w->idx[q]] += w->o[q];
        } else {
            sb_call_array(&term->energy, md->pars, w->n, w->psi, w->rate, w->o);
            for (long i = 0; i < w->n; ++i) w->u[i] += w->o[i];
        }
    }
    double s = 0.0;
    for (long i = 0; i < w->n; ++i) s += w->wk[i] * w->u[i];
    return 2.0 * s;
}

/* d/dtau of y = (a, a', D[, W_in, int psi, int psi cos(h r tau), int psi sin(h r tau)]) */
static void sb_rhs(sb_ws *w, double tau, const double *y, double *out)
{
    const sb_modal *md = w->md;
    const int m = w->m;
    if (w->fail) {
        for (int i = 0; i < w->ny; ++i) out[i] = 0.0;
        return;
    }
    if (w->n_rhs >= w->budget) {
        w->fail = SB_BUDGET;
        w->fail_tau = tau;
        for (int i = 0; i < w->ny; ++i) out[i] = 0.0;
        return;
    }
    double power, rel;
    double *F = out + m;
    sb_forces(w, y, y + m, F, &power, &rel);
    w->n_rhs += 1;
    if (rel > w->max_quad) w->max_quad = rel;
    for (int j = 0; j < m; ++j) {
        out[j] = y[m + j];
        F[j] = -md->c[j] * F[j];
    }
    out[2 * m] = power;
    if (md->forced) {
        const double cs = cos(md->ratio * tau);
        out[m] += md->force * cs;
        double pm = 0.0;
        for (int j = 0; j < m; ++j) pm += md->s_mid[j] * y[j];
        out[2 * m + 1] = md->k1 * md->force * cs * y[m];
        out[2 * m + 2] = pm;
        for (int h = 1; h <= md->harmonics; ++h) {
            out[2 * m + 1 + 2 * h] = pm * cos(h * md->ratio * tau);
            out[2 * m + 2 + 2 * h] = pm * sin(h * md->ratio * tau);
        }
    }
    if (w->cb && md->progress_every > 0 && w->n_rhs % md->progress_every == 0) {
        if (w->cb(tau) != 0) {
            w->fail = SB_ABORTED;
            w->fail_tau = tau;
        }
    }
}

/* ------------------------------------------------------------------ DOP853 */
typedef struct {
    int ny;
    double t, t_old, h, h_abs, t_bound, rtol;
    const double *atol;
    double *y, *y_old, *f, *K, *F, *dy, *scale;
    int dense;  /* whether F holds the dense output of the last step */
} sb_rk;

static int sb_rk_alloc(sb_rk *r, int ny)
{
    int bad = 0;
    memset(r, 0, sizeof *r);
    r->ny = ny;
    r->y = sb_alloc(ny, &bad); r->y_old = sb_alloc(ny, &bad); r->f = sb_alloc(ny, &bad);
    r->K = sb_alloc((long)SB_STAGES_EXT * ny, &bad); r->F = sb_alloc((long)SB_DENSE * ny, &bad);
    r->dy = sb_alloc(ny, &bad); r->scale = sb_alloc(ny, &bad);
    return bad ? SB_NO_MEMORY : SB_END;
}

static void sb_rk_free(sb_rk *r)
{
    free(r->y); free(r->y_old); free(r->f); free(r->K); free(r->F); free(r->dy);
    free(r->scale);
}

static double sb_rms(const double *v, const double *scale, int n)
{
    double s = 0.0;
    for (int i = 0; i < n; ++i) { const double q = v[i] / scale[i]; s += q * q; }
    return sqrt(s / n);
}

/* a fresh start at (t0, y0) toward t_bound: scipy's select_initial_step (order 7) */
static void sb_rk_start(sb_ws *w, sb_rk *r, double t0, const double *y0, double t_bound,
                        double rtol, const double *atol)
{
    const int n = r->ny;
    r->t = t0;
    r->t_bound = t_bound;
    r->rtol = rtol;
    r->atol = atol;
    r->dense = 0;
    memcpy(r->y, y0, (size_t)n * sizeof(double));
    sb_rhs(w, t0, r->y, r->f);
    const double length = fabs(t_bound - t0);
    if (length == 0.0) { r->h_abs = 0.0; return; }
    for (int i = 0; i < n; ++i) r->scale[i] = atol[i] + fabs(y0[i]) * rtol;
    const double d0 = sb_rms(y0, r->scale, n), d1 = sb_rms(r->f, r->scale, n);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    if (h0 > length) h0 = length;
    double *y1 = r->dy, *f1 = r->K;
    for (int i = 0; i < n; ++i) y1[i] = y0[i] + h0 * r->f[i];
    sb_rhs(w, t0 + h0, y1, f1);
    for (int i = 0; i < n; ++i) f1[i] -= r->f[i];
    const double d2 = sb_rms(f1, r->scale, n) / h0;
    const double h1 = (d1 <= 1e-15 && d2 <= 1e-15) ? fmax(1e-6, h0 * 1e-3)
                      : pow(0.01 / fmax(d1, d2), 1.0 / 8.0);
    r->h_abs = fmin(fmin(100 * h0, h1), length);
}

/* one accepted step (scipy's RungeKutta._step_impl with DOP853's error norm); 0, or
 * SB_SMALL_STEP, or the workspace's failure */
static int sb_rk_step(sb_ws *w, sb_rk *r, const sb_tableau *tb)
{
    const int n = r->ny;
    const double t = r->t;
    const double min_step = 10 * fabs(nextafter(t, INFINITY) - t);
    double h_abs = r->h_abs < min_step ? min_step : r->h_abs;
    int rejected = 0;
    double *K = r->K;
    memcpy(r->y_old, r->y, (size_t)n * sizeof(double));
    for (;;) {
        if (h_abs < min_step) return SB_SMALL_STEP;
        double t_new = t + h_abs;
        if (t_new - r->t_bound > 0) t_new = r->t_bound;
        const double h = t_new - t;
        h_abs = fabs(h);
        memcpy(K, r->f, (size_t)n * sizeof(double));
        for (int s = 1; s < SB_STAGES; ++s) {
            for (int i = 0; i < n; ++i) {
                double acc = 0.0;
                for (int j = 0; j < s; ++j) acc += tb->A[s * SB_STAGES_EXT + j] * K[j * n + i];
                r->dy[i] = r->y_old[i] + h * acc;
            }
            sb_rhs(w, t + tb->C[s] * h, r->dy, K + s * n);
        }
        for (int i = 0; i < n; ++i) {
            double acc = 0.0;
            for (int j = 0; j < SB_STAGES; ++j) acc += tb->B[j] * K[j * n + i];
            r->y[i] = r->y_old[i] + h * acc;
        }
        sb_rhs(w, t + h, r->y, K + SB_STAGES * n);
        if (w->fail) return w->fail;
        double e5 = 0.0, e3 = 0.0;
        for (int i = 0; i < n; ++i) {
            const double sc = r->atol[i] + fmax(fabs(r->y_old[i]), fabs(r->y[i])) * r->rtol;
            double a5 = 0.0, a3 = 0.0;
            for (int j = 0; j <= SB_STAGES; ++j) {
                a5 += K[j * n + i] * tb->E5[j];
                a3 += K[j * n + i] * tb->E3[j];
            }
            a5 /= sc;
            a3 /= sc;
            e5 += a5 * a5;
            e3 += a3 * a3;
        }
        double norm;
        if (e5 == 0 && e3 == 0) norm = 0.0;
        else norm = h_abs * e5 / sqrt((e5 + 0.01 * e3) * n);
        if (norm < 1) {
            double factor = norm == 0 ? 10.0 : fmin(10.0, 0.9 * pow(norm, -1.0 / 8.0));
            if (rejected && factor > 1) factor = 1;
            r->h = h;
            r->t_old = t;
            r->t = t_new;
            r->h_abs = h_abs * factor;
            memcpy(r->f, K + SB_STAGES * n, (size_t)n * sizeof(double));
            r->dense = 0;
            return SB_END;
        }
        if (!isfinite(norm)) norm = 1e300;
        h_abs *= fmax(0.2, 0.9 * pow(norm, -1.0 / 8.0));
        rejected = 1;
        /* y is restored for the next trial from y_old */
        memcpy(r->y, r->y_old, (size_t)n * sizeof(double));
    }
}

/* the three extra stages and the interpolant of the last step (scipy's dense output) */
static void sb_rk_dense(sb_ws *w, sb_rk *r, const sb_tableau *tb)
{
    if (r->dense) return;
    const int n = r->ny;
    const double h = r->h;
    double *K = r->K, *F = r->F;
    for (int s = SB_STAGES + 1; s < SB_STAGES_EXT; ++s) {
        for (int i = 0; i < n; ++i) {
            double acc = 0.0;
            for (int j = 0; j < s; ++j) acc += tb->A[s * SB_STAGES_EXT + j] * K[j * n + i];
            r->dy[i] = r->y_old[i] + h * acc;
        }
        sb_rhs(w, r->t_old + tb->C[s] * h, r->dy, K + s * n);
    }
    for (int i = 0; i < n; ++i) {
        const double d = r->y[i] - r->y_old[i];
        F[i] = d;
        F[n + i] = h * K[i] - d;
        F[2 * n + i] = 2 * d - h * (r->f[i] + K[i]);
        for (int q = 0; q < SB_DENSE - 3; ++q) {
            double acc = 0.0;
            for (int j = 0; j < SB_STAGES_EXT; ++j) acc += tb->D[q * SB_STAGES_EXT + j] * K[j * n + i];
            F[(3 + q) * n + i] = h * acc;
        }
    }
    r->dense = 1;
}

static void sb_rk_eval(const sb_rk *r, double t, double *out)
{
    const int n = r->ny;
    const double x = (t - r->t_old) / r->h;
    for (int i = 0; i < n; ++i) {
        double y = 0.0;
        for (int q = SB_DENSE - 1, k = 0; q >= 0; --q, ++k) {
            y += r->F[q * n + i];
            y *= (k % 2 == 0) ? x : 1 - x;
        }
        out[i] = y + r->y_old[i];
    }
}

/* ------------------------------------------------------------------ events */
/* the extremum of psi_mid (recorded); the engagement switches; the bound of the domain;
 * and, where the film's term has a kink at zero rate (rest_kink), the same extremum as a
 * switch: psi_mid' = 0, where the whole span is at rest with one mode; and there, with
 * one mode and no load, |psi_mid'| falling to v_tol (slow): a stick the steps cannot
 * reach (each step across the kink fails its error test, so none crosses it) */
enum { SB_EV_EXTREMUM = 0, SB_EV_SWITCH0 = 1, SB_EV_SWITCH1 = 2, SB_EV_DOMAIN = 3,
       SB_EV_REST = 4, SB_EV_SLOW = 5, SB_NEV = 6 };

static double sb_event(const sb_ws *w, int which, const double *y)
{
    const sb_modal *md = w->md;
    const int m = w->m;
    double s = 0.0;
    switch (which) {
    case SB_EV_EXTREMUM:
    case SB_EV_REST:
        for (int j = 0; j < m; ++j) s += md->s_mid[j] * y[m + j];
        return s;
    case SB_EV_SLOW:
        for (int j = 0; j < m; ++j) s += md->s_mid[j] * y[m + j];
        return fabs(s) - w->v_tol;
    case SB_EV_SWITCH0:
        for (int j = 0; j < m; ++j) s += md->s_mid[j] * y[j];
        return s - md->psi_e;
    case SB_EV_SWITCH1:
        for (int j = 0; j < m; ++j) s += md->k[j] * y[j];
        return s;
    default: {
        double lo = INFINITY, hi = -INFINITY;
        for (long i = 0; i < w->ngrid; ++i) {
            double p = 0.0;
            for (int j = 0; j < m; ++j) p += w->Sg[i * m + j] * y[j];
            if (p < lo) lo = p;
            if (p > hi) hi = p;
        }
        return fmin(lo - md->dom_lo, md->dom_hi - hi);
    }
    }
}

static double sb_event_at(const sb_ws *w, const sb_rk *r, int which, double t, double *buf)
{
    sb_rk_eval(r, t, buf);
    return sb_event(w, which, buf);
}

/* scipy's brentq (xtol = rtol = 4 eps) of an event on the step's dense output */
static double sb_brent(const sb_ws *w, const sb_rk *r, int which, double xa, double xb,
                       double *buf)
{
    const double xtol = 4 * SB_EPS, rtol = 4 * SB_EPS;
    double xpre = xa, xcur = xb, xblk = 0., fblk = 0., spre = 0., scur = 0.;
    double fpre = sb_event_at(w, r, which, xpre, buf), fcur = sb_event_at(w, r, which, xcur, buf);
    if (fpre == 0) return xpre;
    if (fcur == 0) return xcur;
    for (int i = 0; i < 100; ++i) {
        if (fpre != 0 && fcur != 0 && (signbit(fpre) != signbit(fcur))) {
            xblk = xpre; fblk = fpre; spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) {
            xpre = xcur; xcur = xblk; xblk = xpre;
            fpre = fcur; fcur = fblk; fblk = fpre;
        }
        const double delta = (xtol + rtol * fabs(xcur)) / 2;
        const double sbis = (xblk - xcur) / 2;
        if (fcur == 0 || fabs(sbis) < delta) return xcur;
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            double stry;
            if (xpre == xblk) {
                stry = -fcur * (xcur - xpre) / (fcur - fpre);
            } else {
                const double dpre = (fpre - fcur) / (xpre - xcur);
                const double dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
            }
            if (2 * fabs(stry) < fmin(fabs(spre), 3 * fabs(sbis) - delta)) {
                spre = scur; scur = stry;
            } else {
                spre = sbis; scur = sbis;
            }
        } else {
            spre = sbis; scur = sbis;
        }
        xpre = xcur; fpre = fcur;
        if (fabs(scur) > delta) xcur += scur;
        else xcur += (sbis > 0 ? delta : -delta);
        fcur = sb_event_at(w, r, which, xcur, buf);
    }
    return xcur;
}

/* ------------------------------------------------------------------ the run */
typedef struct {
    /* inputs */
    double tau_end, rtol;
    const double *atol;
    long n_samples;
    const double *ts;
    int want_stored;
    long ev_cap, cr_cap, budget;
    /* outputs */
    double *ys, *stored_s;  /* (n_samples, ny), (n_samples) */
    double *te, *ye, *stored_e;  /* (ev_cap), (ev_cap, ny), (ev_cap) */
    double *tc;  /* (cr_cap) */
    double *y_stop;  /* (ny): the state where a terminal event stopped the run */
    long n_out, n_ev, n_cr, segments, n_rhs;
    double max_quad, t_stop;
} sb_run;

typedef struct {
    int active[SB_NEV];
    double dir[SB_NEV];
} sb_events;

static int sb_keep_event(sb_ws *w, sb_run *io, const sb_rk *r, double t, double *buf)
{
    if (io->n_ev >= io->ev_cap) return SB_EVENTS_FULL;
    sb_rk_eval(r, t, buf);
    io->te[io->n_ev] = t;
    memcpy(io->ye + io->n_ev * w->ny, buf, (size_t)w->ny * sizeof(double));
    if (io->want_stored) io->stored_e[io->n_ev] = sb_stored(w, buf);
    io->n_ev += 1;
    return SB_END;
}

/* the samples of the step up to ``upto`` (inclusive) from its dense output */
static void sb_keep_samples(sb_ws *w, sb_run *io, sb_rk *r, const sb_tableau *tb, double upto)
{
    while (io->n_out < io->n_samples && io->ts[io->n_out] <= upto) {
        double *dst = io->ys + io->n_out * w->ny;
        const double t = io->ts[io->n_out];
        if (t == r->t) {
            memcpy(dst, r->y, (size_t)w->ny * sizeof(double));
        } else {
            sb_rk_dense(w, r, tb);
            sb_rk_eval(r, t, dst);
        }
        if (io->want_stored) io->stored_s[io->n_out] = sb_stored(w, dst);
        io->n_out += 1;
    }
}

/* DOP853 from (t0, y0) to t_end with the extremum as an event and, when ``ev`` has
 * them, the switches and the domain as terminal events.  Returns the status; on a
 * terminal event *which is SB_EV_DOMAIN or the switch with the earliest root, *t_hit its
 * time, and r holds the step that found it (r->t_old its start). */
static int sb_segment(sb_ws *w, sb_run *io, sb_rk *r, const sb_tableau *tb, double t0,
                      const double *y0, double t_end, const sb_events *ev, int *which,
                      double *t_hit, int hit[SB_NEV], double *buf)
{
    const int ny = w->ny;
    double g[SB_NEV], gn[SB_NEV], root[SB_NEV];
    sb_rk_start(w, r, t0, y0, t_end, io->rtol, io->atol);
    if (w->fail) return w->fail;
    while (io->n_out < io->n_samples && io->ts[io->n_out] <= t0) {
        memcpy(io->ys + io->n_out * ny, y0, (size_t)ny * sizeof(double));
        if (io->want_stored) io->stored_s[io->n_out] = sb_stored(w, y0);
        io->n_out += 1;
    }
    /* with the rest switch the extrema are its restarts, recorded by the caller (the plain
     * extremum would see a restart's own zero again, and a redo ends on one) */
    const int extrema = !w->md->rest_kink;
    for (int e = 0; e < SB_NEV; ++e) g[e] = ((e == 0 && extrema) || (e > 0 && ev && ev->active[e]))
                                             ? sb_event(w, e, r->y) : 0.0;
    *which = -1;
    while (r->t < t_end) {
        const int st = sb_rk_step(w, r, tb);
        if (st != SB_END) return st;
        int any = 0, terminal = 0;
        int on[SB_NEV] = {0};
        for (int e = 0; e < SB_NEV; ++e) {
            if (e == 0 ? !extrema : !(ev && ev->active[e])) continue;
            gn[e] = sb_event(w, e, r->y);
            const double d = e == 0 ? 0.0 : ev->dir[e];
            const int up = g[e] <= 0 && gn[e] >= 0, down = g[e] >= 0 && gn[e] <= 0;
            if ((up && d > 0) || (down && d < 0) || ((up || down) && d == 0)) {
                on[e] = 1;
                any = 1;
                if (e > 0) terminal = 1;
            }
        }
        if (any) {
            sb_rk_dense(w, r, tb);
            for (int e = 0; e < SB_NEV; ++e)
                if (on[e]) root[e] = sb_brent(w, r, e, r->t_old, r->t, buf);
        }
        if (w->fail) return w->fail;
        if (terminal) {
            double first = INFINITY;
            for (int e = 1; e < SB_NEV; ++e)
                if (on[e] && root[e] < first) first = root[e];
            const int domain = on[SB_EV_DOMAIN] && root[SB_EV_DOMAIN] <= first;
            *t_hit = first;
            if (domain) {
                *which = SB_EV_DOMAIN;
                sb_keep_samples(w, io, r, tb, first);
                if (on[0] && root[0] <= first) {
                    const int s = sb_keep_event(w, io, r, root[0], buf);
                    if (s) return s;
                }
                sb_rk_eval(r, first, io->y_stop);
                return SB_END;
            }
            for (int e = 0; e < SB_NEV; ++e) hit[e] = e > 0 && on[e] && root[e] <= first;
            *which = hit[SB_EV_SWITCH0] ? SB_EV_SWITCH0 : hit[SB_EV_SWITCH1] ? SB_EV_SWITCH1
                     : hit[SB_EV_REST] ? SB_EV_REST : SB_EV_SLOW;
            return SB_END;
        }
        if (on[0]) {
            const int s = sb_keep_event(w, io, r, root[0], buf);
            if (s) return s;
        }
        sb_keep_samples(w, io, r, tb, r->t);
        if (w->fail) return w->fail;
        memcpy(g, gn, sizeof g);
    }
    return SB_END;
}

/* whether one mode at rest at y is held there by its film's yield stress: the
 * accelerations just above and just below zero velocity both point back to it (the
 * sliding set of a Filippov system); the stress at a rate of 1e-200 is its limit at rest */
static void sb_rest_accelerations(sb_ws *w, const double *y, double *buf, double *out,
                                  double *up, double *down)
{
    const int m = w->m;
    memcpy(buf, y, (size_t)w->ny * sizeof(double));
    buf[m] = 1e-200;
    sb_rhs(w, 0.0, buf, out);
    *up = out[m];
    buf[m] = -1e-200;
    sb_rhs(w, 0.0, buf, out);
    *down = out[m];
}

static int sb_held(sb_ws *w, const double *y, double *buf, double *out)
{
    if (w->m != 1 || !w->md->rest_kink) return 0;
    double up, down;
    sb_rest_accelerations(w, y, buf, out, &up, &down);
    return up < 0.0 && down > 0.0;
}

/* whether one mode's acceleration at y jumps between psi' = +0 and -0: a film with a
 * stress at rest (a yield stress), which alone can hold the beam (loads.ringdown._yields) */
static int sb_yields(sb_ws *w, const double *y, double *buf, double *out)
{
    if (w->m != 1 || !w->md->rest_kink) return 0;
    double up, down;
    sb_rest_accelerations(w, y, buf, out, &up, &down);
    return fabs(up - down) > 1e-12 * (fabs(up) + fabs(down));
}

/* the whole ring-down (loads.ringdown._integrate): restarted at every switch, the step
 * that found one redone from its start up to it, stopped at a bound of the domain */
int sb_ringdown(const sb_modal *md, const sb_tableau *tb, const double *x15,
                const double *wk15, const double *wg7, const double *y0, int ny, sb_run *io,
                sb_callback cb)
{
    sb_ws w;
    sb_rk r, redo;
    int status = sb_ws_init(&w, md, ny, x15, wk15, wg7);
    if (status) return status;
    w.budget = io->budget;
    w.cb = cb;
    io->n_out = io->n_ev = io->n_cr = io->segments = 0;
    double *y = calloc((size_t)ny, sizeof(double)), *buf = calloc((size_t)ny, sizeof(double));
    if (!y || !buf || sb_rk_alloc(&r, ny) || sb_rk_alloc(&redo, ny)) {
        free(y); free(buf); sb_ws_free(&w);
        return SB_NO_MEMORY;
    }
    memcpy(y, y0, (size_t)ny * sizeof(double));
    sb_events ev;
    memset(&ev, 0, sizeof ev);
    const int switches = md->engaged && isfinite(md->psi_e);
    ev.active[SB_EV_SWITCH0] = switches;
    ev.active[SB_EV_SWITCH1] = switches && md->psi_e == 0.0 && md->modes > 1;
    ev.active[SB_EV_DOMAIN] = isfinite(md->dom_lo) || isfinite(md->dom_hi);
    ev.active[SB_EV_REST] = md->rest_kink;
    /* the velocity's absolute tolerance: below it the steps do not see psi' */
    const int slow = md->rest_kink && md->forced == 0 && md->modes == 1
                     && sb_yields(&w, y, buf, redo.y);
    w.v_tol = io->atol[md->modes];
    ev.active[SB_EV_SLOW] = slow;
    ev.dir[SB_EV_SLOW] = -1.0;
    /* a switch is crossed first in the direction the start is away from it */
    for (int e = SB_EV_SWITCH0; e <= SB_EV_REST; ++e) {
        if (e == SB_EV_DOMAIN) continue;
        if (!ev.active[e]) continue;
        double g0 = sb_event(&w, e, y);
        if (g0 == 0.0) {
            double *f = buf, big = 0.0;
            sb_rhs(&w, 0.0, y, f);
            for (int i = 0; i < ny; ++i) big = fmax(big, fabs(f[i]));
            big = fmax(big, 1e-300);
            double *yy = redo.y;
            for (int i = 0; i < ny; ++i) yy[i] = y[i] + 1e-8 * f[i] / big;
            g0 = sb_event(&w, e, yy);
        }
        ev.dir[e] = g0 >= 0.0 ? -1.0 : 1.0;
    }
    ev.dir[SB_EV_DOMAIN] = -1.0;
    if (md->forced == 0 && sb_held(&w, y, buf, redo.y)) {  /* held from the start */
        io->t_stop = 0.0;
        memcpy(io->y_stop, y, (size_t)ny * sizeof(double));
        io->n_rhs = w.n_rhs;
        free(y); free(buf);
        sb_rk_free(&r); sb_rk_free(&redo);
        sb_ws_free(&w);
        return SB_STUCK;
    }
    double t0 = 0.0, rest_first = -INFINITY;
    int rests = 0;
    for (;;) {
        int which, hit[SB_NEV] = {0};
        double t_hit = INFINITY;
        status = sb_segment(&w, io, &r, tb, t0, y, io->tau_end, &ev, &which, &t_hit, hit, buf);
        io->segments += 1;
        if (status) break;
        if (which < 0) break;  /* reached the end */
        if (which == SB_EV_DOMAIN) {
            status = SB_DOMAIN;
            io->t_stop = t_hit;
            break;
        }
        for (int e = SB_EV_SWITCH0; e <= SB_EV_REST; ++e)
            if (hit[e] && e != SB_EV_DOMAIN) ev.dir[e] = -ev.dir[e];
        if (hit[SB_EV_SWITCH0]) {
            if (io->n_cr >= io->cr_cap) { status = SB_EVENTS_FULL; break; }
            io->tc[io->n_cr++] = t_hit;
        }
        const double t_prev = r.t_old;
        if (t_hit > t_prev) {
            int wr, hr[SB_NEV] = {0};
            double th;
            memcpy(buf, r.y_old, (size_t)ny * sizeof(double));
            memcpy(y, buf, (size_t)ny * sizeof(double));
            status = sb_segment(&w, io, &redo, tb, t_prev, y, t_hit, NULL, &wr, &th, hr, buf);
            if (status) break;
            memcpy(y, redo.y, (size_t)ny * sizeof(double));
        } else {
            sb_rk_eval(&r, t_hit, y);
        }
        /* at a slow point held there: at rest for good (its extremum); else on, the slow
         * event off until the next restart (it sits at its own root) */
        const int slow_stop = which == SB_EV_SLOW && sb_held(&w, y, buf, redo.y);
        ev.active[SB_EV_SLOW] = slow && which != SB_EV_SLOW;
        if (hit[SB_EV_REST] || slow_stop) {  /* the extremum the restart sits on */
            if (io->n_ev >= io->ev_cap) { status = SB_EVENTS_FULL; break; }
            io->te[io->n_ev] = t_hit;
            memcpy(io->ye + io->n_ev * ny, y, (size_t)ny * sizeof(double));
            if (io->want_stored) io->stored_e[io->n_ev] = sb_stored(&w, y);
            io->n_ev += 1;
        }
        if (slow_stop) {
            status = SB_STUCK;
            io->t_stop = t_hit;
            memcpy(io->y_stop, y, (size_t)ny * sizeof(double));
            break;
        }
        if (hit[SB_EV_REST]) {
            if (rests == 0 || t_hit - rest_first > SB_STICK_SPAN) {
                rests = 0;
                rest_first = t_hit;
            }
            if (++rests >= SB_STICK_RESTARTS || (md->forced == 0 && sb_held(&w, y, buf, redo.y))) {
                status = SB_STUCK;
                io->t_stop = t_hit;
                memcpy(io->y_stop, y, (size_t)ny * sizeof(double));
                break;
            }
        }
        if (t_hit >= io->tau_end) break;
        t0 = t_hit;
    }
    if (status == SB_BUDGET || status == SB_ABORTED) io->t_stop = w.fail_tau;
    io->n_rhs = w.n_rhs;
    io->max_quad = w.max_quad;
    free(y); free(buf);
    sb_rk_free(&r); sb_rk_free(&redo);
    sb_ws_free(&w);
    return status;
}

/* the forces and the stored energy at one state, for tests and for the Python side's
 * choice of panels: F (modes), power and the relative estimate in out[modes], out[modes+1] */
int sb_modal_forces(const sb_modal *md, const double *x15, const double *wk15,
                    const double *wg7, const double *a, const double *adot, double *out,
                    double *stored)
{
    sb_ws w;
    const int st = sb_ws_init(&w, md, 2 * md->modes + 1, x15, wk15, wg7);
    if (st) return st;
    sb_forces(&w, a, adot, out, out + md->modes, out + md->modes + 1);
    *stored = sb_stored(&w, a);
    sb_ws_free(&w);
    return SB_END;
}
