/* PADOB, Section III.B of the PADOB paper: law (14) + DOB while x_s < 2 x_sp; the decomposition
 * (12)-(13); law (16) with the periodic adaptation (17)-(18) and the phase lead of its memory update
 * (linmotor.control.padob.padob_step).
 * The memory is indexed by the integer sample k (never by the time t). */

/* Python's a % b for b > 0 (the step's indices are >= 0; kept exact for any sign) */
static long lm_mod(long a, long b)
{
    const long r = a % b;
    return r < 0 ? r + b : r;
}

/* forget * sum_i q_i buf[k - N + i], i = -m..m */
static real lm_mem(const real *buf, long k, long N, long L, long m, const real *q, real fg)
{
    real acc = LM_R(0.0);
    long i;
    for (i = -m; i < m + 1; i++) acc += q[i + m] * buf[lm_mod(k - N + i, L)];
    return fg * acc;
}

LM_STEP_SIGNATURE
{
    const real Ts = p->Ts, Mn = p->Mn, Bn = p->Bn, K0 = p->K0, lam = p->lam;
    const long N = (long)p->N, L = (long)p->L, m = (long)p->m, lead = (long)p->lead;
    const real *q = p->q;
    real *tau = s->tau, *aM = s->a_M, *bB = s->b_B;
    real tau_hat, e, de, Sk, a_m, b_b, fg, ta, tm, u;
    int due;
    long i, j, jm;
    (void)t;

#if LM_FLOAT32
    /* the last position exactly, as the DOB's x path keeps it (two floats): a float y_prev would err by
     * up to 7.5 nm per sample in |y_k - y_{k-1}| */
    const double y_last = (double)s->dob[FS_y_hi] + (double)s->dob[FS_y_lo];
#endif
    tau_hat = lm_dob_block(y, u_prev, p->dob, s->dob);
    /* Property 1: total passed trajectory from the measured position */
#if LM_FLOAT32
    {   /* compensated (Kahan) sum: in float, the increments of 0.5 um onto x_s ~ 0.8 m would lose up to
         * 3e-8 m each and move the switch x_s >= 2 x_sp by samples (docs/deploy.md) */
        const real inc = LM_FABS(LM_ERR(y, y_last)) - s->x_s_c;
        const real sum = s->x_s + inc;
        s->x_s_c = (sum - s->x_s) - inc;
        s->x_s = sum;
    }
#else
    s->x_s += LM_FABS(LM_ERR(y, s->y_prev));
#endif
    s->y_prev = (real)y;
    e = LM_ERR(y, ref[RF_pos]);
    de = v - ((real)ref[RF_vel] - p->half_sample * Ts * (real)ref[RF_acc]);
    Sk = de + lam * e;                      /* S of eqs (14), (16) */
    a_m = LM_R(0.0);
    b_b = LM_R(0.0);
    if (p->switch_samples > LM_R(0.5))
        due = (real)k >= p->switch_periods * (real)N;       /* switch = 'samples' */
    else
        due = s->x_s >= p->switch_periods * p->x_sp;        /* switch = 'travel' */
    if (s->phase < LM_R(0.5) && due && k >= N + m + lead) {
        /* switch: eqs (12)-(13) on the DOB output of the last period -> a_M0, b_B0 */
        s->phase = LM_R(1.0);
        s->k_switch = (real)k;
        for (i = k - N - m - lead; i < k; i++) {
            j = lm_mod(i, N);
            jm = lm_mod(N - j, N);
            ta = tau[j];
            tm = tau[jm];
            aM[lm_mod(i, L)] = LM_R(0.5) * (ta + tm);
            bB[lm_mod(i, L)] = LM_R(0.5) * (ta - tm);
        }
    }
    if (s->phase < LM_R(0.5)) {
        /* eq (14) with the DOB */
        tau[lm_mod(k, N)] = tau_hat;
        u = Mn * (real)ref[RF_acc] + Bn * (real)ref[RF_vel] - K0 * Sk - Mn * lam * de + tau_hat;
    } else {
        fg = p->forgetting;
        a_m = lm_mem(aM, k, N, L, m, q, fg) - p->K1 * Sk;   /* eq (17) */
        b_b = lm_mem(bB, k, N, L, m, q, fg) - p->K2 * Sk;   /* eq (18) */
        /* the memory: S(k) updates the slot `lead` samples back (lead = 0: a_M(k), b_B(k) themselves) */
        j = k - lead;
        aM[lm_mod(j, L)] = lm_mem(aM, j, N, L, m, q, fg) - p->K1 * Sk;
        bB[lm_mod(j, L)] = lm_mem(bB, j, N, L, m, q, fg) - p->K2 * Sk;
        u = -K0 * Sk - Mn * lam * de + Bn * v + Mn * (real)ref[RF_acc] + a_m + b_b;   /* eq (16) */
    }
    s->sig[G(tau_hat)] = tau_hat;
    s->sig[G(a_M)] = a_m;
    s->sig[G(b_B)] = b_b;
    s->sig[G(S)] = Sk;
    s->sig[G(phase)] = s->phase;
    s->sig[G(x_s)] = s->x_s;
    return u;
}

static void lm_init(const params_t *p, state_t *s)
{
    (void)p;
    lm_dob_init(s->dob);
}
