// python_text.cpp: Python objects and exceptions as text for the host's log.
#include "python_text.hpp"

namespace pyfmi {

std::string utf8(PyObject* o) {
    Py_ssize_t n = 0;
    const char* s = o ? api.PyUnicode_AsUTF8AndSize(o, &n) : nullptr;
    if (!s) {
        api.PyErr_Clear();
        return "?";
    }
    return std::string(s, static_cast<size_t>(n));
}

std::string str_of(PyObject* o) {
    if (!o) return "?";
    PyObject* s = api.PyObject_Str(o);
    if (!s) {
        api.PyErr_Clear();
        return "<unprintable>";
    }
    std::string out = utf8(s);
    decref(s);
    return out;
}

std::string take_exception() {
    PyObject *type = nullptr, *value = nullptr, *tb = nullptr;
    api.PyErr_Fetch(&type, &value, &tb);
    if (!type) return "an error without a Python exception";
    api.PyErr_NormalizeException(&type, &value, &tb);
    std::string text = PyType_Check(type) ? reinterpret_cast<PyTypeObject*>(type)->tp_name : str_of(type);
    std::string message = value ? str_of(value) : std::string();
    if (!message.empty()) text += ": " + message;
    if (tb) {   // the innermost frame: where it was raised
        PyObject* last = tb;
        api.PyErr_Clear();
        for (;;) {
            PyObject* next = api.PyObject_GetAttrString(last, "tb_next");
            if (!next) { api.PyErr_Clear(); break; }
            if (next == api.None) { decref(next); break; }
            if (last != tb) decref(last);
            last = next;
        }
        PyObject* line = api.PyObject_GetAttrString(last, "tb_lineno");
        PyObject* frame = api.PyObject_GetAttrString(last, "tb_frame");
        PyObject* code = frame ? api.PyObject_GetAttrString(frame, "f_code") : nullptr;
        PyObject* file = code ? api.PyObject_GetAttrString(code, "co_filename") : nullptr;
        PyObject* func = code ? api.PyObject_GetAttrString(code, "co_name") : nullptr;
        if (line && file && func) {
            std::string path = utf8(file);
            size_t slash = path.rfind('/');
            if (slash != std::string::npos) path = path.substr(slash + 1);
            text += " [" + path + ":" + str_of(line) + " in " + utf8(func) + "]";
        }
        api.PyErr_Clear();
        xdecref(line); xdecref(frame); xdecref(code); xdecref(file); xdecref(func);
        if (last != tb) decref(last);
    }
    xdecref(type); xdecref(value); xdecref(tb);
    return text;
}

}  // namespace pyfmi
