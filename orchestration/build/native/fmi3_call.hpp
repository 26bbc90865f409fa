// fmi3_call.hpp: what the FMI 3.0 entry points share: the FMI 3.0 types, the host's
// logger kept beside the instance, and the status of a function not provided.
#ifndef PYFMI_FMI3_CALL_HPP
#define PYFMI_FMI3_CALL_HPP

#include "fmi3Functions.h"
#include "fmi_call.hpp"
#include "instance.hpp"

#include <string>

namespace pyfmi {

// The FMI 3.0 host's logger; the FMI 2.0 logger the instance calls forwards to it
// (fmi3_python.cpp).  It is the instance's componentEnvironment.
struct Host3 {
    fmi3InstanceEnvironment environment = nullptr;
    fmi3LogMessageCallback log = nullptr;
};

// An FMI 2.0 status as FMI 3.0 says it (the five shared values are equal; fmi2Pending,
// which a wrapper of ours never returns, is an error).
inline fmi3Status status3(fmi2Status s) { return s <= fmi2Fatal ? static_cast<fmi3Status>(s) : fmi3Error; }

// A function this FMU does not provide: fmi3Error, logged.
inline fmi3Status not_provided3(fmi3Instance instance, const char* name) {
    return status3(not_supported(static_cast<fmi2Component>(instance), name));
}

}  // namespace pyfmi

#endif  // PYFMI_FMI3_CALL_HPP
