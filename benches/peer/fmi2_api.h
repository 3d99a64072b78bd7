/* The FMI 2.0 types and function types the drivers of this folder use,
 * declared as the FMI 2.0 standard's fmi2TypesPlatform.h and
 * fmi2FunctionTypes.h declare them (only what the drivers call), and the
 * helpers both drivers load a binary, read their arguments and time runs
 * with. */
#ifndef FMI2_API_H
#define FMI2_API_H

#include <dlfcn.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef void (*fmi2CallbackLogger)(void *, const char *, int, const char *,
                                   const char *, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, int);
    void *componentEnvironment;
} fmi2CallbackFunctions;
typedef fmi2Component (*instantiate_fn)(const char *, int, const char *,
                                        const char *,
                                        const fmi2CallbackFunctions *, int, int);
typedef int (*setup_fn)(fmi2Component, int, double, double, int, double);
typedef int (*lifecycle_fn)(fmi2Component);
typedef void (*free_fn)(fmi2Component);
typedef int (*set_real_fn)(fmi2Component, const fmi2ValueReference *, size_t,
                           const double *);
typedef int (*get_real_fn)(fmi2Component, const fmi2ValueReference *, size_t,
                           double *);
typedef int (*set_integer_fn)(fmi2Component, const fmi2ValueReference *,
                              size_t, const int *);
typedef int (*do_step_fn)(fmi2Component, double, double, int);

/* Reads a comma-separated list of value references into `vrs`; how many. */
static inline size_t parse_list(const char *text, fmi2ValueReference *vrs,
                                size_t max)
{
    size_t n = 0;
    while (*text && n < max) {
        char *end;
        vrs[n++] = (fmi2ValueReference)strtoul(text, &end, 10);
        if (end == text)
            break;
        text = *end == ',' ? end + 1 : end;
    }
    return n;
}

/* The function `name` that `library` exports; else `program` says so and exits. */
static inline void *symbol(const char *program, void *library, const char *name)
{
    void *f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "%s: the binary does not export %s\n", program, name);
        exit(1);
    }
    return f;
}

/* Monotonic wall-clock time [s]. */
static inline double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* qsort's order of doubles, for the medians of the timed runs. */
static inline int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

#endif
