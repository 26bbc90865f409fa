// instance.hpp: what an fmi2Component is here: the host's callbacks and
// settings, the Python slave with its methods (found once, at instantiation),
// its direct stores, and the objects kept from one call to the next.
#ifndef PYFMI_INSTANCE_HPP
#define PYFMI_INSTANCE_HPP

#include "fmi2Functions.h"
#include "logging.hpp"
#include "python_api.hpp"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pyfmi {

constexpr uint32_t INSTANCE_MAGIC = 0x50794649;   // "PyFI"
constexpr size_t LIST_CACHE = 4;                  // value-reference lists kept per direction

// A value-reference list handed to get_real/set_real, kept for the next call
// with the same references.  It is reused only when nobody else holds it and
// its items are still ours, so a slave never sees a list change under it.
struct VrList {
    std::vector<fmi2ValueReference> vrs;
    PyObject* list = nullptr;
};

// A slave's value stores, read and written by the wrapper itself (direct_store.hpp).
// position[vr] is the variable's index in the list, or -1 where it has none.
struct Store {
    PyObject* list = nullptr;
    std::vector<Py_ssize_t> position;
};

struct Methods {
    Store reals;                            // the slave's fmi_direct_store, if it offers one
    Store integers;
    PyObject* setup_experiment = nullptr;
    PyObject* enter_initialization_mode = nullptr;
    PyObject* exit_initialization_mode = nullptr;
    PyObject* do_step = nullptr;
    PyObject* terminate = nullptr;
    PyObject* get_real = nullptr;
    PyObject* set_real = nullptr;
    PyObject* get_integer = nullptr;
    PyObject* set_integer = nullptr;
    PyObject* get_boolean = nullptr;
    PyObject* set_boolean = nullptr;
    PyObject* get_string = nullptr;
    PyObject* set_string = nullptr;
    PyObject* get_fmu_state = nullptr;
    PyObject* set_fmu_state = nullptr;
    PyObject* state_to_bytes = nullptr;     // the class's static methods, as pythonfmu calls them
    PyObject* state_from_bytes = nullptr;
};

struct Instance {
    uint32_t magic = INSTANCE_MAGIC;
    fmi2CallbackFunctions callbacks{};      // copied: the host's struct need not outlive the call
    std::string name;
    std::string resources;
    bool visible = false;
    bool logging_on = false;
    std::vector<std::string> categories;    // fmi2SetDebugLogging's; empty: all

    PyObject* cls = nullptr;                 // the Fmi2Slave subclass
    PyObject* slave = nullptr;               // its instance; null: unusable
    PyObject* log_queue = nullptr;           // slave._get_log_queue(), as pythonfmu keeps it
    Methods m;

    std::vector<PyObject*> vr_objects;       // int objects by value reference
    VrList get_lists[LIST_CACHE];
    VrList set_lists[LIST_CACHE];
    size_t get_next = 0, set_next = 0;
    PyObject* step_size = nullptr;           // the last step size as a float object
    double step_size_value = 0.0;
    std::vector<PyObject*> strings;          // keep fmi2GetString's results alive
    std::vector<Py_ssize_t> positions;       // scratch of the direct store's calls
    std::vector<PyObject*> made;

    double last_successful_time = 0.0;
    bool wants_to_terminate = false;
    std::vector<Message> outbox;             // messages to pass on once the GIL is released
};

// The instance behind a component handle; null if it is not one of this library's.
inline Instance* as_instance(fmi2Component c) {
    Instance* in = static_cast<Instance*>(c);
    return in && in->magic == INSTANCE_MAGIC ? in : nullptr;
}

}  // namespace pyfmi

#endif  // PYFMI_INSTANCE_HPP
