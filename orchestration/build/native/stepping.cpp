// stepping.cpp: the co-simulation run of an instance: fmi2SetupExperiment,
// initialization mode, fmi2DoStep, fmi2Terminate and the status queries.
#include "fmi_call.hpp"
#include "instance.hpp"
#include "logging.hpp"
#include "python_api.hpp"

#include <cstdio>
#include <cstring>

namespace pyfmi {

namespace {

// An FMI call that calls one method of the slave with no argument.
fmi2Status no_argument_call(fmi2Component c, const char* fmi_call, PyObject* Methods::*method, const char* name) {
    return with_python(c, fmi_call, [&](Instance* in) {
        PyObject* f = in->m.*method;
        if (!f) return missing(in, fmi_call, name);
        PyObject* r = call(f);
        if (!r) return failure(in, fmi_call, name);
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

}  // namespace

}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                            fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    return with_python(c, "fmi2SetupExperiment", [&](Instance* in) {
        if (!in->m.setup_experiment) return missing(in, "fmi2SetupExperiment", "setup_experiment");
        in->last_successful_time = startTime;
        PyObject* start = api.PyFloat_FromDouble(startTime);
        PyObject* stop = stopTimeDefined ? api.PyFloat_FromDouble(stopTime) : (Py_INCREF(api.None), api.None);
        PyObject* tol = toleranceDefined ? api.PyFloat_FromDouble(tolerance) : (Py_INCREF(api.None), api.None);
        PyObject* r = start && stop && tol ? call(in->m.setup_experiment, start, stop, tol) : nullptr;
        xdecref(start); xdecref(stop); xdecref(tol);
        if (!r) return failure(in, "fmi2SetupExperiment", "setup_experiment");
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return no_argument_call(c, "fmi2EnterInitializationMode", &Methods::enter_initialization_mode,
                            "enter_initialization_mode");
}

PYFMI_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return no_argument_call(c, "fmi2ExitInitializationMode", &Methods::exit_initialization_mode,
                            "exit_initialization_mode");
}

PYFMI_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    return no_argument_call(c, "fmi2Terminate", &Methods::terminate, "terminate");
}

PYFMI_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                   fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return with_python(c, "fmi2DoStep", [&](Instance* in) {
        if (!in->m.do_step) return missing(in, "fmi2DoStep", "do_step");
        // The step size is usually the same at every step: keep its float object.
        if (!in->step_size || std::memcmp(&in->step_size_value, &communicationStepSize, sizeof(double)) != 0) {
            clear(in->step_size);
            in->step_size = api.PyFloat_FromDouble(communicationStepSize);
            in->step_size_value = communicationStepSize;
        }
        PyObject* t = api.PyFloat_FromDouble(currentCommunicationPoint);
        PyObject* r = t && in->step_size ? call(in->m.do_step, t, in->step_size) : nullptr;
        xdecref(t);
        if (!r) return failure(in, "fmi2DoStep", "do_step");
        int accepted = api.PyObject_IsTrue(r);
        decref(r);
        if (accepted < 0) return failure(in, "fmi2DoStep", "do_step", "its result has no truth value");
        size_t said = drain(in);
        if (accepted) {
            in->last_successful_time = currentCommunicationPoint + communicationStepSize;
            return fmi2OK;
        }
        in->last_successful_time = currentCommunicationPoint;
        in->wants_to_terminate = true;
        if (!said) {
            char text[160];
            std::snprintf(text, sizeof text, "fmi2DoStep: do_step(%.9g, %.9g) returned False: the step is refused",
                          currentCommunicationPoint, communicationStepSize);
            report(in, fmi2Discard, text);
        }
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return not_supported(c, "fmi2CancelStep"); }

PYFMI_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetStatus (steps are never asynchronous)", fmi2Discard);
}

PYFMI_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    return without_python(c, [&](Instance* in) {
        if (s == fmi2LastSuccessfulTime && value) {
            *value = in->last_successful_time;
            return fmi2OK;
        }
        report(in, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetIntegerStatus", fmi2Discard);
}

PYFMI_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    return without_python(c, [&](Instance* in) {
        if (s == fmi2Terminated && value) {
            *value = in->wants_to_terminate ? fmi2True : fmi2False;
            return fmi2OK;
        }
        report(in, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated is available");
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetStringStatus", fmi2Discard);
}
