// slave_calls3.hpp: what the FMI 3.0 parts share to call a Python method of the slave
// that is looked up at the call (clocks and arrays are rare, or once per step at most):
// the call, a list of value references, and a returned list of floats.
#ifndef PYFMI_SLAVE_CALLS3_HPP
#define PYFMI_SLAVE_CALLS3_HPP

#include "fmi3_call.hpp"
#include "value_lists.hpp"

#include <string>

namespace pyfmi {

// The slave's method `name`, called with `a` (and `b`; none if `a` is null); the
// result as a new reference, or null with the failure reported and its status in `status`.
inline PyObject* call_slave(Instance* in, const char* fmi_call, const char* name, PyObject* a, PyObject* b,
                            fmi2Status& status) {
    PyObject* f = optional_attribute(in->slave, name);
    if (!f) {
        status = missing(in, fmi_call, name);
        return nullptr;
    }
    PyObject* r = a ? call(f, a, b) : call(f);
    decref(f);
    if (!r) status = failure(in, fmi_call, name);
    return r;
}

// The value references as a new Python list of ints.
inline PyObject* references(const fmi3ValueReference* vr, size_t n) {
    return value_list(vr, n, [](fmi3ValueReference v) { return api.PyLong_FromUnsignedLong(v); });
}

// The n floats of the list or tuple `r` into `values`; false, with the reason in `why`.
inline bool floats_from(PyObject* r, size_t n, fmi3Float64* values, std::string& why) {
    PyObject* seq = nullptr;
    PyObject** items = nullptr;
    bool ok = returned_items(r, n, seq, items, why);
    for (size_t i = 0; ok && i < n; i++) {
        values[i] = api.PyFloat_AsDouble(items[i]);
        if (values[i] == -1.0 && api.PyErr_Occurred()) {
            why = "item " + std::to_string(i) + " is not a number";
            ok = false;
        }
    }
    xdecref(seq);
    return ok;
}

}  // namespace pyfmi

#endif  // PYFMI_SLAVE_CALLS3_HPP
