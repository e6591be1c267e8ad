/* The C peer of linmotor's compiled loop (benchmarks/c_peer.py builds and runs it).

   The same closed loop as linmotor.sim.loop.run_loop for one configuration, written out by
   hand: rigid plant (mass, viscous, force constant), harmonic cogging (one sin/cos per
   evaluation near a per-interval anchor -- the Taylor series of linmotor.plant.kernel -- and the
   harmonics by the angle-addition recurrence), Karnopp Coulomb friction, constant external
   force, a quantizing encoder with the backward-difference velocity, saturation, zero delay,
   classical RK4 with nsub substeps, and DCARC (desired regressor, eq (24); p-based adaptation,
   eq (35); robust term eqs (30)-(31); arctan friction shape) as the controller.  The operations
   are in the order of linmotor's source, so both compute the same numbers (compile without
   -ffast-math and with -ffp-contract=off).

   Usage: loop IN OUT REPEATS [callgrind]
     IN: the case written by c_peer.py (little-endian float64: a header, then the reference
         rows (n, 4)); OUT: per sample y, then the final x, v (float64).  Prints the median
         wall time of REPEATS runs of the loop in seconds.  With "callgrind" the loop runs once
         between CALLGRIND_START_INSTRUMENTATION and CALLGRIND_STOP_INSTRUMENTATION.
*/
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef WITH_CALLGRIND
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#endif

#define MAXH 16
#define MAXQ 8
#define NTH (4 + 2 * MAXQ)

typedef struct {
    /* loop */
    double n, nsub, Ts, h, q, u_max, x0, v0, x_lo, x_hi, fext;
    /* plant header */
    double m, kf, b;
    /* cogging */
    double w, nh, ab[2 * MAXH];
    /* Karnopp */
    double fc, fs, vs, fb, dv, tau;
    /* DCARC */
    double cTs, k1, ks1, eps, delta_d, sf_gain, omega, nq, thM;
    double gamma[NTH], theta0[NTH], tmin[NTH], tmax[NTH];
} Case;

typedef struct { double xa, sa, ca; } Anchor;

static const double S3 = -1.0 / 6, S5 = 1.0 / 120, S7 = -1.0 / 5040, S9 = 1.0 / 362880, S11 = -1.0 / 39916800;
static const double C2 = -1.0 / 2, C4 = 1.0 / 24, C6 = -1.0 / 720, C8 = 1.0 / 40320, C10 = -1.0 / 3628800;

static inline double net_force(const Case *c, const Anchor *an, double x, double v, double f)
{
    /* cogging: sin/cos of the fundamental near the anchor, then the recurrence */
    double d = c->w * (x - an->xa), s1, c1;
    if (fabs(d) < 0.1) {
        double d2 = d * d;
        double sd = d * (1.0 + d2 * (S3 + d2 * (S5 + d2 * (S7 + d2 * (S9 + d2 * S11)))));
        double cd = 1.0 + d2 * (C2 + d2 * (C4 + d2 * (C6 + d2 * (C8 + d2 * C10))));
        s1 = an->sa * cd + an->ca * sd;
        c1 = an->ca * cd - an->sa * sd;
    } else {
        s1 = sin(c->w * x);
        c1 = cos(c->w * x);
    }
    int n = (int)c->nh;
    double s = s1, co = c1;
    double fcog = c->ab[0] * s + c->ab[1] * co;
    for (int k = 1; k < n; k++) {
        double sn = s * c1 + co * s1, cn = co * c1 - s * s1;
        s = sn;
        co = cn;
        fcog += c->ab[2 * k] * s + c->ab[2 * k + 1] * co;
    }
    f -= fcog;
    /* Karnopp friction (last: it balances the others) */
    if (fabs(v) > c->dv) {
        double fr = c->fc + c->fb * fabs(v);
        if (c->fs != 0.0) {
            double r = v / c->vs;
            fr += c->fs * exp(-r * r);
        }
        f -= v > 0.0 ? fr : -fr;
    } else {
        double need = f + c->m * v / c->tau;
        double fstat = c->fc + c->fs;
        if (need > fstat) need = fstat;
        else if (need < -fstat) need = -fstat;
        f -= need;
    }
    return f;
}

static void rk4_interval(const Case *c, double *xs, double u, int nsub, double h)
{
    Anchor an = {xs[0], sin(c->w * xs[0]), cos(c->w * xs[0])};
    double x = xs[0], v = xs[1];
    double ku = c->kf * u, b = c->b, im = 1.0 / c->m, fe = c->fext;
    for (int i = 0; i < nsub; i++) {
        double a1 = net_force(c, &an, x, v, ku + fe - b * v) * im;
        double x2 = x + 0.5 * h * v, v2 = v + 0.5 * h * a1;
        double a2 = net_force(c, &an, x2, v2, ku + fe - b * v2) * im;
        double x3 = x + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
        double a3 = net_force(c, &an, x3, v3, ku + fe - b * v3) * im;
        double x4 = x + h * v3, v4 = v + h * a3;
        double a4 = net_force(c, &an, x4, v4, ku + fe - b * v4) * im;
        x += h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
        v += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    xs[0] = x;
    xs[1] = v;
}

typedef struct {
    int started;
    double e_prev, p_prev;
    double theta[NTH], phi_prev[NTH], dphi_prev[NTH], phi[NTH], dphi[NTH], inc[NTH];
} DState;

/* DCARC, eqs (12), (24), (27), (30)-(31), (35) */
static double dcarc_step(const Case *c, DState *st, double y, double v, const double *ref, double *sig)
{
    int q = (int)c->nq, n = 4 + 2 * q;
    double Ts = c->cTs, k1 = c->k1;
    if (!st->started)
        for (int i = 0; i < n; i++) st->theta[i] = c->theta0[i];
    double e = y - ref[0];
    double de = v - ref[1];
    double pk = de + k1 * e;
    double yd = ref[0], vd = ref[1], ad = ref[2], jd = ref[3];
    double gv = c->sf_gain * vd;
    double sfv = 0.6366197723675814 * atan(gv), dsfv = 0.6366197723675814 * c->sf_gain / (1.0 + gv * gv);
    double *phi = st->phi, *dphi = st->dphi;
    phi[0] = -ad; dphi[0] = -jd;
    phi[1] = -vd; dphi[1] = -ad;
    phi[2] = -sfv; dphi[2] = -dsfv * ad;
    for (int i = 0; i < q; i++) {
        double kw = (i + 1) * c->omega;
        double s = sin(kw * yd), co = cos(kw * yd);
        phi[3 + 2 * i] = -s; dphi[3 + 2 * i] = -kw * co * vd;
        phi[4 + 2 * i] = -co; dphi[4 + 2 * i] = kw * s * vd;
    }
    phi[3 + 2 * q] = 1.0; dphi[3 + 2 * q] = 0.0;
    if (st->started) {
        double h2 = 0.5 * Ts, pp = st->p_prev;
        for (int i = 0; i < n; i++) st->inc[i] = c->gamma[i] * h2 * (st->phi_prev[i] * pp + phi[i] * pk);
        for (int i = 0; i < n; i++) {   /* eq (35): clip to the bounds, a NaN increment skipped */
            double x = st->theta[i] + st->inc[i];
            if (x != x) continue;
            st->theta[i] = x > c->tmax[i] ? c->tmax[i] : (x < c->tmin[i] ? c->tmin[i] : x);
        }
    }
    double ua = 0.0, nphi2 = 0.0;
    for (int i = 0; i < n; i++) {
        ua -= phi[i] * st->theta[i];
        nphi2 += phi[i] * phi[i];
    }
    double us1 = -c->ks1 * pk;
    double hh = c->thM * sqrt(nphi2) + c->delta_d;
    double us2 = -hh * hh * pk / (4.0 * c->eps);
    for (int i = 0; i < n; i++) {
        st->phi_prev[i] = phi[i];
        st->dphi_prev[i] = dphi[i];
        sig[5 + i] = st->theta[i];
    }
    st->e_prev = e;
    st->p_prev = pk;
    st->started = 1;
    sig[0] = pk; sig[1] = ua; sig[2] = us1 + us2; sig[3] = us2; sig[4] = de;
    return ua + us1 + us2;
}

typedef struct { double *state, *y, *v, *u, *ua, *sig; int nsig; } Record;

/* returns the number of samples run (n unless the run stopped) */
static long run_loop(const Case *c, const double *ref, Record *out)
{
    long n = (long)c->n;
    int nsub = (int)c->nsub, nsig = out->nsig;
    double h = c->h, Ts = h * nsub, xs[2] = {c->x0, c->v0}, y_prev = 0.0, sig[5 + NTH];
    DState st;
    memset(&st, 0, sizeof st);
    memset(sig, 0, sizeof sig);
    for (long k = 0; k < n; k++) {
        out->state[2 * k] = xs[0];
        out->state[2 * k + 1] = xs[1];
        double y = c->q == 0.0 ? xs[0] : c->q * floor(xs[0] / c->q + 0.5);
        double vd = k == 0 ? 0.0 : (y - y_prev) / Ts;
        y_prev = y;
        double u = dcarc_step(c, &st, y, vd, ref + 4 * k, sig);
        out->y[k] = y;
        out->v[k] = vd;
        out->u[k] = u;
        for (int j = 0; j < nsig; j++) out->sig[(long)nsig * k + j] = sig[j];
        if (!isfinite(u)) return k;
        double us = fmin(fmax(u, -c->u_max), c->u_max);
        out->ua[k] = us;
        rk4_interval(c, xs, us, nsub, h);
        if (!isfinite(xs[0]) || !isfinite(xs[1])) return k;
        if (xs[0] < c->x_lo || xs[0] > c->x_hi) return k;
    }
    out->state[2 * n] = xs[0];
    out->state[2 * n + 1] = xs[1];
    return n;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s IN OUT REPEATS [callgrind]\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) { perror(argv[1]); return 2; }
    Case c;
    if (fread(&c, sizeof c, 1, f) != 1) { fprintf(stderr, "%s: short header\n", argv[1]); return 2; }
    long n = (long)c.n;
    double *ref = malloc(sizeof(double) * 4 * n);
    if (fread(ref, sizeof(double), 4 * n, f) != (size_t)(4 * n)) { fprintf(stderr, "%s: short reference\n", argv[1]); return 2; }
    fclose(f);
    int nsig = 5 + 4 + 2 * (int)c.nq;
    Record out = {malloc(sizeof(double) * 2 * (n + 1)), malloc(sizeof(double) * n), malloc(sizeof(double) * n),
                  malloc(sizeof(double) * n), malloc(sizeof(double) * n), malloc(sizeof(double) * nsig * n), nsig};
    int repeats = atoi(argv[3]);
    long ran = 0;
    if (argc > 4 && strcmp(argv[4], "callgrind") == 0) {
        CALLGRIND_START_INSTRUMENTATION;
        ran = run_loop(&c, ref, &out);
        CALLGRIND_STOP_INSTRUMENTATION;
        printf("%ld\n", ran);
    } else {
        double *walls = malloc(sizeof(double) * (repeats > 0 ? repeats : 1));
        for (int r = 0; r < repeats; r++) {
            struct timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            ran = run_loop(&c, ref, &out);
            clock_gettime(CLOCK_MONOTONIC, &t1);
            walls[r] = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
        }
        qsort(walls, repeats, sizeof(double), cmp);
        printf("%ld %.9f\n", ran, walls[repeats / 2]);
    }
    FILE *o = fopen(argv[2], "wb");
    if (!o) { perror(argv[2]); return 2; }
    fwrite(out.y, sizeof(double), ran, o);
    fwrite(out.state + 2 * ran, sizeof(double), 2, o);
    fclose(o);
    return ran == n ? 0 : 1;
}
