// arrays3.cpp: FMI 3.0 Float64 arrays over the slave's scalars (FMI 3.0, section 2.2.6.2;
// compiled into fmi3_python.cpp).
//
// The slave names its arrays with fmi3_arrays() -> [(value reference, element value
// references or None, number of values)] (fmus/common/fmi3_arrays.py), read once at
// instantiation.  An array of elements is a view: fmi3GetFloat64 and fmi3SetFloat64 of
// its value reference get and set those Reals, in order, as fmi2GetReal and fmi2SetReal
// do; so the FMI 3.0 form computes with the same variables as the FMI 2.0 one.  An array
// without elements is computed by the slave when it is got: fmi3_get_array(reference)
// -> its values, row-major; it cannot be set.  A call without arrays, or to an FMU that
// has none, is one fmi2GetReal or fmi2SetReal, as before.
#include "slave_calls3.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace pyfmi {
namespace {

// The values `vr` stand for: each scalar one, each array its size; `arrays`: whether any is one.
size_t values_of(const Host3* host, const fmi3ValueReference* vr, size_t n, bool& arrays) {
    size_t total = 0;
    arrays = false;
    for (size_t i = 0; !host->arrays.empty() && i < n; i++) {
        auto it = host->arrays.find(vr[i]);
        arrays = arrays || it != host->arrays.end();
        total += it == host->arrays.end() ? 1 : it->second.size();
    }
    return arrays ? total : n;
}

fmi3Status wrong_count(fmi3Instance instance, const char* name, size_t nValues, size_t expected) {
    return status3(without_python(static_cast<fmi2Component>(instance), [&](Instance* in) {
        report(in, fmi2Error, std::string(name) + ": " + std::to_string(nValues) + " values were passed for " +
                              std::to_string(expected) + " (the scalars and the arrays' elements asked for)");
        return fmi2Error;
    }));
}

// The computed array `vr`'s `n` values from the slave.
fmi2Status computed_values(fmi3Instance instance, fmi3ValueReference vr, size_t n, fmi3Float64* values) {
    const char* call_name = "fmi3GetFloat64";
    return with_python(static_cast<fmi2Component>(instance), call_name, [&](Instance* in) {
        PyObject* reference = api.PyLong_FromUnsignedLong(vr);
        fmi2Status status = fmi2OK;
        PyObject* r = reference ? call_slave(in, call_name, "fmi3_get_array", reference, nullptr, status) : nullptr;
        xdecref(reference);
        if (!r) return status == fmi2OK ? failure(in, call_name, "fmi3_get_array") : status;
        std::string why;
        bool ok = floats_from(r, n, values, why);
        decref(r);
        if (!ok) return failure(in, call_name, "fmi3_get_array", "array " + std::to_string(vr) + ": " + why);
        drain(in);
        return fmi2OK;
    });
}

// One (value reference, elements or None, size) of fmi3_arrays() into `array`.
bool array_entry(PyObject* item, fmi3ValueReference& vr, Array3& array, std::string& why) {
    PyObject* fields = api.PySequence_Fast(item, "an array entry is not a sequence");
    if (!fields) return false;
    bool ok = PySequence_Fast_GET_SIZE(fields) == 3;
    if (!ok) why = "an array entry is not (reference, elements, size)";
    PyObject** f = PySequence_Fast_ITEMS(fields);
    long reference = ok ? api.PyLong_AsLong(f[0]) : -1;
    long size = ok ? api.PyLong_AsLong(f[2]) : -1;
    ok = ok && reference >= 0 && size > 0 && !api.PyErr_Occurred();
    if (ok && f[1] != api.None) {
        PyObject* elements = api.PySequence_Fast(f[1], "an array's elements are not a sequence");
        ok = elements != nullptr;
        for (Py_ssize_t i = 0; ok && i < PySequence_Fast_GET_SIZE(elements); i++) {
            long e = api.PyLong_AsLong(PySequence_Fast_ITEMS(elements)[i]);
            ok = e >= 0 && !api.PyErr_Occurred();
            array.elements.push_back(static_cast<fmi3ValueReference>(e));
        }
        xdecref(elements);
        ok = ok && array.elements.size() == static_cast<size_t>(size);
    } else {
        array.computed = static_cast<size_t>(size);
    }
    vr = static_cast<fmi3ValueReference>(reference);
    decref(fields);
    if (!ok && why.empty()) why = "an array entry's references or size are not valid";
    return ok;
}

// The slave's arrays, at instantiation, into its host (a slave without fmi3_arrays has none).
fmi2Status read_arrays(fmi2Component c) {
    const char* call_name = "fmi3InstantiateCoSimulation";
    return with_python(c, call_name, [&](Instance* in) {
        Host3* host = static_cast<Host3*>(in->callbacks.componentEnvironment);
        PyObject* f = optional_attribute(in->slave, "fmi3_arrays");
        if (!f) return fmi2OK;
        decref(f);
        fmi2Status status = fmi2OK;
        PyObject* r = call_slave(in, call_name, "fmi3_arrays", nullptr, nullptr, status);
        if (!r) return status == fmi2OK ? failure(in, call_name, "fmi3_arrays") : status;
        PyObject* seq = api.PySequence_Fast(r, "fmi3_arrays() did not return a sequence");
        decref(r);
        if (!seq) return failure(in, call_name, "fmi3_arrays");
        std::string why;
        bool ok = true;
        for (Py_ssize_t i = 0; ok && i < PySequence_Fast_GET_SIZE(seq); i++) {
            fmi3ValueReference vr = 0;
            Array3 array;
            ok = array_entry(PySequence_Fast_ITEMS(seq)[i], vr, array, why);
            if (ok) host->arrays[vr] = std::move(array);
        }
        decref(seq);
        if (!ok) return failure(in, call_name, "fmi3_arrays", why);
        drain(in);
        return fmi2OK;
    });
}

}  // namespace
}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                       size_t nValueReferences, fmi3Float64 values[], size_t nValues) {
    Host3* host = host_of(instance);
    if (!host) return fmi3Error;
    bool arrays = false;
    size_t expected = values_of(host, valueReferences, nValueReferences, arrays);
    if (expected != nValues) return wrong_count(instance, "fmi3GetFloat64", nValues, expected);
    if (!arrays)
        return status3(fmi2GetReal(instance, valueReferences, nValueReferences, values));
    // Runs of scalars and views are one fmi2GetReal each; a computed array is the slave's call.
    std::vector<fmi3ValueReference> run;
    size_t filled = 0;
    fmi2Status worst = fmi2OK;
    auto flush = [&]() {
        if (run.empty()) return fmi2OK;
        fmi2Status s = fmi2GetReal(instance, run.data(), run.size(), values + filled);
        filled += run.size();
        run.clear();
        return s;
    };
    for (size_t i = 0; i < nValueReferences && worst <= fmi2Warning; i++) {
        auto it = host->arrays.find(valueReferences[i]);
        if (it == host->arrays.end()) {
            run.push_back(valueReferences[i]);
        } else if (!it->second.computed) {
            run.insert(run.end(), it->second.elements.begin(), it->second.elements.end());
        } else {
            worst = std::max(worst, flush());
            if (worst > fmi2Warning) break;
            worst = std::max(worst, computed_values(instance, it->first, it->second.computed, values + filled));
            filled += it->second.computed;
        }
    }
    if (worst <= fmi2Warning) worst = std::max(worst, flush());
    return status3(worst);
}

PYFMI_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                       size_t nValueReferences, const fmi3Float64 values[], size_t nValues) {
    Host3* host = host_of(instance);
    if (!host) return fmi3Error;
    bool arrays = false;
    size_t expected = values_of(host, valueReferences, nValueReferences, arrays);
    if (expected != nValues) return wrong_count(instance, "fmi3SetFloat64", nValues, expected);
    if (!arrays)
        return status3(fmi2SetReal(instance, valueReferences, nValueReferences, values));
    std::vector<fmi3ValueReference> expanded;
    expanded.reserve(expected);
    for (size_t i = 0; i < nValueReferences; i++) {
        auto it = host->arrays.find(valueReferences[i]);
        if (it == host->arrays.end()) {
            expanded.push_back(valueReferences[i]);
        } else if (!it->second.computed) {
            expanded.insert(expanded.end(), it->second.elements.begin(), it->second.elements.end());
        } else {
            return status3(without_python(static_cast<fmi2Component>(instance), [&](Instance* in) {
                report(in, fmi2Error, "fmi3SetFloat64: value reference " + std::to_string(it->first) +
                                      " is an output array, which cannot be set");
                return fmi2Error;
            }));
        }
    }
    return status3(fmi2SetReal(instance, expanded.data(), expanded.size(), values));
}
