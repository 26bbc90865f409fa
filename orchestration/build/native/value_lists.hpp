// value_lists.hpp: the Python lists of a get or set call: the value references
// handed to the slave's method (cached per instance), the values to set, and
// the values a getter returned, checked to be as many as were asked for.
#ifndef PYFMI_VALUE_LISTS_HPP
#define PYFMI_VALUE_LISTS_HPP

#include "fmi2Functions.h"
#include "instance.hpp"
#include "python_api.hpp"

#include <cstddef>
#include <string>

namespace pyfmi {

// The list of value references for a call, as a new reference.  A list from
// an earlier call with the same references is handed out again only if no one
// else holds it (reference count 1: our cache's) and its items are unchanged.
PyObject* vr_list(Instance* in, VrList* cache, size_t& next, const fmi2ValueReference* vr, size_t n);

// A new list of `make(value)` for the n values; null with the exception set.
template <typename T, typename Make>
PyObject* value_list(const T* values, size_t n, Make make) {
    PyObject* list = api.PyList_New(static_cast<Py_ssize_t>(n));
    if (!list) return nullptr;
    for (size_t i = 0; i < n; i++) {
        PyObject* o = make(values[i]);
        if (!o) {
            decref(list);
            return nullptr;
        }
        PyList_SET_ITEM(list, i, o);
    }
    return list;
}

// The items of what a getter returned, checked to be n of them.  `seq` is a
// new reference to release (r itself when it is a list or tuple).
bool returned_items(PyObject* r, size_t n, PyObject*& seq, PyObject**& items, std::string& why);

// "the value of value reference <vr[i]>", for a message about it.
std::string vr_text(const fmi2ValueReference* vr, size_t i);

}  // namespace pyfmi

#endif  // PYFMI_VALUE_LISTS_HPP
