// lifetime.cpp: an instance's life: fmi2Instantiate, fmi2FreeInstance,
// fmi2Reset and fmi2SetDebugLogging, and the platform and version queries.
#include "fmi_call.hpp"
#include "instance.hpp"
#include "interpreter.hpp"
#include "logging.hpp"
#include "python_api.hpp"
#include "slave.hpp"

#include <exception>
#include <new>
#include <string>

using namespace pyfmi;

PYFMI_EXPORT const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
PYFMI_EXPORT const char* fmi2GetVersion(void) { return fmi2Version; }

PYFMI_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                           fmi2String fmuResourceLocation,
                                           const fmi2CallbackFunctions* functions, fmi2Boolean visible,
                                           fmi2Boolean loggingOn) {
    (void)fmuGUID;   // the slave's guid is made at build time; pythonfmu does not check it either
    Instance* in = new (std::nothrow) Instance;
    if (!in) return nullptr;
    try {
        if (functions) in->callbacks = *functions;
        in->name = instanceName ? instanceName : "";
        in->visible = visible != fmi2False;
        in->logging_on = loggingOn != fmi2False;
        std::string why;
        bool ok = create(in, fmuType, fmuResourceLocation, why);
        if (!ok) report(in, fmi2Error, "fmi2Instantiate: " + why);
        pass_on(in);
        if (ok) return in;
    } catch (const std::exception& e) {
        emit(in->callbacks, in->name, Message{fmi2Error, "logStatusError", std::string("fmi2Instantiate: ") + e.what()});
    }
    in->magic = 0;
    delete in;
    return nullptr;
}

PYFMI_EXPORT void fmi2FreeInstance(fmi2Component c) {
    Instance* in = as_instance(c);
    if (!in) return;
    try {
        if (python_alive()) {
            Gil gil;
            drain(in);
            release_all(in);
            flush_standard_streams();
        }
        pass_on(in);
    } catch (const std::exception&) {
    }
    in->magic = 0;
    delete in;
}

PYFMI_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                                            const fmi2String categories[]) {
    return without_python(c, [&](Instance* in) {
        in->logging_on = loggingOn != fmi2False;
        in->categories.clear();
        for (size_t i = 0; categories && i < nCategories; i++)
            if (categories[i]) in->categories.emplace_back(categories[i]);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    // pythonfmu's reset: a new slave object.  The old one stays if that fails.
    return with_python(c, "fmi2Reset", [&](Instance* in) {
        const std::string& res = in->resources;
        PyObject* resources = api.PyUnicode_DecodeUTF8(res.data(), static_cast<Py_ssize_t>(res.size()), "surrogateescape");
        PyObject *slave = nullptr, *queue = nullptr;
        Methods m;
        bool ok = resources && construct(in, resources, slave, queue, m);
        xdecref(resources);
        if (!ok) {
            xdecref(slave); xdecref(queue);
            release_methods(m);
            return failure(in, "fmi2Reset", "the slave class", "cannot create a new slave, the old one is kept");
        }
        drain(in);
        release_methods(in->m);
        clear(in->slave);
        clear(in->log_queue);
        in->slave = slave;
        in->log_queue = queue;
        in->m = m;
        in->last_successful_time = 0.0;
        in->wants_to_terminate = false;
        drain(in);
        return fmi2OK;
    });
}
