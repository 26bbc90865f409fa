// fmi_call.hpp: the frame of every exported FMI function: the component
// checked to be an instance of this library, the GIL held while the body runs
// Python, messages passed to the host's logger once it is released, and the
// wrapper's own running out of memory turned into fmi2Fatal.
#ifndef PYFMI_FMI_CALL_HPP
#define PYFMI_FMI_CALL_HPP

#include "fmi2Functions.h"
#include "instance.hpp"
#include "logging.hpp"
#include "python_api.hpp"

#include <exception>
#include <string>

// Only the FMI 2.0 functions are exported (the build hides everything else).
#define PYFMI_EXPORT extern "C" __attribute__((visibility("default")))

namespace pyfmi {

// One FMI call that runs Python: the instance checked, the GIL held while
// `body` runs, messages logged after it is released.
template <typename Body>
fmi2Status with_python(fmi2Component c, const char* fmi_call, Body&& body) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;       // not an instance of this library: nowhere to log
    Outbox out(in);
    if (!in->slave) {
        report(in, fmi2Fatal, std::string(fmi_call) + ": the instance is unusable");
        return fmi2Fatal;
    }
    try {
        Gil gil;
        return body(in);
    } catch (const std::exception& e) {    // the wrapper's own memory ran out mid-call
        in->outbox.push_back(Message{fmi2Fatal, "logStatusFatal", std::string(fmi_call) + ": " + e.what()});
        return fmi2Fatal;
    }
}

// A call that needs no Python.
template <typename Body>
fmi2Status without_python(fmi2Component c, Body&& body) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;
    Outbox out(in);
    try {
        return body(in);
    } catch (const std::exception& e) {
        in->outbox.push_back(Message{fmi2Fatal, "logStatusFatal", e.what()});
        return fmi2Fatal;
    }
}

// An optional FMI function this FMU does not provide: `status`, logged.
inline fmi2Status not_supported(fmi2Component c, const char* what, fmi2Status status = fmi2Error) {
    return without_python(c, [&](Instance* in) {
        report(in, status, std::string(what) + " is not supported by this FMU");
        return status;
    });
}

}  // namespace pyfmi

#endif  // PYFMI_FMI_CALL_HPP
