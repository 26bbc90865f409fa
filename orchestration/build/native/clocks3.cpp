// clocks3.cpp: FMI 3.0's input clocks and event mode, passed to the Python slave
// (FMI 3.0, sections 2.2.9 and 4.2.4; compiled into fmi3_python.cpp).
//
// A slave with clocks has these methods (fmus/common/clocked_slave.py), each called
// with Python lists; a slave without them has no clocks, and event mode has nothing
// to update for it:
//  * fmi3_use_event_mode(used): whether the host runs event mode (at instantiation);
//  * fmi3_set_clocks(references, ticking): fmi3SetClock in event mode;
//  * fmi3_get_clocks(references) -> [bool]: fmi3GetClock;
//  * fmi3_update_discrete_states() -> bool: the ticks taken; False if the slave
//    refused (it has logged why);
//  * fmi3_interval_decimals(references) -> [float] and fmi3_shift_decimals(references)
//    -> [float]: a periodic clock's interval and shift (s), known in initialization mode.
#include "slave_calls3.hpp"

#include <string>

namespace pyfmi {
namespace {

// A method that returns one float per clock: intervals or shifts.
fmi3Status clock_floats(fmi3Instance instance, const char* fmi_call, const char* name,
                        const fmi3ValueReference* vr, size_t n, fmi3Float64* values) {
    return status3(with_python(static_cast<fmi2Component>(instance), fmi_call, [&](Instance* in) {
        if (!vr || !values) return failure(in, fmi_call, name, "null value-reference or value array");
        PyObject* refs = references(vr, n);
        fmi2Status status = fmi2OK;
        PyObject* r = refs ? call_slave(in, fmi_call, name, refs, nullptr, status) : nullptr;
        xdecref(refs);
        if (!r) return status == fmi2OK ? failure(in, fmi_call, name) : status;
        std::string why;
        bool ok = floats_from(r, n, values, why);
        decref(r);
        if (!ok) return failure(in, fmi_call, name, why);
        drain(in);
        return fmi2OK;
    }));
}

// Whether the slave has clocks (then event mode is its own business).
bool has_clocks(Instance* in) {
    PyObject* f = optional_attribute(in->slave, "fmi3_update_discrete_states");
    xdecref(f);
    return f != nullptr;
}

// fmi3InstantiateCoSimulation's eventModeUsed, told to a slave with clocks.
fmi2Status tell_event_mode(fmi2Component c, bool used) {
    return with_python(c, "fmi3InstantiateCoSimulation", [&](Instance* in) {
        if (!has_clocks(in)) return fmi2OK;
        PyObject* flag = api.PyBool_FromLong(used ? 1 : 0);
        fmi2Status status = fmi2OK;
        PyObject* r = flag ? call_slave(in, "fmi3InstantiateCoSimulation", "fmi3_use_event_mode", flag, nullptr,
                                        status) : nullptr;
        xdecref(flag);
        if (!r) return status == fmi2OK ? failure(in, "fmi3InstantiateCoSimulation", "fmi3_use_event_mode") : status;
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

}  // namespace
}  // namespace pyfmi

using namespace pyfmi;

PYFMI_EXPORT fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const fmi3Clock values[]) {
    const char* call_name = "fmi3SetClock";
    return status3(with_python(static_cast<fmi2Component>(instance), call_name, [&](Instance* in) {
        if (!valueReferences || !values) return failure(in, call_name, "fmi3_set_clocks", "null array");
        PyObject* refs = references(valueReferences, nValueReferences);
        PyObject* ticking = refs ? value_list(values, nValueReferences,
                                              [](fmi3Clock v) { return api.PyBool_FromLong(v ? 1 : 0); })
                                 : nullptr;
        fmi2Status status = fmi2OK;
        PyObject* r = ticking ? call_slave(in, call_name, "fmi3_set_clocks", refs, ticking, status) : nullptr;
        xdecref(refs);
        xdecref(ticking);
        if (!r) return status == fmi2OK ? failure(in, call_name, "fmi3_set_clocks") : status;
        decref(r);
        drain(in);
        return fmi2OK;
    }));
}

PYFMI_EXPORT fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, fmi3Clock values[]) {
    const char* call_name = "fmi3GetClock";
    return status3(with_python(static_cast<fmi2Component>(instance), call_name, [&](Instance* in) {
        if (!valueReferences || !values) return failure(in, call_name, "fmi3_get_clocks", "null array");
        PyObject* refs = references(valueReferences, nValueReferences);
        fmi2Status status = fmi2OK;
        PyObject* r = refs ? call_slave(in, call_name, "fmi3_get_clocks", refs, nullptr, status) : nullptr;
        xdecref(refs);
        if (!r) return status == fmi2OK ? failure(in, call_name, "fmi3_get_clocks") : status;
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nValueReferences, seq, items, why);
        for (size_t i = 0; ok && i < nValueReferences; i++) {
            int truth = api.PyObject_IsTrue(items[i]);
            ok = truth >= 0;
            values[i] = truth > 0;
            if (!ok) why = vr_text(valueReferences, i) + " has no truth value";
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, call_name, "fmi3_get_clocks", why);
        drain(in);
        return fmi2OK;
    }));
}

PYFMI_EXPORT fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences, fmi3Float64 intervals[],
                                               fmi3IntervalQualifier qualifiers[]) {
    fmi3Status s = clock_floats(instance, "fmi3GetIntervalDecimal", "fmi3_interval_decimals", valueReferences,
                                nValueReferences, intervals);
    // A periodic clock's interval is fixed for the run: known, and said as changed (first known).
    for (size_t i = 0; s <= fmi3Warning && qualifiers && i < nValueReferences; i++)
        qualifiers[i] = fmi3IntervalChanged;
    return s;
}

PYFMI_EXPORT fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                            size_t nValueReferences, fmi3Float64 shifts[]) {
    return clock_floats(instance, "fmi3GetShiftDecimal", "fmi3_shift_decimals", valueReferences, nValueReferences,
                        shifts);
}

PYFMI_EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean* discreteStatesNeedUpdate,
                                                 fmi3Boolean* terminateSimulation,
                                                 fmi3Boolean* nominalsOfContinuousStatesChanged,
                                                 fmi3Boolean* valuesOfContinuousStatesChanged,
                                                 fmi3Boolean* nextEventTimeDefined, fmi3Float64* nextEventTime) {
    // One call takes every tick: nothing is left to update after it, and the next tick's
    // time is the host's to know (the clocks are input clocks).
    for (fmi3Boolean* flag : {discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged,
                              valuesOfContinuousStatesChanged, nextEventTimeDefined})
        if (flag) *flag = fmi3False;
    if (nextEventTime) *nextEventTime = 0.0;
    const char* call_name = "fmi3UpdateDiscreteStates";
    return status3(with_python(static_cast<fmi2Component>(instance), call_name, [&](Instance* in) {
        if (!has_clocks(in)) return fmi2OK;
        fmi2Status status = fmi2OK;
        PyObject* r = call_slave(in, call_name, "fmi3_update_discrete_states", nullptr, nullptr, status);
        if (!r) return status == fmi2OK ? failure(in, call_name, "fmi3_update_discrete_states") : status;
        int accepted = api.PyObject_IsTrue(r);
        decref(r);
        if (accepted < 0) return failure(in, call_name, "fmi3_update_discrete_states", "its result has no truth value");
        size_t said = drain(in);
        if (accepted) return fmi2OK;
        if (!said) report(in, fmi2Error, "fmi3UpdateDiscreteStates: the slave refused the update");
        return fmi2Error;
    }));
}
