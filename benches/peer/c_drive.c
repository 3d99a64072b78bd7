/* Drives the C reference (single_track.h) on the same maneuvers as
 * fmu_drive.c, without FMI calls or outputs: the 60 s sine steer and
 * cruising, one st_do_step per 1 ms communication point. Its loops are
 * functions of their own (noinline) so that callgrind can count them alone
 * (--toggle-collect=drive_*).
 *
 *   c_drive sine|cruise STEPS
 *
 * Prints "key value" lines: steps, accepted, rejected, rhs (the solver's
 * counters) and final_state (x, y, v, beta, psi, w_z). */
#include "single_track.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define STEP 1e-3
#define RTOL 1e-6
#define ATOL 1e-8
#define PI 3.14159265358979323846

static void advance(st_solver *S, const st_inputs *u, long k)
{
    if (st_do_step(S, u, (k + 1) * STEP)) {
        fprintf(stderr, "c_drive: the solver failed at t = %g s\n", S->t);
        exit(1);
    }
}

__attribute__((noinline)) void drive_sine(st_solver *S, long steps)
{
    st_inputs u = {0, 0, 0.0885, 0, 4};
    for (long k = 0; k < steps; k++) {
        u.delta = 0.03 * sin(2 * PI * 0.5 * (k * STEP));
        advance(S, &u, k);
    }
}

__attribute__((noinline)) void drive_cruise(st_solver *S, long steps)
{
    const st_inputs u = {0, 0, 0.3, 0, 4};
    for (long k = 0; k < steps; k++)
        advance(S, &u, k);
}

int main(int argc, char **argv)
{
    int sine = argc > 1 && strcmp(argv[1], "sine") == 0;
    if (argc < 3 || !(sine || strcmp(argv[1], "cruise") == 0)) {
        fprintf(stderr, "usage: c_drive sine|cruise STEPS\n");
        return 2;
    }
    long steps = atol(argv[2]);
    st_params p;
    st_model M;
    st_solver S;
    st_params_default(&p);
    st_model_init(&M, &p);
    double y0[ST_N] = {0, 0, sine ? 20.0 : 30.0, 0, 0, 0};
    st_solver_init(&S, &M, RTOL, ATOL, 0.0, y0);
    if (sine)
        drive_sine(&S, steps);
    else
        drive_cruise(&S, steps);
    printf("steps %ld\naccepted %ld\nrejected %ld\nrhs %ld\n", steps,
           S.n_accept, S.n_reject, S.n_rhs);
    printf("final_state");
    for (int i = 0; i < ST_N; i++)
        printf(" %.17g", S.y[i]);
    printf("\n");
    return 0;
}
