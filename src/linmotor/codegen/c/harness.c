/* The harness around an exported step, for linmotor only (not part of the exported module):
 * the software-in-the-loop call of the simulator's loop, and the hardware-in-the-loop runtime
 * that forms the velocity, filters it, reads the reference row and saturates the input as the
 * simulated loop does (linmotor.sim.loop.run_loop). Everything here is double. */
#include <math.h>
#include <stddef.h>
#include "@N@.h"

long @N@_sizeof(int which)
{
    return which == 0 ? (long)sizeof(@N@_params) : (long)sizeof(@N@_state);
}

/* the loop's call: step, then the signals copied out as double */
double @N@_sil_step(const void *p, void *s, long k, double t, double y, double v, const double *ref,
                    double u_prev, double *sig)
{
    @N@_state *st = (@N@_state *)s;
    const double u = (double)@N@_step((const @N@_params *)p, st, k, (@N@_real)t, y, (@N@_real)v, ref,
                                       (@N@_real)u_prev);
    long i;
    for (i = 0; i < @N@_N_SIGNALS; i++) sig[i] = (double)st->sig[i];
    return u;
}

typedef struct {
    const void *p;        /* the parameters */
    void *s;              /* the state */
    const double *ref;    /* the reference rows, n x 4 */
    long n;               /* rows of ref */
    long k;               /* the next sample */
    double Ts;            /* sample period [s], as the loop computes it */
    const double *vb;     /* velocity filter numerator, nz + 1 */
    const double *va;     /* velocity filter denominator, nz + 1 */
    double *zi;           /* velocity filter state, nz */
    long nz;
    double u_max;         /* input limit */
    long delay;           /* 0 or 1 sample of computation delay */
    double y_prev, u_applied, u_pending;
    double u_cmd;         /* the last commanded input (before saturation) */
    double v;             /* the last velocity estimate */
    long status;          /* 1: past the reference's last row */
} @N@_runtime;

static double lm_rt_iir(double x, const double *b, const double *a, double *zi, long n)
{
    long i;
    double nxt;
    const double yv = b[0] * x + (n > 0 ? zi[0] : 0.0);
    for (i = 0; i < n; i++) {
        nxt = i + 1 < n ? zi[i + 1] : 0.0;
        zi[i] = b[i + 1] * x - a[i + 1] * yv + nxt;
    }
    return yv;
}

/* one sample of hardware in the loop: measured position in, input to apply out (saturated) */
double @N@_runtime_step(@N@_runtime *rt, double y, double t)
{
    const long k = rt->k;
    double vd, u, us;
    if (k >= rt->n) {
        rt->status = 1;
        return NAN;
    }
    vd = k == 0 ? 0.0 : (y - rt->y_prev) / rt->Ts;
    if (rt->nz > 0) vd = lm_rt_iir(vd, rt->vb, rt->va, rt->zi, rt->nz);
    rt->y_prev = y;
    rt->v = vd;
    u = (double)@N@_step((const @N@_params *)rt->p, (@N@_state *)rt->s, k, (@N@_real)t, y, (@N@_real)vd,
                          rt->ref + 4 * k, (@N@_real)rt->u_applied);
    rt->u_cmd = u;
    us = -rt->u_max > u ? -rt->u_max : u;   /* min(max(u, -u_max), u_max) as the loop takes it */
    us = rt->u_max < us ? rt->u_max : us;
    if (rt->delay == 0) {
        rt->u_applied = us;
    } else {
        rt->u_applied = rt->u_pending;
        rt->u_pending = us;
    }
    rt->k = k + 1;
    return us;
}
