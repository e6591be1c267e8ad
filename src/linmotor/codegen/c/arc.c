/* ARC (eqs (12)-(22)) and DCARC (eqs (24)-(37)) of the DCARC paper, with the discontinuous
 * projection of eq (35) (linmotor.control.arc.arc_step, linmotor.control.projection). */

/* S_f(v) and dS_f/dv: kind 0 = (2/pi) arctan(gain v), 1 = tanh(gain v) */
static void lm_shape(real v, real gain, long kind, real *sfv, real *dsfv)
{
    const real gv = gain * v;
    real th;
    if (kind == 0) {
        *sfv = LM_R(0.6366197723675814) * LM_ATAN(gv);
        *dsfv = LM_R(0.6366197723675814) * gain / (LM_R(1.0) + gv * gv);
        return;
    }
    th = LM_TANH(gv);
    *sfv = th;
    *dsfv = gain * (LM_R(1.0) - th * th);
}

/* phi_d of eq (24) and its exact time derivative (for eq (37)) */
static void lm_regressor_desired(real yd, real vd, real ad, real jd, const params_t *p, real *phi, real *dphi)
{
    const long q = (long)p->harmonics;
    const real w = p->omega;
    real sfv, dsfv, kw, sn, cs;
    long i;
    lm_shape(vd, p->sf_gain, (long)p->friction_shape, &sfv, &dsfv);
    phi[TH_M] = -ad; dphi[TH_M] = -jd;
    phi[TH_B] = -vd; dphi[TH_B] = -ad;
    phi[TH_Af] = -sfv; dphi[TH_Af] = -dsfv * ad;
    for (i = 0; i < q; i++) {
        kw = (real)(i + 1) * w;
        sn = LM_SIN(kw * yd);
        cs = LM_COS(kw * yd);
        phi[TH_Ar + 2 * i] = -sn; dphi[TH_Ar + 2 * i] = -kw * cs * vd;
        phi[TH_Ar + 2 * i + 1] = -cs; dphi[TH_Ar + 2 * i + 1] = kw * sn * vd;
    }
    phi[TH_Ar + 2 * q] = LM_R(1.0); dphi[TH_Ar + 2 * q] = LM_R(0.0); /* dn */
}

/* phi of eq (13): [-x2eq', -x2, -S_f(x2), -S_r(x1), 1] with x2eq' = y_d'' - k1 e' */
static void lm_regressor_state(real x1, real x2, real ad, real de, const params_t *p, real *phi)
{
    const long q = (long)p->harmonics;
    const real w = p->omega;
    real sfv, dsfv, kw;
    long i;
    lm_shape(x2, p->sf_gain, (long)p->friction_shape, &sfv, &dsfv);
    phi[TH_M] = -(ad - p->k1 * de);
    phi[TH_B] = -x2;
    phi[TH_Af] = -sfv;
    for (i = 0; i < q; i++) {
        kw = (real)(i + 1) * w;
        phi[TH_Ar + 2 * i] = -LM_SIN(kw * x1);
        phi[TH_Ar + 2 * i + 1] = -LM_COS(kw * x1);
    }
    phi[TH_Ar + 2 * q] = LM_R(1.0); /* dn */
}

/* eq (35) in place: theta_i <- clip(theta_i + increment_i, theta_min_i, theta_max_i); NaN: unchanged */
static void lm_projected_update(real *theta, const real *inc, const real *tmin, const real *tmax, long n)
{
    long i;
    real x;
    for (i = 0; i < n; i++) {
        x = theta[i] + inc[i];
        if (x != x) continue;
        if (x > tmax[i]) x = tmax[i];
        else if (x < tmin[i]) x = tmin[i];
        theta[i] = x;
    }
}

LM_STEP_SIGNATURE
{
    const real Ts = p->Ts, k1 = p->k1;
    const long n = SLEN(theta);
    const int started = s->started > LM_R(0.5);
    real *theta = s->theta, *phi_prev = s->phi_prev, *dphi_prev = s->dphi_prev;
    real *phi = s->phi, *dphi = s->dphi, *inc = s->inc;
    real e, de, pk, h2, ep, pp, a, b, c, ua, nphi2, us1, us2, h;
    long i;
    (void)k; (void)t; (void)u_prev;
    if (!started)
        for (i = 0; i < n; i++) theta[i] = p->theta0[i];

    e = LM_ERR(y, ref[RF_pos]);
    if (p->error_difference > LM_R(0.5) && started)
        de = (e - s->e_prev) / Ts;          /* differencing the tracking error itself */
    else
        de = v - (real)ref[RF_vel];         /* raw: backward difference of y against y_d'(t_k) */
    pk = de + k1 * e;                       /* eq (12) */

    if (p->regressor_desired > LM_R(0.5)) {
        lm_regressor_desired((real)ref[RF_pos], (real)ref[RF_vel], (real)ref[RF_acc], (real)ref[RF_jerk], p, phi,
                             dphi);
    } else {
        lm_regressor_state((real)y, (real)ref[RF_vel] + de, (real)ref[RF_acc], de, p, phi);
        for (i = 0; i < n; i++) dphi[i] = LM_R(0.0);
    }

    if (started) {                          /* eq (35): update theta at t_k from [t_{k-1}, t_k] */
        h2 = LM_R(0.5) * Ts;
        ep = s->e_prev;
        pp = s->p_prev;
        if (p->integration_by_parts > LM_R(0.5)) {  /* eq (37) */
            for (i = 0; i < n; i++) {
                a = k1 * h2 * (phi_prev[i] * ep + phi[i] * e);
                b = phi[i] * e - phi_prev[i] * ep;
                c = h2 * (dphi_prev[i] * ep + dphi[i] * e);
                inc[i] = p->gamma[i] * (a + b - c);
            }
        } else {                            /* eq (35) with tau = phi p */
            for (i = 0; i < n; i++) inc[i] = p->gamma[i] * h2 * (phi_prev[i] * pp + phi[i] * pk);
        }
        lm_projected_update(theta, inc, p->theta_min, p->theta_max, n);
    }

    ua = LM_R(0.0);
    nphi2 = LM_R(0.0);
    for (i = 0; i < n; i++) {
        ua -= phi[i] * theta[i];            /* eq (14) / (24) */
        nphi2 += phi[i] * phi[i];
    }
    us1 = -p->ks1 * pk;                     /* eq (16) / (27) */
    us2 = LM_R(0.0);
    if (p->robust > LM_R(0.5)) {
        h = p->theta_M_norm * LM_SQRT(nphi2) + p->delta_d;   /* eq (21) / (31) */
        us2 = -h * h * pk / (LM_R(4.0) * p->epsilon);        /* eq (22) / (30) */
    }

    for (i = 0; i < n; i++) {
        phi_prev[i] = phi[i];
        dphi_prev[i] = dphi[i];
        s->sig[G(theta) + i] = theta[i];
    }
    s->e_prev = e;
    s->p_prev = pk;
    s->started = LM_R(1.0);
    s->sig[G(p)] = pk;
    s->sig[G(u_a)] = ua;
    s->sig[G(u_s)] = us1 + us2;
    s->sig[G(u_s2)] = us2;
    s->sig[G(de)] = de;
    return ua + us1 + us2;
}
