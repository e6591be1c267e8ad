/* The cost of one exported step on this machine (linmotor's `export c --bench`, not part of the
 * exported module). Usage: bench INPUTS N_ROWS CALLS MODE TS; INPUTS holds N_ROWS rows of 7 doubles
 * (y, v, ref[4], u_prev) from a simulated run, cycled; MODE "time" prints the median time per call
 * [ns] over batches of 100 calls, MODE "count" only makes the calls (for callgrind). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "@N@.h"

#define BATCH 100

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static @N@_params P;
static @N@_state S;

int main(int argc, char **argv)
{
    long rows, calls, k, b, nb;
    double *in, *times, Ts, t0;
    volatile double sink = 0.0;
    FILE *f;
    int timed;
    if (argc != 6) return 2;
    rows = atol(argv[2]);
    calls = atol(argv[3]);
    timed = strcmp(argv[4], "time") == 0;
    Ts = atof(argv[5]);
    in = malloc(sizeof(double) * 7 * (size_t)rows);
    f = fopen(argv[1], "rb");
    if (!in || !f || fread(in, sizeof(double) * 7, (size_t)rows, f) != (size_t)rows) return 3;
    fclose(f);
    P = @N@_params_default;
    @N@_init(&P, &S);
    nb = calls / BATCH;
    times = malloc(sizeof(double) * (size_t)(nb > 0 ? nb : 1));
    if (!times) return 3;
    k = 0;
    for (b = 0; b < nb; b++) {
        long j;
        t0 = timed ? now_ns() : 0.0;
        for (j = 0; j < BATCH; j++, k++) {
            const double *r = in + 7 * (k % rows);
            sink += (double)@N@_step(&P, &S, k, (@N@_real)((double)k * Ts), r[0], (@N@_real)r[1], r + 2,
                                      (@N@_real)r[6]);
        }
        if (timed) times[b] = (now_ns() - t0) / BATCH;
    }
    if (timed) {
        qsort(times, (size_t)nb, sizeof(double), cmp);
        printf("%.3f %ld\n", times[nb / 2], nb * BATCH);
    }
    free(times);
    free(in);
    return sink == sink ? 0 : 0;
}
