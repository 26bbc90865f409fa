// logging.cpp: messages to the host's logger and the status of a failed call.
#include "logging.hpp"

#include "instance.hpp"
#include "python_api.hpp"
#include "python_text.hpp"

#include <vector>

namespace pyfmi {

namespace {

std::string printf_escaped(const std::string& text) {
    // The FMI logger takes a printf format: a '%' in a message must be '%%'.
    if (text.find('%') == std::string::npos) return text;
    std::string out;
    out.reserve(text.size() + 8);
    for (char ch : text) {
        out += ch;
        if (ch == '%') out += '%';
    }
    return out;
}

bool wanted(const Instance* in, fmi2Status status, const std::string& category) {
    if (status >= fmi2Error) return true;   // failures are always reported
    if (!in->logging_on) return false;      // pythonfmu: loggingOn, then the category list
    if (in->categories.empty()) return true;
    for (const std::string& c : in->categories)
        if (c == category) return true;
    return false;
}

}  // namespace

const char* status_category(fmi2Status s) {
    switch (s) {
        case fmi2Warning: return "logStatusWarning";
        case fmi2Discard: return "logStatusDiscard";
        case fmi2Error: return "logStatusError";
        case fmi2Fatal: return "logStatusFatal";
        default: return "logAll";
    }
}

void emit(const fmi2CallbackFunctions& cb, const std::string& instance, const Message& m) {
    if (!cb.logger) return;
    std::string text = printf_escaped(m.text);
    cb.logger(cb.componentEnvironment, instance.c_str(), m.status, m.category.c_str(), text.c_str());
}

void report(Instance* in, fmi2Status status, const std::string& text) {
    in->outbox.push_back(Message{status, status_category(status), text});
}

void pass_on(Instance* in) {
    if (in->outbox.empty()) return;
    std::vector<Message> messages;
    messages.swap(in->outbox);
    for (const Message& m : messages) emit(in->callbacks, in->name, m);
}

size_t drain(Instance* in) {
    PyObject* queue = in->log_queue;
    if (!queue || !PyList_Check(queue) || PyList_GET_SIZE(queue) == 0) return 0;
    if (api.PyErr_Occurred()) api.PyErr_Clear();   // callers take their exception first
    size_t passed = 0;
    Py_ssize_t n = PyList_GET_SIZE(queue);
    PyObject* items = api.PyList_GetSlice(queue, 0, n);
    if (items && api.PyList_SetSlice(queue, 0, n, nullptr) == 0) {
        for (Py_ssize_t i = 0; i < PyList_GET_SIZE(items); i++) {
            PyObject* item = PyList_GET_ITEM(items, i);
            PyObject* status = api.PyObject_GetAttr(item, api.s_status);
            PyObject* category = api.PyObject_GetAttr(item, api.s_category);
            PyObject* msg = api.PyObject_GetAttr(item, api.s_msg);
            if (status && category && msg) {
                long s = api.PyLong_AsLong(status);
                if (s == -1 && api.PyErr_Occurred()) { api.PyErr_Clear(); s = fmi2OK; }
                if (s < fmi2OK || s > fmi2Pending) s = fmi2Error;
                std::string cat = category == api.None ? std::string() : str_of(category);
                if (wanted(in, static_cast<fmi2Status>(s), cat)) {
                    in->outbox.push_back(Message{static_cast<fmi2Status>(s), cat, str_of(msg)});
                    passed++;
                }
            } else {
                api.PyErr_Clear();
            }
            xdecref(status); xdecref(category); xdecref(msg);
        }
    } else {
        api.PyErr_Clear();
    }
    xdecref(items);
    return passed;
}

fmi2Status failure(Instance* in, const char* fmi_call, const char* method, const std::string& detail) {
    std::string text = std::string("Python error in ") + fmi_call + " (" + method + "): ";
    if (api.PyErr_Occurred()) {
        std::string exception = take_exception();
        text += detail.empty() ? exception : detail + ": " + exception;
    } else {
        text += detail;
    }
    drain(in);
    report(in, fmi2Error, text);
    return fmi2Error;
}

fmi2Status missing(Instance* in, const char* fmi_call, const char* method) {
    drain(in);
    report(in, fmi2Error, std::string(fmi_call) + ": the slave has no method " + method);
    return fmi2Error;
}

}  // namespace pyfmi
