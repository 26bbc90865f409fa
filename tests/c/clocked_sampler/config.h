/* A sample-and-hold sensor as an FMI 3.0 co-simulation FMU with a periodic input clock:
 * at each tick of `sample` its outputs take the input u and count the tick.  Built on the
 * Reference-FMUs' framework (tests/reference_fmus/source/src), which supplies the FMI
 * functions; this file and model.c are the model. */
#ifndef config_h
#define config_h

#include <stdbool.h>

#define MODEL_IDENTIFIER ClockedSampler
#define INSTANTIATION_TOKEN "{5b1e3c52-6f0a-4d7e-9a51-3c2a8c1d0f42}"

#define CO_SIMULATION

#define EVENT_UPDATE
#define ACTIVATE_CLOCK
#define SET_FLOAT64
#define GET_INT32

#define FIXED_SOLVER_STEP 0.01
#define DEFAULT_STOP_TIME 3

typedef enum {
    vr_time = 0, vr_u = 1, vr_y = 2, vr_samples = 3, vr_sample = 1001
} ValueReference;

typedef struct {
    double u;
    double y;
    int samples;
    bool ticked;
} ModelData;

#endif /* config_h */
