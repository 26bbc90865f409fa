// direct_store.cpp: binding a slave's value stores and finding references in
// them (direct_store.hpp).
#include "direct_store.hpp"

namespace pyfmi {

namespace {

// position[vr] = p for each {vr: p} of a slave's index dict; false (and nothing
// bound) if an entry is not a pair of non-negative ints.  A reference from 65536
// on is left out: it takes the Python call.
bool bind_positions(PyObject* index, std::vector<Py_ssize_t>& position) {
    Py_ssize_t at = 0;
    PyObject *key, *value;
    while (api.PyDict_Next(index, &at, &key, &value)) {
        long vr = api.PyLong_AsLong(key);
        long p = api.PyLong_AsLong(value);
        if (api.PyErr_Occurred() || vr < 0 || p < 0) {
            api.PyErr_Clear();
            position.clear();
            return false;
        }
        if (vr >= 65536) continue;
        if (position.size() <= static_cast<size_t>(vr)) position.resize(static_cast<size_t>(vr) + 1, -1);
        position[static_cast<size_t>(vr)] = p;
    }
    return true;
}

}  // namespace

void bind_store(PyObject* slave, Methods& m) {
    PyObject* store = optional_attribute(slave, "fmi_direct_store");
    if (!store) return;
    if (PyTuple_Check(store) && PyTuple_GET_SIZE(store) == 4) {
        PyObject* reals = PyTuple_GET_ITEM(store, 0);
        PyObject* integers = PyTuple_GET_ITEM(store, 2);
        if (PyList_Check(reals) && PyList_Check(integers) && PyDict_Check(PyTuple_GET_ITEM(store, 1)) &&
            PyDict_Check(PyTuple_GET_ITEM(store, 3)) &&
            bind_positions(PyTuple_GET_ITEM(store, 1), m.reals.position) &&
            bind_positions(PyTuple_GET_ITEM(store, 3), m.integers.position)) {
            Py_INCREF(reals);
            Py_INCREF(integers);
            m.reals.list = reals;
            m.integers.list = integers;
        } else {
            m.reals.position.clear();
            m.integers.position.clear();
        }
    }
    decref(store);
}

bool store_positions(const Store& store, PyTypeObject* type, const fmi2ValueReference* vr, size_t n,
                     std::vector<Py_ssize_t>& at) {
    if (!store.list) return false;
    Py_ssize_t size = PyList_GET_SIZE(store.list);
    at.resize(n);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= store.position.size()) return false;
        Py_ssize_t p = store.position[vr[i]];
        if (p < 0 || p >= size || !is_exact(PyList_GET_ITEM(store.list, p), type)) return false;
        at[i] = p;
    }
    return true;
}

}  // namespace pyfmi
