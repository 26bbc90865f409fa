// python_api.cpp: the C-API table `api`, filled from the process's Python
// or from a libpython loaded by interpreter.cpp, and the check that its
// version is that of the headers compiled in.
#include "python_api.hpp"

#include <dlfcn.h>

#include <cstdio>
#include <cstring>

namespace pyfmi {

Api api;

bool resolve(void* handle, std::string& why) {
    bool ok = true;
#define PYFMI_RESOLVE(name)                                                   \
    api.name = reinterpret_cast<decltype(api.name)>(dlsym(handle, #name));    \
    if (!api.name) { ok = false; why += std::string(" ") + #name; }
    PYFMI_FUNCTIONS(PYFMI_RESOLVE)
#undef PYFMI_RESOLVE
    api.IsFinalizing = reinterpret_cast<int (*)()>(dlsym(handle, "Py_IsFinalizing"));
    if (!api.IsFinalizing) api.IsFinalizing = reinterpret_cast<int (*)()>(dlsym(handle, "_Py_IsFinalizing"));
    api.None = static_cast<PyObject*>(dlsym(handle, "_Py_NoneStruct"));
    api.FloatType = static_cast<PyTypeObject*>(dlsym(handle, "PyFloat_Type"));
    api.LongType = static_cast<PyTypeObject*>(dlsym(handle, "PyLong_Type"));
    api.UnicodeType = static_cast<PyTypeObject*>(dlsym(handle, "PyUnicode_Type"));
    if (!api.None || !api.FloatType || !api.LongType || !api.UnicodeType) {
        ok = false;
        why += " (data symbols)";
    }
    if (!ok) why = "the Python in this process lacks C-API symbols:" + why;
    return ok;
}

bool version_matches(std::string& why) {
    // Struct layouts and inline macros are those of the headers compiled in.
    char expected[32];
    std::snprintf(expected, sizeof expected, "%d.%d.", PY_MAJOR_VERSION, PY_MINOR_VERSION);
    const char* running = api.Py_GetVersion();
    if (std::strncmp(running, expected, std::strlen(expected)) == 0) return true;
    why = std::string("this FMU's wrapper was compiled for Python ") + expected +
          "x, but the process runs Python " + std::string(running).substr(0, std::strcspn(running, " "));
    return false;
}

}  // namespace pyfmi
