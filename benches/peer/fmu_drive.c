/* Drives the packaged FMU's binary natively, as an importer does, on the
 * maneuvers of the C reference's bench: instantiate, set up the experiment
 * (tolerance 1e-6), initialise, then at each 1 ms communication point
 * fmi2SetReal of the inputs that change, fmi2DoStep and fmi2GetReal of every
 * Real output. Its loops are functions of their own (noinline) so that
 * callgrind can count them alone (--toggle-collect=drive_*).
 *
 *   fmu_drive BINARY GUID MANEUVER STEPS VR_DELTA VR_PHI VR_V VR_GEAR OUTPUTS STATES [stats]
 *
 * MANEUVER: sine (delta = 0.03 sin(2 pi 0.5 t) from 20 m/s, gear 4,
 * phi 0.0885), cruise (30 m/s, gear 4, phi 0.3, no input set during the
 * run), cruise-set (the same, with fmi2SetReal(phi) before each step), or
 * time: the wall times of both, measured as the C reference's bench.c
 * measures its own (STEPS is then ignored).
 * OUTPUTS and STATES are comma-separated value references: every Real output,
 * and the six states x, y, v, beta, psi, w_z. With "stats" the instance logs
 * (loggingOn) and the solver's per-step statistics are summed.
 * Prints "key value" lines: steps (or with time step_cruise_ns and
 * maneuver_s), final_state, and with stats accepted, rejected and
 * evaluations. */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2_api.h"

enum { CO_SIMULATION = 1, MAX_OUTPUTS = 64, STATES = 6 };
#define STEP 1e-3
#define TOLERANCE 1e-6
#define PI 3.14159265358979323846

static set_real_fn set_real;
static get_real_fn get_real;
static do_step_fn do_step;
static fmi2ValueReference outputs[MAX_OUTPUTS];
static size_t n_outputs;
static double values[MAX_OUTPUTS];
static volatile double sink;

/* The solver's statistics, summed from the messages "step to t = ... s:
 * A steps accepted, R rejected, E evaluations". */
static long accepted, rejected, evaluations, step_messages;

static void logger(void *env, const char *instance, int status,
                   const char *category, const char *message, ...)
{
    (void)env, (void)instance, (void)status, (void)category;
    char text[1024];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    const char *colon = strstr(text, "s: ");
    long a, r, e;
    if (strncmp(text, "step to t = ", 12) == 0 && colon &&
        sscanf(colon + 3, "%ld steps accepted, %ld rejected, %ld evaluations",
               &a, &r, &e) == 3) {
        accepted += a, rejected += r, evaluations += e, step_messages++;
    }
}

static void fail(const char *what, long k)
{
    fprintf(stderr, "fmu_drive: %s failed at step %ld\n", what, k);
    exit(1);
}

static void step_and_read(fmi2Component c, long k)
{
    if (do_step(c, k * STEP, STEP, 1))
        fail("fmi2DoStep", k);
    if (get_real(c, outputs, n_outputs, values))
        fail("fmi2GetReal", k);
    sink += values[0];
}

__attribute__((noinline)) void drive_sine(fmi2Component c,
                                          fmi2ValueReference vr_delta,
                                          long first, long steps)
{
    for (long k = first; k < first + steps; k++) {
        double delta = 0.03 * sin(2 * PI * 0.5 * (k * STEP));
        if (set_real(c, &vr_delta, 1, &delta))
            fail("fmi2SetReal(delta)", k);
        step_and_read(c, k);
    }
}

__attribute__((noinline)) void drive_cruise(fmi2Component c, long first,
                                            long steps)
{
    for (long k = first; k < first + steps; k++)
        step_and_read(c, k);
}

__attribute__((noinline)) void drive_cruise_set(fmi2Component c,
                                                fmi2ValueReference vr_phi,
                                                long first, long steps)
{
    const double phi = 0.3;
    for (long k = first; k < first + steps; k++) {
        if (set_real(c, &vr_phi, 1, &phi))
            fail("fmi2SetReal(phi)", k);
        step_and_read(c, k);
    }
}

static double median(double *x, int n)
{
    qsort(x, n, sizeof *x, compare_doubles);
    return x[n / 2];
}

/* The functions the driver calls besides the stepping. */
static instantiate_fn instantiate;
static setup_fn setup;
static lifecycle_fn enter, leave;
static set_integer_fn set_integer;
static free_fn free_instance;
static const char *guid;
static fmi2ValueReference vr_delta, vr_phi, vr_v, vr_gear;

/* A new instance, initialised for the sine steer or for cruising. */
static fmi2Component start(int sine, int logging)
{
    fmi2CallbackFunctions callbacks = {logging ? logger : NULL, NULL, NULL, NULL, NULL};
    fmi2Component c = instantiate("drive", CO_SIMULATION, guid, NULL, &callbacks,
                                  0, logging);
    if (!c) {
        fprintf(stderr, "fmu_drive: fmi2Instantiate returned null\n");
        exit(1);
    }
    double v0 = sine ? 20.0 : 30.0, phi = sine ? 0.0885 : 0.3;
    int gear = 4;
    if (setup(c, 1, TOLERANCE, 0.0, 0, 0.0) || enter(c) ||
        set_real(c, &vr_v, 1, &v0) || set_real(c, &vr_phi, 1, &phi) ||
        set_integer(c, &vr_gear, 1, &gear) || leave(c)) {
        fprintf(stderr, "fmu_drive: the initialisation failed\n");
        exit(1);
    }
    return c;
}

/* The times of bench.c, measured the same way: step_cruise_ns (per
 * repetition a new instance, 100 untimed steps, 1000 timed; the median over
 * 7 runs of the mean over 20 repetitions) and maneuver_s (the median of 7
 * sine steers, from the initialised instance to the last step). */
static void measure_times(const fmi2ValueReference *states, double *y)
{
    enum { RUNS = 7, REPS = 20, WARM_UP = 100, TIMED = 1000 };
    double t[RUNS];
    for (int run = 0; run < RUNS; run++) {
        double total = 0;
        for (int r = 0; r < REPS; r++) {
            fmi2Component c = start(0, 0);
            drive_cruise(c, 0, WARM_UP);
            double t0 = now();
            drive_cruise(c, WARM_UP, TIMED);
            total += now() - t0;
            free_instance(c);
        }
        t[run] = total / ((double)REPS * TIMED);
    }
    printf("step_cruise_ns %.1f\n", 1e9 * median(t, RUNS));
    for (int run = 0; run < RUNS; run++) {
        fmi2Component c = start(1, 0);
        double t0 = now();
        drive_sine(c, vr_delta, 0, 60000);
        t[run] = now() - t0;
        if (get_real(c, states, STATES, y))
            fail("fmi2GetReal(states)", 60000);
        free_instance(c);
    }
    printf("maneuver_s %.6f\n", median(t, RUNS));
}

int main(int argc, char **argv)
{
    if (argc < 11) {
        fprintf(stderr, "usage: fmu_drive BINARY GUID sine|cruise|cruise-set|time STEPS "
                        "VR_DELTA VR_PHI VR_V VR_GEAR OUTPUTS STATES [stats]\n");
        return 2;
    }
    guid = argv[2];
    const char *maneuver = argv[3];
    long steps = atol(argv[4]);
    vr_delta = atoi(argv[5]), vr_phi = atoi(argv[6]), vr_v = atoi(argv[7]),
    vr_gear = atoi(argv[8]);
    n_outputs = parse_list(argv[9], outputs, MAX_OUTPUTS);
    fmi2ValueReference states[STATES];
    if (parse_list(argv[10], states, STATES) != STATES) {
        fprintf(stderr, "fmu_drive: STATES takes the 6 value references of x, y, v, beta, psi, w_z\n");
        return 2;
    }
    int stats = argc > 11 && strcmp(argv[11], "stats") == 0;
    int sine = strcmp(maneuver, "sine") == 0, timing = strcmp(maneuver, "time") == 0;
    if (!sine && !timing && strcmp(maneuver, "cruise") != 0 &&
        strcmp(maneuver, "cruise-set") != 0) {
        fprintf(stderr, "fmu_drive: the maneuver is sine, cruise, cruise-set or time, not %s\n",
                maneuver);
        return 2;
    }

    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "fmu_drive: %s\n", dlerror());
        return 1;
    }
    instantiate = (instantiate_fn)symbol("fmu_drive", library, "fmi2Instantiate");
    setup = (setup_fn)symbol("fmu_drive", library, "fmi2SetupExperiment");
    enter = (lifecycle_fn)symbol("fmu_drive", library, "fmi2EnterInitializationMode");
    leave = (lifecycle_fn)symbol("fmu_drive", library, "fmi2ExitInitializationMode");
    set_integer = (set_integer_fn)symbol("fmu_drive", library, "fmi2SetInteger");
    free_instance = (free_fn)symbol("fmu_drive", library, "fmi2FreeInstance");
    set_real = (set_real_fn)symbol("fmu_drive", library, "fmi2SetReal");
    get_real = (get_real_fn)symbol("fmu_drive", library, "fmi2GetReal");
    do_step = (do_step_fn)symbol("fmu_drive", library, "fmi2DoStep");

    double y[STATES];
    if (timing) {
        measure_times(states, y);
    } else {
        fmi2Component c = start(sine, stats);
        if (sine)
            drive_sine(c, vr_delta, 0, steps);
        else if (strcmp(maneuver, "cruise") == 0)
            drive_cruise(c, 0, steps);
        else
            drive_cruise_set(c, vr_phi, 0, steps);
        if (get_real(c, states, STATES, y))
            fail("fmi2GetReal(states)", steps);
        free_instance(c);
        printf("steps %ld\n", steps);
    }
    if (stats)
        printf("accepted %ld\nrejected %ld\nevaluations %ld\nstep_messages %ld\n",
               accepted, rejected, evaluations, step_messages);
    printf("final_state");
    for (int i = 0; i < STATES; i++)
        printf(" %.17g", y[i]);
    printf("\n");
    return 0;
}
