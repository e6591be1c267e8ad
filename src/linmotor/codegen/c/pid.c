/* PID with model feedforward, DCARC paper eq (39) (linmotor.control.pid.pid_step). */
#define LM_SF(v, g) (LM_R(0.6366197723675814) * LM_ATAN((g) * (v)))

LM_STEP_SIGNATURE
{
    const real e = LM_ERR(y, ref[RF_pos]);
    const real de = v - (real)ref[RF_vel];
    real vf, uff, ufb;
    (void)k; (void)t; (void)u_prev;
    s->integral += p->Ts * e; /* rectangular integral, includes the current sample */
    vf = p->friction_on_desired > LM_R(0.5) ? (real)ref[RF_vel] : v;
    uff = p->mass_ff * (real)ref[RF_acc] + p->viscous_ff * (real)ref[RF_vel]
          + p->coulomb_ff * LM_SF(vf, p->sf_gain) - p->disturbance_ff;
    ufb = -p->kp * e - p->ki * s->integral - p->kd * de;
    s->sig[G(u_ff)] = uff;
    s->sig[G(integral)] = s->integral;
    return uff + ufb;
}
