// value_lists.cpp: the Python lists of a get or set call (value_lists.hpp).
#include "value_lists.hpp"

#include <cstring>

namespace pyfmi {

namespace {

// A new reference to the int object of a value reference (kept per instance).
PyObject* vr_object(Instance* in, fmi2ValueReference vr) {
    if (vr < 65536u) {
        if (vr >= in->vr_objects.size()) in->vr_objects.resize(vr + 1, nullptr);
        PyObject*& slot = in->vr_objects[vr];
        if (!slot) slot = api.PyLong_FromUnsignedLong(vr);
        if (slot) Py_INCREF(slot);
        return slot;
    }
    return api.PyLong_FromUnsignedLong(vr);
}

}  // namespace

PyObject* vr_list(Instance* in, VrList* cache, size_t& next, const fmi2ValueReference* vr, size_t n) {
    size_t slot = LIST_CACHE;
    bool cacheable = true;
    for (size_t i = 0; i < n; i++)
        if (vr[i] >= 65536u) cacheable = false;
    if (cacheable) {
        for (size_t k = 0; k < LIST_CACHE; k++) {
            VrList& e = cache[k];
            if (!e.list || e.vrs.size() != n || std::memcmp(e.vrs.data(), vr, n * sizeof *vr) != 0) continue;
            bool intact = Py_REFCNT(e.list) == 1 && PyList_GET_SIZE(e.list) == static_cast<Py_ssize_t>(n);
            for (size_t i = 0; intact && i < n; i++)
                intact = PyList_GET_ITEM(e.list, i) == in->vr_objects[vr[i]];
            if (intact) {
                Py_INCREF(e.list);
                return e.list;
            }
            clear(e.list);   // kept or changed by the slave: let it go, and build a new one here
            slot = k;
            break;
        }
    }
    PyObject* list = api.PyList_New(static_cast<Py_ssize_t>(n));
    if (!list) return nullptr;
    for (size_t i = 0; i < n; i++) {
        PyObject* o = vr_object(in, vr[i]);
        if (!o) {
            decref(list);
            return nullptr;
        }
        PyList_SET_ITEM(list, i, o);
    }
    if (cacheable) {
        if (slot == LIST_CACHE) {
            slot = next;
            next = (next + 1) % LIST_CACHE;
        }
        VrList& e = cache[slot];
        clear(e.list);
        e.vrs.assign(vr, vr + n);
        Py_INCREF(list);
        e.list = list;
    }
    return list;
}

bool returned_items(PyObject* r, size_t n, PyObject*& seq, PyObject**& items, std::string& why) {
    if (PyList_Check(r) || PyTuple_Check(r)) {
        Py_INCREF(r);
        seq = r;
    } else {
        seq = api.PySequence_Fast(r, "the getter did not return a sequence");
        if (!seq) return false;
    }
    Py_ssize_t size = PySequence_Fast_GET_SIZE(seq);
    if (size != static_cast<Py_ssize_t>(n)) {
        why = "returned " + std::to_string(size) + " values for " + std::to_string(n) + " value references";
        return false;
    }
    items = PySequence_Fast_ITEMS(seq);
    return true;
}

std::string vr_text(const fmi2ValueReference* vr, size_t i) {
    return "the value of value reference " + std::to_string(vr[i]);
}

}  // namespace pyfmi
