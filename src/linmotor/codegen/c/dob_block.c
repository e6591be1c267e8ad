/* One step of a direct-form-II-transposed IIR filter (a[0] == 1), zi updated in place
 * (linmotor.kernels.iir_step). */
static real lm_iir_step(real x, const real *b, const real *a, real *zi, long n)
{
    long i;
    real nxt;
    const real yv = b[0] * x + (n > 0 ? zi[0] : LM_R(0.0));
    for (i = 0; i < n; i++) {
        nxt = i + 1 < n ? zi[i + 1] : LM_R(0.0);
        zi[i] = b[i + 1] * x - a[i + 1] * yv + nxt;
    }
    return yv;
}

/* The view of the block whose header slots start at `at` (linmotor.layout.block). */
#define LM_BLOCK(arr, at) ((arr) + (long)(arr)[(at)])
#define LM_BLOCK_LEN(arr, at) ((long)(arr)[(at) + 1])

/* DOB output tau_hat at t_k (PADOB paper eq (7) filtered by Q): Q[u](t_k) - Q Pn^-1 [y](t_k)
 * (linmotor.control.dob.dob_block); fp: a DOBFilter array, fs: a DOBFilterState array. */
static real lm_dob_block(double y, real u_prev, const real *fp, real *fs)
{
    const real *bu = LM_BLOCK(fp, F_bu), *au = LM_BLOCK(fp, F_au);
    const real *bx = LM_BLOCK(fp, F_bx), *ax = LM_BLOCK(fp, F_ax);
    real *zu = LM_BLOCK(fs, FS_zu), *zx = LM_BLOCK(fs, FS_zx);
    const long n = LM_BLOCK_LEN(fs, FS_zu);
    real qu, qx;
    lm_iir_step(u_prev, bu, au, zu, n);   /* advance with u_{k-1}; b[0] = 0 so zu[0] = Q[u](t_k) */
    qu = n > 0 ? zu[0] : u_prev;
#if LM_FLOAT32
    /* single precision: the x path of the position's increment y_k - y_{k-1} (numerator bxd, the
     * numerator bx divided by its zero at z = 1), the last position kept as two floats: in float the
     * path of the position itself, coefficients ~ Mn / Ts^2, would lose the force in the rounding of
     * its states (docs/deploy.md) */
    {
        const real *bxd = LM_BLOCK(fp, F_bxd);
        const real dy = (real)((y - (double)fs[FS_y_hi]) - (double)fs[FS_y_lo]);
        const real hi = (real)y;
        fs[FS_y_hi] = hi;
        fs[FS_y_lo] = (real)(y - (double)hi);
        qx = lm_iir_step(dy, bxd, ax, zx, LM_BLOCK_LEN(fs, FS_zx));
        (void)bx;
    }
#else
    qx = lm_iir_step(y, bx, ax, zx, LM_BLOCK_LEN(fs, FS_zx));
#endif
    return qu - qx;
}

/* the x path's filter of increments starts at rest (single precision; see lm_dob_block) */
static void lm_dob_init(real *fs)
{
#if LM_FLOAT32
    real *zx = LM_BLOCK(fs, FS_zx);
    long i;
    for (i = 0; i < LM_BLOCK_LEN(fs, FS_zx); i++) zx[i] = LM_R(0.0);
#else
    (void)fs;
#endif
}
