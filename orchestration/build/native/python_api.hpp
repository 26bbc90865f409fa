// python_api.hpp: the Python C-API as this library uses it.  No Python symbol
// is linked: every C-API function is a pointer in `api`, looked up with dlsym
// (python_api.cpp, resolve), so the library loads in a process without Python.
// Python.h is included for its types, struct layouts and inline macros only.
// Also here: reference counting, the GIL for one FMI call, a call of a Python
// callable and an optional attribute.
#ifndef PYFMI_PYTHON_API_HPP
#define PYFMI_PYTHON_API_HPP

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <cstddef>
#include <string>

namespace pyfmi {

// Each entry: a pointer of the exact type the header declares (decltype of an
// unevaluated name references no symbol), filled by dlsym.
#define PYFMI_FUNCTIONS(X)                                                                 \
    X(Py_IsInitialized) X(Py_GetVersion) X(PyConfig_InitPythonConfig)                      \
    X(PyConfig_SetBytesString) X(PyConfig_Clear) X(Py_InitializeFromConfig)                \
    X(PyStatus_Exception) X(PyEval_SaveThread) X(PyGILState_Ensure) X(PyGILState_Release) \
    X(PyGILState_Check) X(Py_DecRef) X(_Py_Dealloc)                                       \
    X(PyErr_Fetch) X(PyErr_NormalizeException) X(PyErr_Occurred) X(PyErr_Clear)           \
    X(PyObject_Str) X(PyObject_GetAttrString) X(PyObject_GetAttr)       \
    X(PyObject_Vectorcall) X(PyObject_IsTrue) X(PyUnicode_AsUTF8AndSize)                   \
    X(PyUnicode_FromString) X(PyUnicode_DecodeUTF8) X(PyUnicode_InternFromString)          \
    X(PyImport_ImportModule) X(PySys_GetObject) X(PyList_New) X(PyList_Insert)             \
    X(PyList_GetSlice) X(PyList_SetSlice) X(PySequence_Contains) X(PySequence_Fast)        \
    X(PyLong_FromLong) X(PyLong_FromUnsignedLong) X(PyLong_FromVoidPtr) X(PyLong_AsLong)   \
    X(PyFloat_FromDouble) X(PyFloat_AsDouble) X(PyBool_FromLong) X(PyBytes_FromStringAndSize) \
    X(PyDict_New) X(PyDict_SetItemString) X(PyDict_Copy) X(PyDict_Next) X(PyModule_GetDict) \
    X(PyTuple_New) X(PyObject_Call)

struct Api {
#define PYFMI_DECLARE(name) decltype(&::name) name;
    PYFMI_FUNCTIONS(PYFMI_DECLARE)
#undef PYFMI_DECLARE
    int (*IsFinalizing)();           // Py_IsFinalizing (3.13) or _Py_IsFinalizing
    PyObject* None;                  // &_Py_NoneStruct
    PyTypeObject* FloatType;         // &PyFloat_Type
    PyTypeObject* LongType;          // &PyLong_Type
    PyTypeObject* UnicodeType;       // &PyUnicode_Type
    PyObject* s_status;              // interned attribute names of pythonfmu's LogMsg
    PyObject* s_category;
    PyObject* s_msg;
    PyObject* s_stdout;
    PyObject* s_stderr;
    PyObject* s_flush;
};

// Plain data only: zero-initialised, no constructor or destructor runs for it
// (defined in python_api.cpp).
extern Api api;

// Fills `api` from `handle` (a dlopen handle or RTLD_DEFAULT); false, with the
// missing names in `why`, if a symbol is not there.
bool resolve(void* handle, std::string& why);

// The running Python is the version whose headers were compiled in; false,
// with both versions in `why`, if not.
bool version_matches(std::string& why);

inline void decref(PyObject* o) {
#if PY_VERSION_HEX < 0x030C0000
    if (--o->ob_refcnt == 0) api._Py_Dealloc(o);
#else
    api.Py_DecRef(o);                // 3.12+: immortal objects, let the library decide
#endif
}
inline void xdecref(PyObject* o) { if (o) decref(o); }
inline void clear(PyObject*& o) { PyObject* t = o; o = nullptr; xdecref(t); }
inline bool is_exact(PyObject* o, PyTypeObject* t) { return Py_TYPE(o) == t; }

// RAII: the GIL for one FMI call.
struct Gil {
    PyGILState_STATE state;
    Gil() : state(api.PyGILState_Ensure()) {}
    ~Gil() { api.PyGILState_Release(state); }
    Gil(const Gil&) = delete;
    Gil& operator=(const Gil&) = delete;
};

// A cached callable with up to three positional arguments: a new reference,
// or null with the exception set.
inline PyObject* call(PyObject* f, PyObject* a = nullptr, PyObject* b = nullptr, PyObject* c = nullptr) {
    PyObject* args[4] = {nullptr, a, b, c};
    size_t n = c ? 3 : b ? 2 : a ? 1 : 0;
    return api.PyObject_Vectorcall(f, args + 1, n | PY_VECTORCALL_ARGUMENTS_OFFSET, nullptr);
}

// o.name as a new reference, or null (the AttributeError cleared) if it has none.
inline PyObject* optional_attribute(PyObject* o, const char* name) {
    PyObject* a = api.PyObject_GetAttrString(o, name);
    if (!a) api.PyErr_Clear();
    return a;
}

}  // namespace pyfmi

#endif  // PYFMI_PYTHON_API_HPP
