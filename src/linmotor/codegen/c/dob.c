/* PADOB paper eq (14) with the classical linear DOB (+ the integral of S for PI-DOB)
 * (linmotor.control.dob.dob_step). */
LM_STEP_SIGNATURE
{
    const real Ts = p->Ts, Mn = p->Mn, lam = p->lam;
    const real tau_hat = lm_dob_block(y, u_prev, p->dob, s->dob);
    const real e = LM_ERR(y, ref[RF_pos]);
    const real de = v - ((real)ref[RF_vel] - p->half_sample * Ts * (real)ref[RF_acc]);
    const real Sk = de + lam * e;           /* S of eq (14) */
    real u;
    (void)k; (void)t;
    s->int_S += Ts * Sk;
    u = Mn * (real)ref[RF_acc] + p->Bn * (real)ref[RF_vel] - p->K0 * Sk - Mn * lam * de - p->KI * s->int_S + tau_hat;
    s->sig[G(tau_hat)] = tau_hat;
    s->sig[G(S)] = Sk;
    s->sig[G(int_S)] = s->int_S;
    return u;
}

static void lm_init(const params_t *p, state_t *s)
{
    (void)p;
    lm_dob_init(s->dob);
}
