// fmu_state.cpp: FMU states: fmi2GetFMUstate and fmi2SetFMUstate through the
// slave's _get_fmu_state and _set_fmu_state, fmi2FreeFMUstate, and their
// serialisation through the class's _fmu_state_to_bytes and
// _fmu_state_from_bytes, as pythonfmu calls them.
#include "fmi_call.hpp"
#include "instance.hpp"
#include "interpreter.hpp"
#include "logging.hpp"
#include "python_api.hpp"

#include <cstdint>
#include <cstring>
#include <string>

namespace pyfmi {

namespace {

constexpr uint32_t STATE_MAGIC = 0x50795354;      // "PySt"

struct FmuState {
    uint32_t magic = STATE_MAGIC;
    PyObject* state = nullptr;     // what _get_fmu_state returned
    PyObject* bytes = nullptr;     // its serialisation, once asked for
};

FmuState* as_state(fmi2FMUstate s) {
    FmuState* st = static_cast<FmuState*>(s);
    return st && st->magic == STATE_MAGIC ? st : nullptr;
}

// The serialised state (cached in the state: the host asks for the size, then the bytes).
bool state_bytes(Instance* in, FmuState* st, const char* fmi_call, fmi2Status& status) {
    if (st->bytes) return true;
    if (!in->m.state_to_bytes) {
        status = missing(in, fmi_call, "_fmu_state_to_bytes");
        return false;
    }
    PyObject* b = call(in->m.state_to_bytes, st->state);
    if (!b) {
        status = failure(in, fmi_call, "_fmu_state_to_bytes");
        return false;
    }
    if (!PyBytes_Check(b)) {
        decref(b);
        status = failure(in, fmi_call, "_fmu_state_to_bytes", "it did not return bytes");
        return false;
    }
    st->bytes = b;
    return true;
}

}  // namespace

}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    return with_python(c, "fmi2GetFMUstate", [&](Instance* in) {
        if (!in->m.get_fmu_state) return missing(in, "fmi2GetFMUstate", "_get_fmu_state");
        if (!FMUstate) return failure(in, "fmi2GetFMUstate", "_get_fmu_state", "null FMUstate pointer");
        PyObject* state = call(in->m.get_fmu_state);
        if (!state) return failure(in, "fmi2GetFMUstate", "_get_fmu_state");
        FmuState* st = as_state(*FMUstate);   // FMI: a state passed in is overwritten
        if (!st) st = new FmuState;
        clear(st->state);
        clear(st->bytes);
        st->state = state;
        *FMUstate = st;
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    return with_python(c, "fmi2SetFMUstate", [&](Instance* in) {
        if (!in->m.set_fmu_state) return missing(in, "fmi2SetFMUstate", "_set_fmu_state");
        FmuState* st = as_state(FMUstate);
        if (!st) return failure(in, "fmi2SetFMUstate", "_set_fmu_state", "not an FMU state of this FMU");
        PyObject* r = call(in->m.set_fmu_state, st->state);
        if (!r) return failure(in, "fmi2SetFMUstate", "_set_fmu_state");
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    FmuState* st = as_state(*FMUstate);
    if (!st) {
        Outbox out(in);
        report(in, fmi2Error, "fmi2FreeFMUstate: not an FMU state of this FMU");
        return fmi2Error;
    }
    if (python_alive()) {
        Gil gil;
        clear(st->state);
        clear(st->bytes);
    }
    st->magic = 0;
    delete st;
    *FMUstate = nullptr;
    return fmi2OK;
}

PYFMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    return with_python(c, "fmi2SerializedFMUstateSize", [&](Instance* in) {
        FmuState* st = as_state(FMUstate);
        if (!st || !size)
            return failure(in, "fmi2SerializedFMUstateSize", "_fmu_state_to_bytes", "not an FMU state of this FMU");
        fmi2Status status = fmi2OK;
        if (!state_bytes(in, st, "fmi2SerializedFMUstateSize", status)) return status;
        *size = static_cast<size_t>(PyBytes_GET_SIZE(st->bytes));
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                              size_t size) {
    return with_python(c, "fmi2SerializeFMUstate", [&](Instance* in) {
        FmuState* st = as_state(FMUstate);
        if (!st || !serializedState)
            return failure(in, "fmi2SerializeFMUstate", "_fmu_state_to_bytes", "not an FMU state of this FMU");
        fmi2Status status = fmi2OK;
        if (!state_bytes(in, st, "fmi2SerializeFMUstate", status)) return status;
        size_t n = static_cast<size_t>(PyBytes_GET_SIZE(st->bytes));
        if (size < n)
            return failure(in, "fmi2SerializeFMUstate", "_fmu_state_to_bytes",
                           "the buffer has " + std::to_string(size) + " bytes, the state " + std::to_string(n));
        std::memcpy(serializedState, PyBytes_AS_STRING(st->bytes), n);
        if (size > n) std::memset(serializedState + n, 0, size - n);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                                fmi2FMUstate* FMUstate) {
    return with_python(c, "fmi2DeSerializeFMUstate", [&](Instance* in) {
        if (!in->m.state_from_bytes) return missing(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes");
        if (!FMUstate || (!serializedState && size))
            return failure(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes", "null argument");
        PyObject* bytes = api.PyBytes_FromStringAndSize(serializedState, static_cast<Py_ssize_t>(size));
        PyObject* state = bytes ? call(in->m.state_from_bytes, bytes) : nullptr;
        if (!state) {
            xdecref(bytes);
            return failure(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes");
        }
        FmuState* st = as_state(*FMUstate);
        if (!st) st = new FmuState;
        clear(st->state);
        clear(st->bytes);
        st->state = state;
        st->bytes = bytes;
        *FMUstate = st;
        drain(in);
        return fmi2OK;
    });
}
