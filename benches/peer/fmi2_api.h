/* The FMI 2.0 types and function types the drivers of this folder use,
 * declared as the FMI 2.0 standard's fmi2TypesPlatform.h and
 * fmi2FunctionTypes.h declare them (only what the drivers call). */
#ifndef FMI2_API_H
#define FMI2_API_H

#include <stddef.h>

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

#endif
