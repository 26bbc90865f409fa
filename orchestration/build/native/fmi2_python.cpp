// fmi2_python.cpp: an FMI 2.0 co-simulation wrapper that runs a pythonfmu slave
// (a subclass of pythonfmu.Fmi2Slave shipped in the FMU's resources/) in CPython.
//
// It replaces pythonfmu 0.7.0's binary and keeps pythonfmu's Python API: the
// module named in resources/slavemodule.txt is imported with resources/ on
// sys.path, the Fmi2Slave subclass found in it is constructed with
// instance_name, resources, logger and visible, and the same methods are called
// (setup_experiment, do_step, get_real, _get_fmu_state, _fmu_state_to_bytes ...).
// What differs, and why, is in REPORT.md.  In short:
//
//  * No Python symbol is linked: every C-API function is looked up at the first
//    fmi2Instantiate (dlsym), in the process if it already has Python (fmpy,
//    libcosimpy), else in the libpython this file was compiled for, which is
//    then dlopen'ed RTLD_GLOBAL.  A C host needs no LD_PRELOAD.  The build links
//    with -z defs, so a stray reference to a Py* symbol cannot go unnoticed.
//  * An interpreter this library started is never finalised, and the library
//    has no static destructors and no exit-time code at all: nothing of it runs
//    at exit, so nothing can crash there.
//  * Every call takes the GIL with PyGILState_Ensure/Release.  Log messages are
//    passed to the host's logger after the GIL is released.
//  * A Python exception gives fmi2Error (the instance stays usable: it can be
//    terminated, freed, reset or set to a saved state), do_step returning False
//    gives fmi2Discard, fmi2Fatal is only for an instance that is no longer
//    usable.  Every failure is logged with its reason (exception type, message,
//    innermost frame).
//  * A slave may offer its value stores (fmi_direct_store, see bind_store):
//    fmi2Get/SetReal and fmi2Get/SetInteger then read and write those lists
//    here, under the GIL, without calling get_real and the others.
//
// Build (native_wrapper.py does this): g++ -std=c++17 -O2 -fPIC -shared
//   -fvisibility=hidden -I<python include> -Ifmi2 -DPYFMI_LIBPYTHON=... -Wl,-z,defs

#define PY_SSIZE_T_CLEAN
#include <Python.h>   // types, struct layouts and inline macros only; functions via `api`

#include "fmi2Functions.h"

#include <dlfcn.h>
#include <pthread.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#ifndef PYFMI_LIBPYTHON
#define PYFMI_LIBPYTHON ""          // full path of the shared libpython (sysconfig LIBDIR/INSTSONAME)
#endif
#ifndef PYFMI_LIBPYTHON_SONAME
#define PYFMI_LIBPYTHON_SONAME ""   // its soname, found by the loader's search path
#endif
#ifndef PYFMI_PYTHON_EXECUTABLE
#define PYFMI_PYTHON_EXECUTABLE ""  // interpreter whose path configuration a started Python takes
#endif

#define PYFMI_EXPORT extern "C" __attribute__((visibility("default")))

namespace {

// ------------------------------------------------------------------ the C-API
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

// Plain data only: zero-initialised, no constructor or destructor runs for it.
Api api;
bool api_ready = false;              // resolved, interpreter running, GIL released
bool owns_interpreter = false;       // this library called Py_InitializeFromConfig
char startup_failure[1024];          // why Python could not be started (sticky)
pthread_mutex_t startup_lock = PTHREAD_MUTEX_INITIALIZER;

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

// ------------------------------------------------------------------- logging
struct Message {
    fmi2Status status;
    std::string category;
    std::string text;
};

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

void emit(const fmi2CallbackFunctions& cb, const std::string& instance, const Message& m) {
    if (!cb.logger) return;
    std::string text = printf_escaped(m.text);
    cb.logger(cb.componentEnvironment, instance.c_str(), m.status, m.category.c_str(), text.c_str());
}

const char* status_category(fmi2Status s) {
    switch (s) {
        case fmi2Warning: return "logStatusWarning";
        case fmi2Discard: return "logStatusDiscard";
        case fmi2Error: return "logStatusError";
        case fmi2Fatal: return "logStatusFatal";
        default: return "logAll";
    }
}

// ------------------------------------------------------------------ start-up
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

bool start_interpreter(std::string& why) {
    PyConfig config;
    api.PyConfig_InitPythonConfig(&config);      // honours PYTHONPATH, PYTHONHOME, ...
    config.install_signal_handlers = 0;          // the host's signals stay the host's
    config.parse_argv = 0;
    const char* executable = PYFMI_PYTHON_EXECUTABLE;
    std::string program;
    if (const char* chosen = std::getenv("PYFMI_PYTHON_EXECUTABLE")) executable = chosen;
    // The interpreter the wrapper was built with (a venv's python) gives the
    // embedded interpreter that environment's site-packages, unless the user
    // chose a home.  Where it does not exist, Python's own default applies.
    if (executable[0] && !std::getenv("PYTHONHOME") && access(executable, X_OK) == 0) {
        PyStatus s = api.PyConfig_SetBytesString(&config, &config.program_name, executable);
        if (api.PyStatus_Exception(s)) {
            api.PyConfig_Clear(&config);
            why = "cannot configure Python: " + std::string(s.err_msg ? s.err_msg : "?");
            return false;
        }
        program = executable;
    }
    PyStatus status = api.Py_InitializeFromConfig(&config);
    api.PyConfig_Clear(&config);
    if (api.PyStatus_Exception(status)) {
        why = std::string("cannot start Python") + (program.empty() ? "" : " (as " + program + ")") + ": " +
              (status.func ? std::string(status.func) + ": " : "") + (status.err_msg ? status.err_msg : "?");
        return false;
    }
    api.PyEval_SaveThread();                     // release the GIL; calls take it with PyGILState_Ensure
    owns_interpreter = true;
    return true;
}

// Resolves the C-API and makes sure an interpreter runs.  Runs once per load
// of this library; a failure is remembered (Python cannot be started twice).
bool ensure_python(std::string& why) {
    pthread_mutex_lock(&startup_lock);
    bool ok = api_ready;
    if (!ok && startup_failure[0]) {
        why = startup_failure;
    } else if (!ok) {
        void* handle = RTLD_DEFAULT;   // (a null pointer on glibc)
        bool found = true;
        if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {
            // A host that is not Python: load the libpython we were built for,
            // with global symbols (extension modules such as numpy need them).
            const char* candidates[] = {PYFMI_LIBPYTHON, PYFMI_LIBPYTHON_SONAME};
            std::string errors;
            handle = nullptr;
            for (const char* candidate : candidates) {
                if (!candidate[0]) continue;
                handle = dlopen(candidate, RTLD_NOW | RTLD_GLOBAL);
                if (handle) break;
                const char* e = dlerror();
                errors += std::string("; ") + (e ? e : candidate);
            }
            found = handle != nullptr;
            if (!found) {
                why = "no Python in this process and libpython could not be loaded" +
                      (errors.empty() ? std::string(" (this wrapper was built against a Python without a shared libpython)")
                                      : errors);
            }
        }
        ok = found && resolve(handle, why) && version_matches(why);
        if (ok) {
            if (!api.Py_IsInitialized()) ok = start_interpreter(why);
        }
        if (ok) {
            PyGILState_STATE g = api.PyGILState_Ensure();
            api.s_status = api.PyUnicode_InternFromString("status");
            api.s_category = api.PyUnicode_InternFromString("category");
            api.s_msg = api.PyUnicode_InternFromString("msg");
            api.s_stdout = api.PyUnicode_InternFromString("stdout");
            api.s_stderr = api.PyUnicode_InternFromString("stderr");
            api.s_flush = api.PyUnicode_InternFromString("flush");
            ok = api.s_status && api.s_category && api.s_msg && api.s_stdout && api.s_stderr && api.s_flush;
            if (!ok) {
                api.PyErr_Clear();
                why = "cannot create Python strings";
            }
            api.PyGILState_Release(g);
        }
        if (ok) {
            api_ready = true;
        } else {
            std::snprintf(startup_failure, sizeof startup_failure, "%s", why.c_str());
        }
    }
    pthread_mutex_unlock(&startup_lock);
    return ok;
}

// Python can be called now (an interpreter being finalised is left alone:
// objects of an instance freed that late are left to the process's end).
bool python_alive() {
    return api_ready && api.Py_IsInitialized() && !(api.IsFinalizing && api.IsFinalizing());
}

// RAII: the GIL for one FMI call.
struct Gil {
    PyGILState_STATE state;
    Gil() : state(api.PyGILState_Ensure()) {}
    ~Gil() { api.PyGILState_Release(state); }
    Gil(const Gil&) = delete;
    Gil& operator=(const Gil&) = delete;
};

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

// The pending Python exception as "Type: message [file:line in function]", cleared.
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

// ---------------------------------------------------------------- instances
constexpr uint32_t INSTANCE_MAGIC = 0x50794649;   // "PyFI"
constexpr uint32_t STATE_MAGIC = 0x50795354;      // "PySt"
constexpr size_t LIST_CACHE = 4;                  // value-reference lists kept per direction

// A value-reference list handed to get_real/set_real, kept for the next call
// with the same references.  It is reused only when nobody else holds it and
// its items are still ours, so a slave never sees a list change under it.
struct VrList {
    std::vector<fmi2ValueReference> vrs;
    PyObject* list = nullptr;
};

// A slave's value stores, read and written by the wrapper itself (see bind_store).
// position[vr] is the variable's index in the list, or -1 where it has none.
struct Store {
    PyObject* list = nullptr;
    std::vector<Py_ssize_t> position;
};

struct Methods {
    Store reals;                            // the slave's fmi_direct_store, if it offers one
    Store integers;
    PyObject* setup_experiment = nullptr;
    PyObject* enter_initialization_mode = nullptr;
    PyObject* exit_initialization_mode = nullptr;
    PyObject* do_step = nullptr;
    PyObject* terminate = nullptr;
    PyObject* get_real = nullptr;
    PyObject* set_real = nullptr;
    PyObject* get_integer = nullptr;
    PyObject* set_integer = nullptr;
    PyObject* get_boolean = nullptr;
    PyObject* set_boolean = nullptr;
    PyObject* get_string = nullptr;
    PyObject* set_string = nullptr;
    PyObject* get_fmu_state = nullptr;
    PyObject* set_fmu_state = nullptr;
    PyObject* state_to_bytes = nullptr;     // the class's static methods, as pythonfmu calls them
    PyObject* state_from_bytes = nullptr;
};

struct Instance {
    uint32_t magic = INSTANCE_MAGIC;
    fmi2CallbackFunctions callbacks{};      // copied: the host's struct need not outlive the call
    std::string name;
    std::string resources;
    bool visible = false;
    bool logging_on = false;
    std::vector<std::string> categories;    // fmi2SetDebugLogging's; empty: all

    PyObject* cls = nullptr;                 // the Fmi2Slave subclass
    PyObject* slave = nullptr;               // its instance; null: unusable
    PyObject* log_queue = nullptr;           // slave._get_log_queue(), as pythonfmu keeps it
    Methods m;

    std::vector<PyObject*> vr_objects;       // int objects by value reference
    VrList get_lists[LIST_CACHE];
    VrList set_lists[LIST_CACHE];
    size_t get_next = 0, set_next = 0;
    PyObject* step_size = nullptr;           // the last step size as a float object
    double step_size_value = 0.0;
    std::vector<PyObject*> strings;          // keep fmi2GetString's results alive
    std::vector<Py_ssize_t> positions;       // scratch of the direct store's calls
    std::vector<PyObject*> made;

    double last_successful_time = 0.0;
    bool wants_to_terminate = false;
    std::vector<Message> outbox;             // messages to pass on once the GIL is released
};

// Messages collected during a call are logged when the call is done and the
// GIL released (a host's logger may block, or be Python that takes the GIL).
struct Outbox {
    Instance* in;
    explicit Outbox(Instance* i) : in(i) {}
    ~Outbox() {
        if (in->outbox.empty()) return;
        std::vector<Message> messages;
        messages.swap(in->outbox);
        for (const Message& m : messages) emit(in->callbacks, in->name, m);
    }
};

void report(Instance* in, fmi2Status status, const std::string& text) {
    in->outbox.push_back(Message{status, status_category(status), text});
}

bool wanted(const Instance* in, fmi2Status status, const std::string& category) {
    if (status >= fmi2Error) return true;   // failures are always reported
    if (!in->logging_on) return false;      // pythonfmu: loggingOn, then the category list
    if (in->categories.empty()) return true;
    for (const std::string& c : in->categories)
        if (c == category) return true;
    return false;
}

// Moves the slave's queued LogMsg objects (pythonfmu's log_queue) to the outbox.
// Returns how many were passed on.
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


// ------------------------------------------------------------ Python helpers
// A cached callable with up to three positional arguments: a new reference,
// or null with the exception set.
PyObject* call(PyObject* f, PyObject* a = nullptr, PyObject* b = nullptr, PyObject* c = nullptr) {
    PyObject* args[4] = {nullptr, a, b, c};
    size_t n = c ? 3 : b ? 2 : a ? 1 : 0;
    return api.PyObject_Vectorcall(f, args + 1, n | PY_VECTORCALL_ARGUMENTS_OFFSET, nullptr);
}

// A failure of a Python call (or of what it returned): fmi2Error, the slave's
// queued messages and then the reason logged.  The instance stays usable.
fmi2Status failure(Instance* in, const char* fmi_call, const char* method, const std::string& detail = "") {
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

// The list of value references for a call, as a new reference.  A list from
// an earlier call with the same references is handed out again only if no one
// else holds it (reference count 1: our cache's) and its items are unchanged.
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

template <typename T, typename Make>
PyObject* value_list(const T* values, size_t n, Make make) {
    PyObject* list = api.PyList_New(static_cast<Py_ssize_t>(n));
    if (!list) return nullptr;
    for (size_t i = 0; i < n; i++) {
        PyObject* o = make(values[i]);
        if (!o) {
            decref(list);
            return nullptr;
        }
        PyList_SET_ITEM(list, i, o);
    }
    return list;
}

// The items of what a getter returned, checked to be n of them.  `seq` is a
// new reference to release (r itself when it is a list or tuple).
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

// ------------------------------------------------------- creating the slave
bool uri_to_path(const char* location, std::string& path, std::string& why) {
    if (!location || !location[0]) {
        why = "no fmuResourceLocation was given";
        return false;
    }
    std::string s(location), raw;
    if (s.compare(0, 7, "file://") == 0) {
        std::string rest = s.substr(7);
        if (rest.compare(0, 10, "localhost/") == 0) rest = rest.substr(9);
        if (rest.empty() || rest[0] != '/') {
            why = "fmuResourceLocation " + s + " names a file on another host";
            return false;
        }
        raw = rest;
    } else if (s.compare(0, 5, "file:") == 0) {
        raw = s.substr(5);      // file:/path
    } else if (s[0] == '/') {
        raw = s;                // a plain path, which some hosts pass
    } else {
        why = "fmuResourceLocation " + s + " is not a file URI";
        return false;
    }
    path.clear();
    for (size_t i = 0; i < raw.size(); i++) {
        auto hex = [](char ch) -> int {
            if (ch >= '0' && ch <= '9') return ch - '0';
            if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
            if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
            return -1;
        };
        if (raw[i] == '%' && i + 2 < raw.size() && hex(raw[i + 1]) >= 0 && hex(raw[i + 2]) >= 0) {
            path += static_cast<char>(hex(raw[i + 1]) * 16 + hex(raw[i + 2]));
            i += 2;
        } else {
            path += raw[i];
        }
    }
    return true;
}

bool read_module_name(const std::string& resources, std::string& module, std::string& why) {
    std::string file = resources + "/slavemodule.txt";
    std::FILE* f = std::fopen(file.c_str(), "rb");
    if (!f) {
        why = "cannot read " + file + ": " + std::strerror(errno);
        return false;
    }
    char line[1024] = {0};
    if (!std::fgets(line, sizeof line, f)) line[0] = 0;
    std::fclose(f);
    module = line;
    size_t end = module.find_last_not_of(" \t\r\n");
    size_t start = module.find_first_not_of(" \t\r\n");
    module = end == std::string::npos ? std::string() : module.substr(start, end - start + 1);
    if (module.empty()) {
        why = file + " names no module";
        return false;
    }
    return true;
}

// pythonfmu's rule: among the classes bound in the entry module, the one in
// whose MRO a class named Fmi2Slave stands deepest (never Fmi2Slave itself).
PyObject* find_slave_class(PyObject* module, std::string& why) {
    PyObject* dict = api.PyDict_Copy(api.PyModule_GetDict(module));
    if (!dict) return nullptr;
    PyObject *key, *value, *found = nullptr;
    Py_ssize_t pos = 0, deepest = 0;
    while (api.PyDict_Next(dict, &pos, &key, &value)) {
        if (!PyType_Check(value)) continue;
        PyObject* mro = reinterpret_cast<PyTypeObject*>(value)->tp_mro;
        if (!mro || !PyTuple_Check(mro)) continue;
        for (Py_ssize_t i = deepest + 1; i < PyTuple_GET_SIZE(mro); i++) {
            const char* name = reinterpret_cast<PyTypeObject*>(PyTuple_GET_ITEM(mro, i))->tp_name;
            const char* dot = std::strrchr(name, '.');
            if (std::strcmp(dot ? dot + 1 : name, "Fmi2Slave") == 0) {
                deepest = i;
                found = value;
            }
        }
    }
    if (found) Py_INCREF(found);
    decref(dict);
    if (!found) why = "it has no subclass of pythonfmu's Fmi2Slave";
    return found;
}

void release_methods(Methods& m) {
    PyObject** all[] = {&m.setup_experiment, &m.enter_initialization_mode, &m.exit_initialization_mode,
                        &m.do_step, &m.terminate, &m.get_real, &m.set_real, &m.get_integer, &m.set_integer,
                        &m.get_boolean, &m.set_boolean, &m.get_string, &m.set_string, &m.get_fmu_state,
                        &m.set_fmu_state, &m.state_to_bytes, &m.state_from_bytes};
    for (PyObject** p : all) clear(*p);
    clear(m.reals.list);
    clear(m.integers.list);
    m.reals.position.clear();
    m.integers.position.clear();
}

PyObject* optional_attribute(PyObject* o, const char* name) {
    PyObject* a = api.PyObject_GetAttrString(o, name);
    if (!a) api.PyErr_Clear();
    return a;
}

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

// The direct store (a protocol of this wrapper, not of pythonfmu): a slave whose
// attribute fmi_direct_store is (reals, {vr: position}, integers, {vr: position}),
// two lists of Python floats and ints that are its variables' values, lets
// fmi2Get/SetReal and fmi2Get/SetInteger read and write those lists here, under
// the GIL, with no Python call (fmus/common/fmi_slave.py offers it while get_real
// and the others are its own).  A call that names a reference outside the store,
// or meets an item of another type, goes to the slave's method as before.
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

// The store's index of each reference, in `at`; false if one has none (or the
// store is not bound), or its item is not exactly of `type`.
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

// The new items made by `make` for values at `at`, put in the list only once all
// are made (a failed allocation leaves the store as it was).
template <typename T, typename Make>
bool store_write(Store& store, const std::vector<Py_ssize_t>& at, const T* value, Make make,
                 std::vector<PyObject*>& made) {
    made.assign(at.size(), nullptr);
    for (size_t i = 0; i < at.size(); i++) {
        made[i] = make(value[i]);
        if (!made[i]) {
            for (PyObject*& o : made) xdecref(o);
            api.PyErr_Clear();
            return false;
        }
    }
    for (size_t i = 0; i < at.size(); i++) {
        PyObject* old = PyList_GET_ITEM(store.list, at[i]);
        PyList_SET_ITEM(store.list, at[i], made[i]);
        decref(old);   // a float or an int (store_positions checked): no code runs
    }
    return true;
}

// Constructs the slave as pythonfmu does and caches what the calls need.
// On failure, returns false with the exception set (or `why` filled).
bool construct(Instance* in, PyObject* resources, PyObject*& slave, PyObject*& queue, Methods& m) {
    PyObject* kwargs = api.PyDict_New();
    PyObject* args = api.PyTuple_New(0);
    PyObject* name = api.PyUnicode_DecodeUTF8(in->name.data(), static_cast<Py_ssize_t>(in->name.size()), "replace");
    PyObject* logger = api.PyLong_FromVoidPtr(in);   // pythonfmu passes its logger's address; unused in Python
    PyObject* visible = api.PyLong_FromLong(in->visible ? 1 : 0);
    bool ok = kwargs && args && name && logger && visible &&
              api.PyDict_SetItemString(kwargs, "instance_name", name) == 0 &&
              api.PyDict_SetItemString(kwargs, "resources", resources) == 0 &&
              api.PyDict_SetItemString(kwargs, "logger", logger) == 0 &&
              api.PyDict_SetItemString(kwargs, "visible", visible) == 0;
    slave = ok ? api.PyObject_Call(in->cls, args, kwargs) : nullptr;
    xdecref(kwargs); xdecref(args); xdecref(name); xdecref(logger); xdecref(visible);
    if (!slave) return false;
    m.setup_experiment = optional_attribute(slave, "setup_experiment");
    m.enter_initialization_mode = optional_attribute(slave, "enter_initialization_mode");
    m.exit_initialization_mode = optional_attribute(slave, "exit_initialization_mode");
    m.do_step = optional_attribute(slave, "do_step");
    m.terminate = optional_attribute(slave, "terminate");
    m.get_real = optional_attribute(slave, "get_real");
    m.set_real = optional_attribute(slave, "set_real");
    m.get_integer = optional_attribute(slave, "get_integer");
    m.set_integer = optional_attribute(slave, "set_integer");
    m.get_boolean = optional_attribute(slave, "get_boolean");
    m.set_boolean = optional_attribute(slave, "set_boolean");
    m.get_string = optional_attribute(slave, "get_string");
    m.set_string = optional_attribute(slave, "set_string");
    m.get_fmu_state = optional_attribute(slave, "_get_fmu_state");
    m.set_fmu_state = optional_attribute(slave, "_set_fmu_state");
    m.state_to_bytes = optional_attribute(in->cls, "_fmu_state_to_bytes");
    m.state_from_bytes = optional_attribute(in->cls, "_fmu_state_from_bytes");
    bind_store(slave, m);
    // pythonfmu takes the queue once, from _get_log_queue(), and reads it after every call.
    PyObject* getter = optional_attribute(slave, "_get_log_queue");
    queue = getter ? call(getter) : optional_attribute(slave, "log_queue");
    xdecref(getter);
    if (!queue) api.PyErr_Clear();
    if (queue && !PyList_Check(queue)) clear(queue);
    return true;
}

void release_all(Instance* in) {
    release_methods(in->m);
    clear(in->slave);
    clear(in->log_queue);
    clear(in->cls);
    for (VrList& e : in->get_lists) clear(e.list);
    for (VrList& e : in->set_lists) clear(e.list);
    for (PyObject*& o : in->vr_objects) clear(o);
    in->vr_objects.clear();
    clear(in->step_size);
    for (PyObject*& o : in->strings) clear(o);
    in->strings.clear();
}

bool create(Instance* in, fmi2Type type, const char* location, std::string& why) {
    if (type != fmi2CoSimulation) {
        why = "this FMU implements co-simulation only, not model exchange";
        return false;
    }
    std::string module_name;
    if (!uri_to_path(location, in->resources, why) || !read_module_name(in->resources, module_name, why)) return false;
    if (!ensure_python(why)) {
        why = "cannot use Python: " + why;
        return false;
    }
    Gil gil;
    const std::string& res = in->resources;
    std::string step;
    PyObject* resources = api.PyUnicode_DecodeUTF8(res.data(), static_cast<Py_ssize_t>(res.size()), "surrogateescape");
    PyObject* module = nullptr;
    bool ok = resources != nullptr;
    if (ok) {   // resources/ on sys.path, in front, once
        step = "cannot put " + res + " on sys.path";
        PyObject* path = api.PySys_GetObject("path");   // borrowed
        int present = path ? api.PySequence_Contains(path, resources) : -1;
        ok = present == 1 || (present == 0 && api.PyList_Insert(path, 0, resources) == 0);
    }
    if (ok) {
        step = "cannot import module '" + module_name + "' from " + res;
        module = api.PyImport_ImportModule(module_name.c_str());
        ok = module != nullptr;
    }
    if (ok) {
        step = "module '" + module_name + "' (" + res + ")";
        std::string none;
        in->cls = find_slave_class(module, none);
        ok = in->cls != nullptr;
        if (!ok && !api.PyErr_Occurred()) step += ": " + none;
    }
    if (ok) {
        step = "cannot create the slave " + module_name + "." +
               reinterpret_cast<PyTypeObject*>(in->cls)->tp_name;
        ok = construct(in, resources, in->slave, in->log_queue, in->m);
    }
    if (!ok) {
        why = api.PyErr_Occurred() ? step + ": " + take_exception() : step;
        drain(in);
        release_all(in);
    } else {
        drain(in);
    }
    xdecref(module);
    xdecref(resources);
    return ok;
}

// ------------------------------------------------------------------ guard
Instance* as_instance(fmi2Component c) {
    Instance* in = static_cast<Instance*>(c);
    return in && in->magic == INSTANCE_MAGIC ? in : nullptr;
}

// One FMI call that runs Python: the instance checked, the GIL held while
// `body` runs, messages logged after it is released.
template <typename Body>
fmi2Status with_python(fmi2Component c, const char* fmi_call, Body&& body) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;       // not an instance of this library: nowhere to log
    Outbox out(in);
    if (!in->slave) {
        report(in, fmi2Fatal, std::string(fmi_call) + ": the instance is unusable");
        return fmi2Fatal;
    }
    try {
        Gil gil;
        return body(in);
    } catch (const std::exception& e) {    // the wrapper's own memory ran out mid-call
        in->outbox.push_back(Message{fmi2Fatal, "logStatusFatal", std::string(fmi_call) + ": " + e.what()});
        return fmi2Fatal;
    }
}

// A call that needs no Python.
template <typename Body>
fmi2Status without_python(fmi2Component c, Body&& body) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;
    Outbox out(in);
    try {
        return body(in);
    } catch (const std::exception& e) {
        in->outbox.push_back(Message{fmi2Fatal, "logStatusFatal", e.what()});
        return fmi2Fatal;
    }
}

fmi2Status no_argument_call(fmi2Component c, const char* fmi_call, PyObject* Methods::*method, const char* name) {
    return with_python(c, fmi_call, [&](Instance* in) {
        PyObject* f = in->m.*method;
        if (!f) return missing(in, fmi_call, name);
        PyObject* r = call(f);
        if (!r) return failure(in, fmi_call, name);
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

fmi2Status not_supported(fmi2Component c, const char* what, fmi2Status status = fmi2Error) {
    return without_python(c, [&](Instance* in) {
        report(in, status, std::string(what) + " is not supported by this FMU");
        return status;
    });
}

struct FmuState {
    uint32_t magic = STATE_MAGIC;
    PyObject* state = nullptr;     // what _get_fmu_state returned
    PyObject* bytes = nullptr;     // its serialisation, once asked for
};

FmuState* as_state(fmi2FMUstate s) {
    FmuState* st = static_cast<FmuState*>(s);
    return st && st->magic == STATE_MAGIC ? st : nullptr;
}

// The serialised state (cached in the state: the host asks for the size, then the bytes).
bool state_bytes(Instance* in, FmuState* st, const char* fmi_call, fmi2Status& status) {
    if (st->bytes) return true;
    if (!in->m.state_to_bytes) {
        status = missing(in, fmi_call, "_fmu_state_to_bytes");
        return false;
    }
    PyObject* b = call(in->m.state_to_bytes, st->state);
    if (!b) {
        status = failure(in, fmi_call, "_fmu_state_to_bytes");
        return false;
    }
    if (!PyBytes_Check(b)) {
        decref(b);
        status = failure(in, fmi_call, "_fmu_state_to_bytes", "it did not return bytes");
        return false;
    }
    st->bytes = b;
    return true;
}

}  // namespace

// =================================================================== FMI 2.0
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
        std::vector<Message> messages;
        messages.swap(in->outbox);
        if (!ok) messages.push_back(Message{fmi2Error, "logStatusError", "fmi2Instantiate: " + why});
        for (const Message& m : messages) emit(in->callbacks, in->name, m);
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
            if (owns_interpreter) {
                // Never finalised (REPORT.md): flush what the slaves printed instead.
                PyObject* streams[] = {api.PySys_GetObject("stdout"), api.PySys_GetObject("stderr")};
                for (PyObject* s : streams) {
                    if (!s || s == api.None) continue;
                    PyObject* flush = api.PyObject_GetAttr(s, api.s_flush);
                    PyObject* r = flush ? call(flush) : nullptr;
                    xdecref(r);
                    xdecref(flush);
                    api.PyErr_Clear();
                }
            }
        }
        std::vector<Message> messages;
        messages.swap(in->outbox);
        for (const Message& m : messages) emit(in->callbacks, in->name, m);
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

PYFMI_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                                            fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    return with_python(c, "fmi2SetupExperiment", [&](Instance* in) {
        if (!in->m.setup_experiment) return missing(in, "fmi2SetupExperiment", "setup_experiment");
        in->last_successful_time = startTime;
        PyObject* start = api.PyFloat_FromDouble(startTime);
        PyObject* stop = stopTimeDefined ? api.PyFloat_FromDouble(stopTime) : (Py_INCREF(api.None), api.None);
        PyObject* tol = toleranceDefined ? api.PyFloat_FromDouble(tolerance) : (Py_INCREF(api.None), api.None);
        PyObject* r = start && stop && tol ? call(in->m.setup_experiment, start, stop, tol) : nullptr;
        xdecref(start); xdecref(stop); xdecref(tol);
        if (!r) return failure(in, "fmi2SetupExperiment", "setup_experiment");
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return no_argument_call(c, "fmi2EnterInitializationMode", &Methods::enter_initialization_mode,
                            "enter_initialization_mode");
}

PYFMI_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    return no_argument_call(c, "fmi2ExitInitializationMode", &Methods::exit_initialization_mode,
                            "exit_initialization_mode");
}

PYFMI_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    return no_argument_call(c, "fmi2Terminate", &Methods::terminate, "terminate");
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

// ------------------------------------------------------------- get and set
PYFMI_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, "fmi2GetReal", [&](Instance* in) {
        if (!in->m.get_real) return missing(in, "fmi2GetReal", "get_real");
        if (!vr || !value) return failure(in, "fmi2GetReal", "get_real", "null value-reference or value array");
        if (store_positions(in->m.reals, api.FloatType, vr, nvr, in->positions)) {
            for (size_t i = 0; i < nvr; i++)
                value[i] = PyFloat_AS_DOUBLE(PyList_GET_ITEM(in->m.reals.list, in->positions[i]));
            return fmi2OK;
        }
        PyObject* vrs = vr_list(in, in->get_lists, in->get_next, vr, nvr);
        PyObject* r = vrs ? call(in->m.get_real, vrs) : nullptr;
        xdecref(vrs);
        if (!r) return failure(in, "fmi2GetReal", "get_real");
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nvr, seq, items, why);
        for (size_t i = 0; ok && i < nvr; i++) {
            PyObject* o = items[i];
            if (is_exact(o, api.FloatType)) {
                value[i] = PyFloat_AS_DOUBLE(o);
            } else {
                double d = api.PyFloat_AsDouble(o);
                if (d == -1.0 && api.PyErr_Occurred()) {
                    why = vr_text(vr, i) + " is not a Real";
                    ok = false;
                }
                value[i] = d;
            }
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, "fmi2GetReal", "get_real", why);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       fmi2Integer value[]) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, "fmi2GetInteger", [&](Instance* in) {
        if (!in->m.get_integer) return missing(in, "fmi2GetInteger", "get_integer");
        if (!vr || !value) return failure(in, "fmi2GetInteger", "get_integer", "null value-reference or value array");
        if (store_positions(in->m.integers, api.LongType, vr, nvr, in->positions)) {
            bool fits = true;
            for (size_t i = 0; fits && i < nvr; i++) {
                long v = api.PyLong_AsLong(PyList_GET_ITEM(in->m.integers.list, in->positions[i]));
                fits = !(v == -1 && api.PyErr_Occurred()) && v >= INT_MIN && v <= INT_MAX;
                value[i] = static_cast<fmi2Integer>(v);
            }
            if (fits) return fmi2OK;
            api.PyErr_Clear();   // the slave's own call says what is wrong
        }
        PyObject* vrs = vr_list(in, in->get_lists, in->get_next, vr, nvr);
        PyObject* r = vrs ? call(in->m.get_integer, vrs) : nullptr;
        xdecref(vrs);
        if (!r) return failure(in, "fmi2GetInteger", "get_integer");
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nvr, seq, items, why);
        for (size_t i = 0; ok && i < nvr; i++) {
            long v = api.PyLong_AsLong(items[i]);
            if (v == -1 && api.PyErr_Occurred()) {
                why = vr_text(vr, i) + " is not an Integer";
                ok = false;
            } else if (v < INT_MIN || v > INT_MAX) {
                why = vr_text(vr, i) + " = " + std::to_string(v) + " does not fit an fmi2Integer";
                ok = false;
            } else {
                value[i] = static_cast<fmi2Integer>(v);
            }
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, "fmi2GetInteger", "get_integer", why);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       fmi2Boolean value[]) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, "fmi2GetBoolean", [&](Instance* in) {
        if (!in->m.get_boolean) return missing(in, "fmi2GetBoolean", "get_boolean");
        if (!vr || !value) return failure(in, "fmi2GetBoolean", "get_boolean", "null value-reference or value array");
        PyObject* vrs = vr_list(in, in->get_lists, in->get_next, vr, nvr);
        PyObject* r = vrs ? call(in->m.get_boolean, vrs) : nullptr;
        xdecref(vrs);
        if (!r) return failure(in, "fmi2GetBoolean", "get_boolean");
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nvr, seq, items, why);
        for (size_t i = 0; ok && i < nvr; i++) {
            int t = api.PyObject_IsTrue(items[i]);
            if (t < 0) {
                why = vr_text(vr, i) + " has no truth value";
                ok = false;
            } else {
                value[i] = t ? fmi2True : fmi2False;
            }
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, "fmi2GetBoolean", "get_boolean", why);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      fmi2String value[]) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, "fmi2GetString", [&](Instance* in) {
        if (!in->m.get_string) return missing(in, "fmi2GetString", "get_string");
        if (!vr || !value) return failure(in, "fmi2GetString", "get_string", "null value-reference or value array");
        PyObject* vrs = vr_list(in, in->get_lists, in->get_next, vr, nvr);
        PyObject* r = vrs ? call(in->m.get_string, vrs) : nullptr;
        xdecref(vrs);
        if (!r) return failure(in, "fmi2GetString", "get_string");
        PyObject* seq = nullptr;
        PyObject** items = nullptr;
        std::string why;
        bool ok = returned_items(r, nvr, seq, items, why);
        // The strings stay valid until the next fmi2GetString or fmi2FreeInstance.
        for (PyObject*& o : in->strings) clear(o);
        in->strings.clear();
        for (size_t i = 0; ok && i < nvr; i++) {
            PyObject* s = items[i];
            if (is_exact(s, api.UnicodeType)) {
                Py_INCREF(s);
            } else {
                s = api.PyObject_Str(s);
            }
            const char* text = s ? api.PyUnicode_AsUTF8AndSize(s, nullptr) : nullptr;
            if (s) in->strings.push_back(s);
            if (!text) {
                why = vr_text(vr, i) + " is not a String";
                ok = false;
            } else {
                value[i] = text;
            }
        }
        xdecref(seq);
        decref(r);
        if (!ok) return failure(in, "fmi2GetString", "get_string", why);
        drain(in);
        return fmi2OK;
    });
}

namespace {
template <typename T, typename Make>
fmi2Status set_values(fmi2Component c, const char* fmi_call, PyObject* Methods::*method, const char* name,
                      const fmi2ValueReference* vr, size_t nvr, const T* value, Make make,
                      Store Methods::*direct = nullptr, PyTypeObject* Api::*type = nullptr) {
    if (nvr == 0 && as_instance(c)) return fmi2OK;
    return with_python(c, fmi_call, [&](Instance* in) {
        PyObject* f = in->m.*method;
        if (!f) return missing(in, fmi_call, name);
        if (!vr || !value) return failure(in, fmi_call, name, "null value-reference or value array");
        if (direct && store_positions(in->m.*direct, api.*type, vr, nvr, in->positions) &&
            store_write(in->m.*direct, in->positions, value, make, in->made))
            return fmi2OK;
        PyObject* vrs = vr_list(in, in->set_lists, in->set_next, vr, nvr);
        PyObject* values = vrs ? value_list(value, nvr, make) : nullptr;
        PyObject* r = values ? call(f, vrs, values) : nullptr;
        xdecref(vrs);
        xdecref(values);
        if (!r) return failure(in, fmi_call, name);
        decref(r);
        drain(in);
        return fmi2OK;
    });
}
}  // namespace

PYFMI_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                    const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", &Methods::set_real, "set_real", vr, nvr, value,
                      [](fmi2Real v) { return api.PyFloat_FromDouble(v); }, &Methods::reals, &Api::FloatType);
}

PYFMI_EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", &Methods::set_integer, "set_integer", vr, nvr, value,
                      [](fmi2Integer v) { return api.PyLong_FromLong(v); }, &Methods::integers, &Api::LongType);
}

PYFMI_EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", &Methods::set_boolean, "set_boolean", vr, nvr, value,
                      [](fmi2Boolean v) { return api.PyBool_FromLong(v != fmi2False); });
}

PYFMI_EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                      const fmi2String value[]) {
    return set_values(c, "fmi2SetString", &Methods::set_string, "set_string", vr, nvr, value,
                      [](fmi2String v) {
                          const char* s = v ? v : "";
                          return api.PyUnicode_DecodeUTF8(s, static_cast<Py_ssize_t>(std::strlen(s)), "strict");
                      });
}

// ------------------------------------------------------------------ stepping
PYFMI_EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                                   fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    return with_python(c, "fmi2DoStep", [&](Instance* in) {
        if (!in->m.do_step) return missing(in, "fmi2DoStep", "do_step");
        // The step size is usually the same at every step: keep its float object.
        if (!in->step_size || std::memcmp(&in->step_size_value, &communicationStepSize, sizeof(double)) != 0) {
            clear(in->step_size);
            in->step_size = api.PyFloat_FromDouble(communicationStepSize);
            in->step_size_value = communicationStepSize;
        }
        PyObject* t = api.PyFloat_FromDouble(currentCommunicationPoint);
        PyObject* r = t && in->step_size ? call(in->m.do_step, t, in->step_size) : nullptr;
        xdecref(t);
        if (!r) return failure(in, "fmi2DoStep", "do_step");
        int accepted = api.PyObject_IsTrue(r);
        decref(r);
        if (accepted < 0) return failure(in, "fmi2DoStep", "do_step", "its result has no truth value");
        size_t said = drain(in);
        if (accepted) {
            in->last_successful_time = currentCommunicationPoint + communicationStepSize;
            return fmi2OK;
        }
        in->last_successful_time = currentCommunicationPoint;
        in->wants_to_terminate = true;
        if (!said) {
            char text[160];
            std::snprintf(text, sizeof text, "fmi2DoStep: do_step(%.9g, %.9g) returned False: the step is refused",
                          currentCommunicationPoint, communicationStepSize);
            report(in, fmi2Discard, text);
        }
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { return not_supported(c, "fmi2CancelStep"); }

PYFMI_EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetStatus (steps are never asynchronous)", fmi2Discard);
}

PYFMI_EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
    return without_python(c, [&](Instance* in) {
        if (s == fmi2LastSuccessfulTime && value) {
            *value = in->last_successful_time;
            return fmi2OK;
        }
        report(in, fmi2Discard, "fmi2GetRealStatus: only fmi2LastSuccessfulTime is available");
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetIntegerStatus", fmi2Discard);
}

PYFMI_EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
    return without_python(c, [&](Instance* in) {
        if (s == fmi2Terminated && value) {
            *value = in->wants_to_terminate ? fmi2True : fmi2False;
            return fmi2OK;
        }
        report(in, fmi2Discard, "fmi2GetBooleanStatus: only fmi2Terminated is available");
        return fmi2Discard;
    });
}

PYFMI_EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
    (void)s; (void)value;
    return not_supported(c, "fmi2GetStringStatus", fmi2Discard);
}

PYFMI_EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                    const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_supported(c, "fmi2SetRealInputDerivatives");
}

PYFMI_EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                                     const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return not_supported(c, "fmi2GetRealOutputDerivatives");
}

PYFMI_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                                     size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                                     size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return not_supported(c, "fmi2GetDirectionalDerivative");
}

// ----------------------------------------------------------------- FMU state
PYFMI_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    return with_python(c, "fmi2GetFMUstate", [&](Instance* in) {
        if (!in->m.get_fmu_state) return missing(in, "fmi2GetFMUstate", "_get_fmu_state");
        if (!FMUstate) return failure(in, "fmi2GetFMUstate", "_get_fmu_state", "null FMUstate pointer");
        PyObject* state = call(in->m.get_fmu_state);
        if (!state) return failure(in, "fmi2GetFMUstate", "_get_fmu_state");
        FmuState* st = as_state(*FMUstate);   // FMI: a state passed in is overwritten
        if (!st) st = new FmuState;
        clear(st->state);
        clear(st->bytes);
        st->state = state;
        *FMUstate = st;
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    return with_python(c, "fmi2SetFMUstate", [&](Instance* in) {
        if (!in->m.set_fmu_state) return missing(in, "fmi2SetFMUstate", "_set_fmu_state");
        FmuState* st = as_state(FMUstate);
        if (!st) return failure(in, "fmi2SetFMUstate", "_set_fmu_state", "not an FMU state of this FMU");
        PyObject* r = call(in->m.set_fmu_state, st->state);
        if (!r) return failure(in, "fmi2SetFMUstate", "_set_fmu_state");
        decref(r);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* FMUstate) {
    Instance* in = as_instance(c);
    if (!in) return fmi2Error;
    if (!FMUstate || !*FMUstate) return fmi2OK;
    FmuState* st = as_state(*FMUstate);
    if (!st) {
        Outbox out(in);
        report(in, fmi2Error, "fmi2FreeFMUstate: not an FMU state of this FMU");
        return fmi2Error;
    }
    if (python_alive()) {
        Gil gil;
        clear(st->state);
        clear(st->bytes);
    }
    st->magic = 0;
    delete st;
    *FMUstate = nullptr;
    return fmi2OK;
}

PYFMI_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t* size) {
    return with_python(c, "fmi2SerializedFMUstateSize", [&](Instance* in) {
        FmuState* st = as_state(FMUstate);
        if (!st || !size)
            return failure(in, "fmi2SerializedFMUstateSize", "_fmu_state_to_bytes", "not an FMU state of this FMU");
        fmi2Status status = fmi2OK;
        if (!state_bytes(in, st, "fmi2SerializedFMUstateSize", status)) return status;
        *size = static_cast<size_t>(PyBytes_GET_SIZE(st->bytes));
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                              size_t size) {
    return with_python(c, "fmi2SerializeFMUstate", [&](Instance* in) {
        FmuState* st = as_state(FMUstate);
        if (!st || !serializedState)
            return failure(in, "fmi2SerializeFMUstate", "_fmu_state_to_bytes", "not an FMU state of this FMU");
        fmi2Status status = fmi2OK;
        if (!state_bytes(in, st, "fmi2SerializeFMUstate", status)) return status;
        size_t n = static_cast<size_t>(PyBytes_GET_SIZE(st->bytes));
        if (size < n)
            return failure(in, "fmi2SerializeFMUstate", "_fmu_state_to_bytes",
                           "the buffer has " + std::to_string(size) + " bytes, the state " + std::to_string(n));
        std::memcpy(serializedState, PyBytes_AS_STRING(st->bytes), n);
        if (size > n) std::memset(serializedState + n, 0, size - n);
        drain(in);
        return fmi2OK;
    });
}

PYFMI_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                                fmi2FMUstate* FMUstate) {
    return with_python(c, "fmi2DeSerializeFMUstate", [&](Instance* in) {
        if (!in->m.state_from_bytes) return missing(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes");
        if (!FMUstate || (!serializedState && size))
            return failure(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes", "null argument");
        PyObject* bytes = api.PyBytes_FromStringAndSize(serializedState, static_cast<Py_ssize_t>(size));
        PyObject* state = bytes ? call(in->m.state_from_bytes, bytes) : nullptr;
        if (!state) {
            xdecref(bytes);
            return failure(in, "fmi2DeSerializeFMUstate", "_fmu_state_from_bytes");
        }
        FmuState* st = as_state(*FMUstate);
        if (!st) st = new FmuState;
        clear(st->state);
        clear(st->bytes);
        st->state = state;
        st->bytes = bytes;
        *FMUstate = st;
        drain(in);
        return fmi2OK;
    });
}

// ------------------------------------------- model exchange: not provided
PYFMI_EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) { return not_supported(c, "fmi2EnterEventMode (model exchange)"); }
PYFMI_EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* info) {
    (void)info;
    return not_supported(c, "fmi2NewDiscreteStates (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    return not_supported(c, "fmi2EnterContinuousTimeMode (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                    fmi2Boolean* enterEventMode, fmi2Boolean* terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint; (void)enterEventMode; (void)terminateSimulation;
    return not_supported(c, "fmi2CompletedIntegratorStep (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
    (void)time;
    return not_supported(c, "fmi2SetTime (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return not_supported(c, "fmi2SetContinuousStates (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
    (void)derivatives; (void)nx;
    return not_supported(c, "fmi2GetDerivatives (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni) {
    (void)eventIndicators; (void)ni;
    return not_supported(c, "fmi2GetEventIndicators (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    (void)x; (void)nx;
    return not_supported(c, "fmi2GetContinuousStates (model exchange)");
}
PYFMI_EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx) {
    (void)x_nominal; (void)nx;
    return not_supported(c, "fmi2GetNominalsOfContinuousStates (model exchange)");
}
