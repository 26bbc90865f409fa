// direct_store.hpp: a slave's value stores, read and written by the wrapper.
//
// The direct store (a protocol of this wrapper, not of pythonfmu): a slave whose
// attribute fmi_direct_store is (reals, {vr: position}, integers, {vr: position}),
// two lists of Python floats and ints that are its variables' values, lets
// fmi2Get/SetReal and fmi2Get/SetInteger read and write those lists here, under
// the GIL, with no Python call (fmus/common/fmi_slave.py offers it while get_real
// and the others are its own).  A call that names a reference outside the store,
// or meets an item of another type, goes to the slave's method as before.
#ifndef PYFMI_DIRECT_STORE_HPP
#define PYFMI_DIRECT_STORE_HPP

#include "fmi2Functions.h"
#include "instance.hpp"
#include "python_api.hpp"

#include <cstddef>
#include <vector>

namespace pyfmi {

// Binds the slave's fmi_direct_store into m.reals and m.integers; binds
// nothing if it has none, or if it is not of the shape above.
void bind_store(PyObject* slave, Methods& m);

// The store's index of each reference, in `at`; false if one has none (or the
// store is not bound), or its item is not exactly of `type`.
bool store_positions(const Store& store, PyTypeObject* type, const fmi2ValueReference* vr, size_t n,
                     std::vector<Py_ssize_t>& at);

// The new items made by `make` for values at `at`, put in the list only once all
// are made (a failed allocation leaves the store as it was).
template <typename T, typename Make>
bool store_write(Store& store, const std::vector<Py_ssize_t>& at, const T* value, Make make,
                 std::vector<PyObject*>& made) {
    made.assign(at.size(), nullptr);
    for (size_t i = 0; i < at.size(); i++) {
        made[i] = make(value[i]);
        if (!made[i]) {
            for (PyObject*& o : made) xdecref(o);
            api.PyErr_Clear();
            return false;
        }
    }
    for (size_t i = 0; i < at.size(); i++) {
        PyObject* old = PyList_GET_ITEM(store.list, at[i]);
        PyList_SET_ITEM(store.list, at[i], made[i]);
        decref(old);   // a float or an int (store_positions checked): no code runs
    }
    return true;
}

}  // namespace pyfmi

#endif  // PYFMI_DIRECT_STORE_HPP
