/* One point of the work-precision diagram: the sine steer of the C
 * reference's bench (v0 = 20 m/s, gear 4, phi 0.0885, delta = 0.03 sin(2 pi
 * 0.5 t) sampled at each communication point and held over the step) at one
 * tolerance and one communication step, driven through the C reference's
 * st_* API or through the packaged FMU's binary (fmi2SetupExperiment with the
 * tolerance, then per step fmi2SetReal(delta), fmi2DoStep, fmi2GetReal of
 * every Real output), against a reference solution.
 *
 *   work_precision c   REFERENCE DURATION STEP RUNS RTOL ATOL
 *   work_precision fmu REFERENCE DURATION STEP RUNS RTOL BINARY GUID
 *                      VR_DELTA VR_PHI VR_V VR_GEAR OUTPUTS STATES
 *
 * REFERENCE is the CSV of benches/python/work_precision_reference.py (t and
 * the six states at every communication point). OUTPUTS and STATES are
 * comma-separated value references: every Real output, and x, y, v, beta,
 * psi, w_z among them. Prints "key value" lines:
 *   seconds      the median over RUNS samples of the wall time of the
 *                maneuver, from the initialised solver or instance to the
 *                last step, each sample the mean of as many maneuvers as take
 *                about 50 ms;
 *   evaluations, accepted, rejected   the solver's counts over the maneuver
 *                (the FMU's from its log, in a first run with logging on);
 *   error        max over the communication points and the states of
 *                |y_i - ref_i| / (nominal_i + |ref_i|), nominal = the model
 *                description's (1, 1, 10, 0.1, 0.1, 0.1). */
#define _POSIX_C_SOURCE 200809L
#include "fmi2_api.h"
#include "single_track.h"
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define PI 3.14159265358979323846
enum { MAX_RUNS = 31, MAX_OUTPUTS = 64, CO_SIMULATION = 1 };
static const double NOMINALS[ST_N] = {1, 1, 10, 0.1, 0.1, 0.1};

static double *reference; /* (steps + 1) x ST_N */
static double *trajectory;
static long steps;
static double step, duration;

static void die(const char *what)
{
    fprintf(stderr, "work_precision: %s\n", what);
    exit(1);
}

static double median(double *x, int n)
{
    qsort(x, n, sizeof *x, compare_doubles);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/* How many maneuvers one timed sample averages: enough for about 50 ms, so
 * that a short maneuver (10 ms steps at a loose tolerance take about 2 ms)
 * is not timed at the resolution of the scheduler. */
static int repetitions_for(double seconds)
{
    double n = ceil(0.05 / (seconds > 1e-6 ? seconds : 1e-6));
    return n < 1 ? 1 : n > 1000 ? 1000 : (int)n;
}

static double steering(long k)
{
    return 0.03 * sin(2 * PI * 0.5 * (k * step));
}

static void read_reference(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        die("cannot open the reference");
    char line[1024];
    if (!fgets(line, sizeof line, f))
        die("the reference is empty");
    reference = malloc((steps + 1) * ST_N * sizeof *reference);
    for (long k = 0; k <= steps; k++) {
        double t, *y = reference + k * ST_N;
        if (fscanf(f, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &y[0], &y[1], &y[2],
                   &y[3], &y[4], &y[5]) != 7)
            die("the reference has fewer rows than communication points");
        if (fabs(t - k * step) > 1e-9)
            die("the reference is on another grid");
    }
    fclose(f);
}

static double error_against_reference(void)
{
    double worst = 0;
    for (long k = 1; k <= steps; k++)
        for (int i = 0; i < ST_N; i++) {
            double r = reference[k * ST_N + i];
            double e = fabs(trajectory[k * ST_N + i] - r) / (NOMINALS[i] + fabs(r));
            if (!(e <= worst))
                worst = e; /* a NaN stays */
        }
    return worst;
}

/* ---- the C reference ---- */

/* One maneuver through the st_* API; its wall time from the initialised solver. */
static double once_c(const st_model *M, st_solver *S, double rtol, double atol)
{
    double y0[ST_N] = {0, 0, 20.0, 0, 0, 0};
    st_solver_init(S, M, rtol, atol, 0.0, y0);
    st_inputs u = {0, 0, 0.0885, 0, 4};
    double t0 = now();
    for (long k = 0; k < steps; k++) {
        u.delta = steering(k);
        if (st_do_step(S, &u, (k + 1) * step))
            die("st_do_step failed");
        memcpy(trajectory + (k + 1) * ST_N, S->y, sizeof S->y);
    }
    return now() - t0;
}

static void run_c(int runs, double rtol, double atol)
{
    st_params p;
    st_model M;
    st_solver S;
    st_params_default(&p);
    st_model_init(&M, &p);
    int repetitions = repetitions_for(once_c(&M, &S, rtol, atol));
    double t[MAX_RUNS];
    for (int run = 0; run < runs; run++) {
        double total = 0;
        for (int r = 0; r < repetitions; r++)
            total += once_c(&M, &S, rtol, atol);
        t[run] = total / repetitions;
    }
    printf("seconds %.9f\nevaluations %ld\naccepted %ld\nrejected %ld\n",
           median(t, runs), S.n_rhs, S.n_accept, S.n_reject);
}

/* ---- the packaged FMU ---- */

static long accepted, rejected, evaluations;

/* Sums the messages "step to t = ... s: A steps accepted, R rejected, E evaluations". */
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
               &a, &r, &e) == 3)
        accepted += a, rejected += r, evaluations += e;
}

static void run_fmu(int runs, double rtol, char **argv)
{
    void *library = dlopen(argv[0], RTLD_NOW | RTLD_LOCAL);
    if (!library)
        die(dlerror());
    const char *guid = argv[1];
    fmi2ValueReference vr_delta = atoi(argv[2]), vr_phi = atoi(argv[3]),
                       vr_v = atoi(argv[4]), vr_gear = atoi(argv[5]);
    fmi2ValueReference outputs[MAX_OUTPUTS], states[ST_N];
    size_t n_outputs = parse_list(argv[6], outputs, MAX_OUTPUTS);
    if (parse_list(argv[7], states, ST_N) != ST_N)
        die("STATES takes the 6 value references of x, y, v, beta, psi, w_z");
    size_t position[ST_N];
    for (int i = 0; i < ST_N; i++) {
        position[i] = n_outputs;
        for (size_t j = 0; j < n_outputs; j++)
            if (outputs[j] == states[i])
                position[i] = j;
        if (position[i] == n_outputs)
            die("a state is not among the outputs");
    }
    instantiate_fn instantiate = (instantiate_fn)symbol("work_precision", library, "fmi2Instantiate");
    setup_fn setup = (setup_fn)symbol("work_precision", library, "fmi2SetupExperiment");
    lifecycle_fn enter = (lifecycle_fn)symbol("work_precision", library, "fmi2EnterInitializationMode");
    lifecycle_fn leave = (lifecycle_fn)symbol("work_precision", library, "fmi2ExitInitializationMode");
    set_integer_fn set_integer = (set_integer_fn)symbol("work_precision", library, "fmi2SetInteger");
    free_fn free_instance = (free_fn)symbol("work_precision", library, "fmi2FreeInstance");
    set_real_fn set_real = (set_real_fn)symbol("work_precision", library, "fmi2SetReal");
    get_real_fn get_real = (get_real_fn)symbol("work_precision", library, "fmi2GetReal");
    do_step_fn do_step = (do_step_fn)symbol("work_precision", library, "fmi2DoStep");

    double t[MAX_RUNS], values[MAX_OUTPUTS];
    /* a first maneuver with logging on for the solver's counts (and to size
     * the samples), then the timed ones */
    int repetitions = 1;
    for (int run = -1; run < runs; run++) {
        int logging = run < 0;
        double total = 0;
        for (int r = 0; r < (logging ? 1 : repetitions); r++) {
            fmi2CallbackFunctions callbacks = {logging ? logger : NULL, NULL, NULL, NULL, NULL};
            fmi2Component c = instantiate("work_precision", CO_SIMULATION, guid, NULL,
                                          &callbacks, 0, logging);
            if (!c)
                die("fmi2Instantiate returned null");
            double v0 = 20.0, phi = 0.0885;
            int gear = 4;
            if (setup(c, 1, rtol, 0.0, 0, 0.0) || enter(c) || set_real(c, &vr_v, 1, &v0) ||
                set_real(c, &vr_phi, 1, &phi) || set_integer(c, &vr_gear, 1, &gear) ||
                leave(c))
                die("the initialisation failed");
            double t0 = now();
            for (long k = 0; k < steps; k++) {
                double delta = steering(k);
                if (set_real(c, &vr_delta, 1, &delta) || do_step(c, k * step, step, 1) ||
                    get_real(c, outputs, n_outputs, values))
                    die("a step failed");
                double *y = trajectory + (k + 1) * ST_N;
                for (int i = 0; i < ST_N; i++)
                    y[i] = values[position[i]];
            }
            total += now() - t0;
            free_instance(c);
        }
        if (logging)
            repetitions = repetitions_for(total);
        else
            t[run] = total / repetitions;
    }
    printf("seconds %.9f\nevaluations %ld\naccepted %ld\nrejected %ld\n",
           median(t, runs), evaluations, accepted, rejected);
}

int main(int argc, char **argv)
{
    int c = argc == 8 && strcmp(argv[1], "c") == 0;
    int fmu = argc == 15 && strcmp(argv[1], "fmu") == 0;
    if (!c && !fmu) {
        fprintf(stderr,
                "usage: work_precision c REFERENCE DURATION STEP RUNS RTOL ATOL\n"
                "       work_precision fmu REFERENCE DURATION STEP RUNS RTOL BINARY GUID "
                "VR_DELTA VR_PHI VR_V VR_GEAR OUTPUTS STATES\n");
        return 2;
    }
    duration = atof(argv[3]);
    step = atof(argv[4]);
    int runs = atoi(argv[5]);
    double rtol = atof(argv[6]);
    if (runs < 1 || runs > MAX_RUNS || !(step > 0) || !(duration >= step) || !(rtol > 0))
        die("RUNS is 1 to 31, STEP, DURATION and RTOL positive, DURATION >= STEP");
    steps = lround(duration / step);
    read_reference(argv[2]);
    trajectory = malloc((steps + 1) * ST_N * sizeof *trajectory);
    if (c)
        run_c(runs, rtol, atof(argv[7]));
    else
        run_fmu(runs, rtol, argv + 7);
    printf("error %.6e\n", error_against_reference());
    return 0;
}
