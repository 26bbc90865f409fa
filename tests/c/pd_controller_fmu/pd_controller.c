/*
 * SubjugatorCPD: a PD controller for Subjugator written in C against the
 * FMI 2.0 headers, with exactly the controller role's interface (the same
 * variable names, causalities and units as SubjugatorSMC; see
 * modelDescription.xml next to this file).  It exists to show that a block
 * of the loop can be replaced by an FMU in another language (issue 4).
 *
 * The law, per degree of freedom i of the body frame (u v w p q r):
 *   e     = eta - eta_d, angles wrapped to [-pi, pi)       world-frame pose error
 *   x_b   = [R123^T e_xyz ; T^-1 e_angles]                eqs 4-5: the error in the body frame
 *   q~    = nu - [R123^T eta_d_dot_xyz ; T^-1 eta_d_dot_angles]   velocity error
 *   s_i   = q~_i + (kp_i / kd_i) x_b_i                    output s_* (not eq 19's s:
 *                                                          the PD's own error combination)
 *   tau_i = -kp_i x_b_i - kd_i q~_i = -kd_i s_i            PD law
 *   f     = sat_107(B^-1 tau)                              eq 14 inverted, IV.B limit
 * The gains place both poles of each nominal axis M_i x'' + kd x' + kp x = 0
 * at -wn_i (critical damping): kp = M_i wn^2, kd = 2 M_i wn.
 *
 * The vehicle constants below are copied from fmus/common/vehicle.py, the
 * source of truth (NOMINAL, mass_matrix_diagonal, allocation_matrix); a C
 * FMU cannot import it.  If vehicle.py changes, change them here.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{6f0c3a52-2d1e-4c6b-9a51-3c0de5a1b7c4}"
#define PI 3.14159265358979323846
#define INCH 0.0254
/* Paper IV.A (vehicle.py LENGTH, WIDTH): 53.37 x 29.1 in; lever arms of eq 14. */
#define VEHICLE_LENGTH (53.37 * INCH)
#define VEHICLE_WIDTH (29.1 * INCH)
/* Paper IV.B (vehicle.py THRUST_MAX): each motor is limited to 107 N. */
#define THRUST_MAX 107.0

/* Nominal mass-matrix diagonal M of eq 10 (rigid body + added mass), kg and
 * kg m^2: repr() of vehicle.mass_matrix_diagonal(NOMINAL). */
static const double MASS_DIAGONAL[6] = {83.43737667822214, 114.87695742602041, 114.87695742602041,
                                        5.078332037814626, 32.19513508130757, 30.50724346965829};
/* Closed-loop natural frequency per axis, rad/s (chosen here, once): 1 rad/s
 * in translation keeps the 7 m initial error of the paper's scenario within
 * the thrust limit for most of the approach; 2 rad/s in rotation keeps the
 * attitude loops faster than the position loops they serve. */
static const double NATURAL_FREQUENCY[6] = {1.0, 1.0, 1.0, 2.0, 2.0, 2.0};

/* Value references, in the order of the controller contract
 * (ControllerPorts, fmus/controller/controller_fmu.py). */
enum {
    VR_POSE_D = 0,    /* x_d y_d z_d roll_d pitch_d yaw_d            */
    VR_RATE_D = 6,    /* *_d_dot                                      */
    VR_ACCEL_D = 12,  /* *_d_ddot (part of the contract; a PD ignores them) */
    VR_NU = 18,       /* u v w p q r                                  */
    VR_ETA = 24,      /* x y z roll pitch yaw                         */
    VR_FORCE = 30,    /* f_xL f_xR f_yT f_yB f_zF f_zB               */
    VR_SURFACE = 36,  /* s_u .. s_r                                   */
    N_VARIABLES = 42,
    N_INPUTS = 30
};

static const char *const NAMES[N_VARIABLES] = {
    "x_d", "y_d", "z_d", "roll_d", "pitch_d", "yaw_d",
    "x_d_dot", "y_d_dot", "z_d_dot", "roll_d_dot", "pitch_d_dot", "yaw_d_dot",
    "x_d_ddot", "y_d_ddot", "z_d_ddot", "roll_d_ddot", "pitch_d_ddot", "yaw_d_ddot",
    "u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw",
    "f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB",
    "s_u", "s_v", "s_w", "s_p", "s_q", "s_r"};

typedef enum { INSTANTIATED, INITIALIZING, STEPPING, TERMINATED } Phase;

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks;
    int logging;
    Phase phase;
    double values[N_VARIABLES];
} Instance;

static void say(Instance *instance, fmi2Status status, const char *category, const char *format, ...) {
    char message[512];
    va_list args;
    if (!instance->callbacks.logger) return;
    if (status == fmi2OK && !instance->logging) return;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    instance->callbacks.logger(instance->callbacks.componentEnvironment, instance->name, status,
                               category, "%s", message);
}

static fmi2Status refuse(Instance *instance, const char *function, const char *why) {
    say(instance, fmi2Error, "logStatusError", "%s: %s: %s", instance->name, function, why);
    return fmi2Error;
}

/* The world-frame angle error wrapped to [-pi, pi), as fmus/common/kinematics.py wrap_angle. */
static double wrap(double angle) {
    double wrapped = fmod(angle + PI, 2.0 * PI);
    if (wrapped < 0.0) wrapped += 2.0 * PI;
    return wrapped - PI;
}

/* R123^T v (eq 4 transposed): a NED vector in the body frame. */
static void ned_to_body(double phi, double theta, double psi, const double v[3], double out[3]) {
    double cphi = cos(phi), sphi = sin(phi), cth = cos(theta), sth = sin(theta);
    double cpsi = cos(psi), spsi = sin(psi);
    double r[3][3] = {
        {cpsi * cth, cpsi * sth * sphi - spsi * cphi, spsi * sphi + cpsi * cphi * sth},
        {spsi * cth, cpsi * cphi + sphi * sth * spsi, sth * spsi * cphi - cpsi * sphi},
        {-sth, cth * sphi, cth * cphi}};
    for (int i = 0; i < 3; i++) out[i] = r[0][i] * v[0] + r[1][i] * v[1] + r[2][i] * v[2];
}

/* T^-1 v (inverse of eq 5): Euler-angle rates (or small angle errors) to body rates. */
static void euler_to_body(double phi, double theta, const double v[3], double out[3]) {
    double cphi = cos(phi), sphi = sin(phi), cth = cos(theta), sth = sin(theta);
    out[0] = v[0] - sth * v[2];
    out[1] = cphi * v[1] + sphi * cth * v[2];
    out[2] = -sphi * v[1] + cphi * cth * v[2];
}

static double saturate(double f) {
    return f > THRUST_MAX ? THRUST_MAX : (f < -THRUST_MAX ? -THRUST_MAX : f);
}

/* The PD law of the header comment: inputs -> motor forces and s. */
static void compute(Instance *instance) {
    double *x = instance->values;
    const double *pose_d = x + VR_POSE_D, *rate_d = x + VR_RATE_D;
    const double *nu = x + VR_NU, *eta = x + VR_ETA;
    double phi = eta[3], theta = eta[4], psi = eta[5];
    double error[6], pose_error[6], desired[6], tau[6];
    for (int i = 0; i < 3; i++) error[i] = eta[i] - pose_d[i];
    for (int i = 3; i < 6; i++) error[i] = wrap(eta[i] - pose_d[i]);
    ned_to_body(phi, theta, psi, error, pose_error);
    euler_to_body(phi, theta, error + 3, pose_error + 3);
    ned_to_body(phi, theta, psi, rate_d, desired);
    euler_to_body(phi, theta, rate_d + 3, desired + 3);
    for (int i = 0; i < 6; i++) {
        double wn = NATURAL_FREQUENCY[i];
        double kp = MASS_DIAGONAL[i] * wn * wn, kd = 2.0 * MASS_DIAGONAL[i] * wn;
        double velocity_error = nu[i] - desired[i];
        x[VR_SURFACE + i] = velocity_error + (kp / kd) * pose_error[i];
        tau[i] = -kd * x[VR_SURFACE + i];
    }
    /* B^-1 of eq 14, with B as in vehicle.allocation_matrix: tau_u = fxL + fxR,
     * tau_r = w/2 (fxL - fxR), tau_v = fyT + fyB, tau_p = w/2 (fyT - fyB),
     * tau_w = -(fzF + fzB), tau_q = L/2 (fzF - fzB). */
    double half_w = VEHICLE_WIDTH / 2.0, half_l = VEHICLE_LENGTH / 2.0;
    x[VR_FORCE + 0] = saturate(0.5 * tau[0] + tau[5] / (2.0 * half_w));
    x[VR_FORCE + 1] = saturate(0.5 * tau[0] - tau[5] / (2.0 * half_w));
    x[VR_FORCE + 2] = saturate(0.5 * tau[1] + tau[3] / (2.0 * half_w));
    x[VR_FORCE + 3] = saturate(0.5 * tau[1] - tau[3] / (2.0 * half_w));
    x[VR_FORCE + 4] = saturate(-0.5 * tau[2] + tau[4] / (2.0 * half_l));
    x[VR_FORCE + 5] = saturate(-0.5 * tau[2] - tau[4] / (2.0 * half_l));
}

/* ------------------------------------------------------------------ common */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    ((Instance *)c)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    const char *name = instanceName ? instanceName : "SubjugatorCPD";
    if (!functions) return NULL;
    if (fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, GUID) != 0) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s: fmi2Instantiate: %s", name,
                              fmuType != fmi2CoSimulation ? "only co-simulation is supported"
                                                          : "the GUID does not match " GUID);
        return NULL;
    }
    Instance *instance = calloc(1, sizeof(Instance));
    if (!instance) return NULL;
    instance->name = malloc(strlen(name) + 1);
    if (!instance->name) {
        free(instance);
        return NULL;
    }
    strcpy(instance->name, name);
    instance->callbacks = *functions;
    instance->logging = loggingOn;
    instance->phase = INSTANTIATED;
    compute(instance);
    return instance;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *instance = c;
    if (!instance) return;
    free(instance->name);
    free(instance);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined;
    (void)tolerance;
    (void)startTime;
    (void)stopTimeDefined;
    (void)stopTime;
    Instance *instance = c;
    if (instance->phase != INSTANTIATED)
        return refuse(instance, "fmi2SetupExperiment", "allowed only after fmi2Instantiate");
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Instance *instance = c;
    if (instance->phase != INSTANTIATED)
        return refuse(instance, "fmi2EnterInitializationMode", "allowed only after fmi2Instantiate");
    instance->phase = INITIALIZING;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *instance = c;
    if (instance->phase != INITIALIZING)
        return refuse(instance, "fmi2ExitInitializationMode", "not in initialization mode");
    compute(instance);
    instance->phase = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    ((Instance *)c)->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Instance *instance = c;
    memset(instance->values, 0, sizeof instance->values);
    instance->phase = INSTANTIATED;
    compute(instance);
    return fmi2OK;
}

/* -------------------------------------------------------------- get / set */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *instance = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARIABLES) {
            char why[128];
            snprintf(why, sizeof why, "no Real variable has value reference %u", (unsigned)vr[i]);
            return refuse(instance, "fmi2GetReal", why);
        }
        value[i] = instance->values[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *instance = c;
    char why[256];
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARIABLES) {
            snprintf(why, sizeof why, "no Real variable has value reference %u", (unsigned)vr[i]);
            return refuse(instance, "fmi2SetReal", why);
        }
        if (vr[i] >= N_INPUTS) {
            snprintf(why, sizeof why, "%s is an output and cannot be set", NAMES[vr[i]]);
            return refuse(instance, "fmi2SetReal", why);
        }
        if (!isfinite(value[i])) {
            snprintf(why, sizeof why, "input %s = %g is not a finite number", NAMES[vr[i]], value[i]);
            return refuse(instance, "fmi2SetReal", why);
        }
    }
    for (size_t i = 0; i < nvr; i++) instance->values[vr[i]] = value[i];
    return fmi2OK;
}

static fmi2Status no_such_type(fmi2Component c, const char *function, size_t nvr) {
    return nvr == 0 ? fmi2OK : refuse(c, function, "this FMU has Real variables only");
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2GetInteger", nvr);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2GetBoolean", nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2GetString", nvr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2SetInteger", nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2SetBoolean", nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    (void)vr;
    (void)value;
    return no_such_type(c, "fmi2SetString", nvr);
}

/* ------------------------------------- capabilities this FMU does not offer */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return refuse(c, "fmi2GetFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return refuse(c, "fmi2SetFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return refuse(c, "fmi2FreeFMUstate", "canGetAndSetFMUstate is false");
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    (void)size;
    return refuse(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate is false");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    (void)state;
    (void)bytes;
    (void)size;
    return refuse(c, "fmi2SerializeFMUstate", "canSerializeFMUstate is false");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state) {
    (void)bytes;
    (void)size;
    (void)state;
    return refuse(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate is false");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return refuse(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)order;
    (void)value;
    return nvr == 0 ? fmi2OK : refuse(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}

/* ----------------------------------------------------------- co-simulation */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)currentCommunicationPoint;
    (void)noSetFMUStatePriorToCurrentPoint;
    Instance *instance = c;
    if (instance->phase != STEPPING) return refuse(instance, "fmi2DoStep", "not initialized");
    if (!(communicationStepSize > 0.0)) {
        char why[128];
        snprintf(why, sizeof why, "communication step size %g must be positive", communicationStepSize);
        return refuse(instance, "fmi2DoStep", why);
    }
    compute(instance);   /* outputs for the end of the step, from the inputs at its start */
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    return refuse(c, "fmi2CancelStep", "fmi2DoStep never returns fmi2Pending");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetStatus", "fmi2DoStep never returns fmi2Pending");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetRealStatus", "fmi2DoStep never returns fmi2Discard");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetIntegerStatus", "no such status");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetBooleanStatus", "no such status");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s;
    (void)value;
    return refuse(c, "fmi2GetStringStatus", "no such status");
}
