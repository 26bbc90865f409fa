// fmi3_python.cpp: the FMI 3.0 co-simulation entry points of the same wrapper, over
// its FMI 2.0 functions (fmi2_python.cpp, compiled into this unit too): one Python
// slave, one set of calls, two standards.
//
// What FMI 3.0 adds is said here in FMI 2.0's terms (FMI 3.0, sections 4.2 and 4.3):
//  * fmi3InstantiateCoSimulation is fmi2Instantiate with a logger that forwards to the
//    host's fmi3LogMessageCallback, and the resource path made a file URI;
//  * fmi3EnterInitializationMode is fmi2SetupExperiment and fmi2EnterInitializationMode;
//  * fmi3DoStep is fmi2DoStep: our slaves never return early nor ask for event mode,
//    and a refused step (fmi2Discard) asks the host to terminate;
//  * event mode, which a host may use, is where a slave with input clocks takes their
//    ticks (clocks3.cpp: fmi3SetClock, fmi3UpdateDiscreteStates, the clocks' intervals
//    and shifts); for any other slave it has nothing to update;
//  * Float64, Int32, Boolean and String are fmi2 Real, Integer, Boolean and String;
//    a Float64 array is a view of the slave's Reals or computed by it (arrays3.cpp);
//    other arrays (nValues other than the number of references) are refused.
// Every other FMI 3.0 function logs that it is not supported (not_provided3.cpp).
#include "fmi2_python.cpp"

#include "fmi3_call.hpp"
#include "clocks3.cpp"
#include "arrays3.cpp"

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace pyfmi {
namespace {

// The FMI 2.0 logger of an FMI 3.0 instance: the printf format expanded, then passed on.
void forward_log(fmi2ComponentEnvironment environment, fmi2String, fmi2Status status, fmi2String category,
                 fmi2String format, ...) {
    Host3* host = static_cast<Host3*>(environment);
    if (!host || !host->log || !format) return;
    va_list args;
    va_start(args, format);
    char buffer[1024];
    int n = std::vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    std::string text = n < 0 ? std::string(format) : std::string(buffer, std::min<size_t>(n, sizeof buffer - 1));
    host->log(host->environment, status3(status), category ? category : "", text.c_str());
}

// A resource path as the file URI fmi2Instantiate takes ('%' and ' ' escaped).
std::string file_uri(const char* path) {
    std::string uri = "file://";
    for (const char* p = path; p && *p; p++) {
        if (*p == '%') uri += "%25";
        else if (*p == ' ') uri += "%20";
        else uri += *p;
    }
    return uri;
}

fmi3Status scalars_only(fmi3Instance instance, const char* name, size_t nValueReferences, size_t nValues) {
    if (nValueReferences == nValues) return fmi3OK;
    return status3(without_python(static_cast<fmi2Component>(instance), [&](Instance* in) {
        report(in, fmi2Error, std::string(name) + ": every variable of this FMU is a scalar, but " +
                              std::to_string(nValues) + " values were passed for " +
                              std::to_string(nValueReferences) + " value references");
        return fmi2Error;
    }));
}

}  // namespace
}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT const char* fmi3GetVersion(void) { return fmi3Version; }

PYFMI_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                                            const fmi3String categories[]) {
    return status3(fmi2SetDebugLogging(instance, loggingOn ? fmi2True : fmi2False, nCategories, categories));
}

PYFMI_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference[], size_t, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback) {
    (void)earlyReturnAllowed;   // no step returns early: either is fine
    Host3* host = new (std::nothrow) Host3{instanceEnvironment, logMessage};
    if (!host) return nullptr;
    fmi2CallbackFunctions callbacks{forward_log, std::calloc, std::free, nullptr, host};
    std::string uri = file_uri(resourcePath);
    fmi2Component c = fmi2Instantiate(instanceName, fmi2CoSimulation, instantiationToken, uri.c_str(), &callbacks,
                                      visible ? fmi2True : fmi2False, loggingOn ? fmi2True : fmi2False);
    if (!c) {
        delete host;
        return nullptr;
    }
    if (tell_event_mode(c, eventModeUsed) > fmi2Warning || read_arrays(c) > fmi2Warning) {
        fmi2FreeInstance(c);
        delete host;
        return nullptr;
    }
    return c;
}

PYFMI_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                                       fmi3Boolean, fmi3InstanceEnvironment environment,
                                                       fmi3LogMessageCallback logMessage) {
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError", "this FMU is co-simulation only");
    return nullptr;
}

PYFMI_EXPORT fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean, fmi3InstanceEnvironment environment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback, fmi3LockPreemptionCallback,
    fmi3UnlockPreemptionCallback) {
    if (logMessage) logMessage(environment, fmi3Error, "logStatusError", "this FMU is co-simulation only");
    return nullptr;
}

PYFMI_EXPORT void fmi3FreeInstance(fmi3Instance instance) {
    Host3* host = host_of(instance);
    fmi2FreeInstance(instance);
    delete host;
}

PYFMI_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                                    fmi3Float64 tolerance, fmi3Float64 startTime,
                                                    fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    fmi2Status s = fmi2SetupExperiment(instance, toleranceDefined ? fmi2True : fmi2False, tolerance, startTime,
                                       stopTimeDefined ? fmi2True : fmi2False, stopTime);
    return status3(s > fmi2Warning ? s : std::max(s, fmi2EnterInitializationMode(instance)));
}

PYFMI_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    return status3(fmi2ExitInitializationMode(instance));
}

PYFMI_EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    return as_instance(static_cast<fmi2Component>(instance)) ? fmi3OK : fmi3Error;
}

PYFMI_EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
    return as_instance(static_cast<fmi2Component>(instance)) ? fmi3OK : fmi3Error;
}

PYFMI_EXPORT fmi3Status fmi3Terminate(fmi3Instance instance) { return status3(fmi2Terminate(instance)); }

PYFMI_EXPORT fmi3Status fmi3Reset(fmi3Instance instance) { return status3(fmi2Reset(instance)); }

PYFMI_EXPORT fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                                   fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                   fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation,
                                   fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
    fmi2Status s = fmi2DoStep(instance, currentCommunicationPoint, communicationStepSize,
                              noSetFMUStatePriorToCurrentPoint ? fmi2True : fmi2False);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (terminateSimulation) *terminateSimulation = s == fmi2Discard ? fmi3True : fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = s <= fmi2Warning ? currentCommunicationPoint + communicationStepSize
                                               : currentCommunicationPoint;
    return status3(s);
}

PYFMI_EXPORT fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, fmi3Int32 values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3GetInt32", nValueReferences, nValues);
    return s != fmi3OK ? s : status3(fmi2GetInteger(instance, valueReferences, nValueReferences, values));
}

PYFMI_EXPORT fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const fmi3Int32 values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3SetInt32", nValueReferences, nValues);
    return s != fmi3OK ? s : status3(fmi2SetInteger(instance, valueReferences, nValueReferences, values));
}

PYFMI_EXPORT fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                       size_t nValueReferences, fmi3Boolean values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3GetBoolean", nValueReferences, nValues);
    if (s != fmi3OK) return s;
    std::vector<fmi2Boolean> got(nValueReferences);
    fmi2Status r = fmi2GetBoolean(instance, valueReferences, nValueReferences, got.data());
    for (size_t i = 0; r <= fmi2Warning && i < nValueReferences; i++) values[i] = got[i] != fmi2False;
    return status3(r);
}

PYFMI_EXPORT fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                       size_t nValueReferences, const fmi3Boolean values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3SetBoolean", nValueReferences, nValues);
    if (s != fmi3OK) return s;
    std::vector<fmi2Boolean> set(values, values + nValueReferences);
    return status3(fmi2SetBoolean(instance, valueReferences, nValueReferences, set.data()));
}

PYFMI_EXPORT fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, fmi3String values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3GetString", nValueReferences, nValues);
    return s != fmi3OK ? s : status3(fmi2GetString(instance, valueReferences, nValueReferences, values));
}

PYFMI_EXPORT fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                      size_t nValueReferences, const fmi3String values[], size_t nValues) {
    fmi3Status s = scalars_only(instance, "fmi3SetString", nValueReferences, nValues);
    return s != fmi3OK ? s : status3(fmi2SetString(instance, valueReferences, nValueReferences, values));
}

PYFMI_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
    return status3(fmi2GetFMUstate(instance, FMUState));
}

PYFMI_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    return status3(fmi2SetFMUstate(instance, FMUState));
}

PYFMI_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState* FMUState) {
    return status3(fmi2FreeFMUstate(instance, FMUState));
}

PYFMI_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t* size) {
    return status3(fmi2SerializedFMUstateSize(instance, FMUState, size));
}

PYFMI_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                              fmi3Byte serializedState[], size_t size) {
    return status3(fmi2SerializeFMUstate(instance, FMUState, reinterpret_cast<fmi2Byte*>(serializedState), size));
}

PYFMI_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                                size_t size, fmi3FMUState* FMUState) {
    return status3(fmi2DeSerializeFMUstate(instance, reinterpret_cast<const fmi2Byte*>(serializedState), size,
                                           FMUState));
}

// The functions this FMU does not provide.
#include "not_provided3.cpp"
