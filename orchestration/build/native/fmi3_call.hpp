// fmi3_call.hpp: what the FMI 3.0 entry points share: the FMI 3.0 types, the host's
// logger kept beside the instance, and the status of a function not provided.
#ifndef PYFMI_FMI3_CALL_HPP
#define PYFMI_FMI3_CALL_HPP

#include "fmi3Functions.h"
#include "fmi_call.hpp"
#include "instance.hpp"

#include <string>
#include <unordered_map>
#include <vector>

namespace pyfmi {

// A Float64 array of the FMI 3.0 form (arrays3.cpp): a view of the slave's scalars
// `elements` (value references, row-major), or, with `computed` values, one the slave
// computes when it is got (fmi3_get_array).
struct Array3 {
    std::vector<fmi3ValueReference> elements;
    size_t computed = 0;
    size_t size() const { return computed ? computed : elements.size(); }
};

// The FMI 3.0 host's logger; the FMI 2.0 logger the instance calls forwards to it
// (fmi3_python.cpp).  It is the instance's componentEnvironment, which also keeps the
// FMU's arrays by value reference (none: every variable is a scalar).
struct Host3 {
    fmi3InstanceEnvironment environment = nullptr;
    fmi3LogMessageCallback log = nullptr;
    std::unordered_map<fmi3ValueReference, Array3> arrays;
};

// The host of an FMI 3.0 instance; null if it is not one of this library's.
inline Host3* host_of(fmi3Instance instance) {
    Instance* in = as_instance(static_cast<fmi2Component>(instance));
    return in ? static_cast<Host3*>(in->callbacks.componentEnvironment) : nullptr;
}

// An FMI 2.0 status as FMI 3.0 says it (the five shared values are equal; fmi2Pending,
// which a wrapper of ours never returns, is an error).
inline fmi3Status status3(fmi2Status s) { return s <= fmi2Fatal ? static_cast<fmi3Status>(s) : fmi3Error; }

// A function this FMU does not provide: fmi3Error, logged.
inline fmi3Status not_provided3(fmi3Instance instance, const char* name) {
    return status3(not_supported(static_cast<fmi2Component>(instance), name));
}

}  // namespace pyfmi

#endif  // PYFMI_FMI3_CALL_HPP
