// variables.cpp: fmi2Get* and fmi2Set* for the four variable types, one
// getter and one setter over the types of variable_types.hpp.  A call whose
// references are all in the slave's direct store is served from it
// (direct_store.hpp); any other calls the slave's method with a list of the
// references (and, to set, a list of the values).
#include "direct_store.hpp"
#include "fmi_call.hpp"
#include "instance.hpp"
#include "logging.hpp"
#include "python_api.hpp"
#include "value_lists.hpp"
#include "variable_types.hpp"

#include <string>

namespace pyfmi {

namespace {

template <typename Kind>
fmi2Status get_values(fmi2Component c, const fmi2ValueReference* vr, size_t nvr, typename Kind::Value* value) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, Kind::get_call, [&](Instance* in) {
        PyObject* f = in->m.*Kind::getter;
        if (!f) return missing(in, Kind::get_call, Kind::getter_name);
        if (!vr || !value)
            return failure(in, Kind::get_call, Kind::getter_name, "null value-reference or value array");
        if constexpr (Kind::store != nullptr) {
            const Store& store = in->m.*Kind::store;
            if (store_positions(store, api.*Kind::store_type, vr, nvr, in->positions)) {
                bool fits = true;
                for (size_t i = 0; fits && i < nvr; i++)
                    fits = Kind::from_store(PyList_GET_ITEM(store.list, in->positions[i]), value[i]);
                if (fits) return fmi2OK;
                api.PyErr_Clear();   // the slave's own call says what is wrong
            }
        }
        PyObject* vrs = vr_list(in, in->get_lists, in->get_next, vr, nvr);
        PyObject* r = vrs ? call(f, vrs) : nullptr;
        xdecref(vrs);
        if (!r) return failure(in, Kind::get_call, Kind::getter_name);
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nvr, seq, items, why);
        Kind::begin_get(in);
        std::string problem;
        for (size_t i = 0; ok && i < nvr; i++) {
            if (!Kind::from_python(in, items[i], value[i], problem)) {
                why = vr_text(vr, i) + problem;
                ok = false;
            }
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, Kind::get_call, Kind::getter_name, why);
        drain(in);
        return fmi2OK;
    });
}

template <typename Kind>
fmi2Status set_values(fmi2Component c, const fmi2ValueReference* vr, size_t nvr,
                      const typename Kind::Value* value) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    auto make = [](typename Kind::Value v) { return Kind::to_python(v); };
    return with_python(c, Kind::set_call, [&](Instance* in) {
        PyObject* f = in->m.*Kind::setter;
        if (!f) return missing(in, Kind::set_call, Kind::setter_name);
        if (!vr || !value)
            return failure(in, Kind::set_call, Kind::setter_name, "null value-reference or value array");
        if constexpr (Kind::store != nullptr) {
            Store& store = in->m.*Kind::store;
            if (store_positions(store, api.*Kind::store_type, vr, nvr, in->positions) &&
                store_write(store, in->positions, value, make, in->made))
                return fmi2OK;
        }
        PyObject* vrs = vr_list(in, in->set_lists, in->set_next, vr, nvr);
        PyObject* values = vrs ? value_list(value, nvr, make) : nullptr;
        PyObject* r = values ? call(f, vrs, values) : nullptr;
        xdecref(vrs);
        xdecref(values);
        if (!r) return failure(in, Kind::set_call, Kind::setter_name);
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

}  // namespace

}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values<RealType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       fmi2Integer value[]) {
    return get_values<IntegerType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       fmi2Boolean value[]) {
    return get_values<BooleanType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2String value[]) {
    return get_values<StringType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Real value[]) {
    return set_values<RealType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer value[]) {
    return set_values<IntegerType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Boolean value[]) {
    return set_values<BooleanType>(c, vr, nvr, value);
}

PYFMI_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2String value[]) {
    return set_values<StringType>(c, vr, nvr, value);
}
