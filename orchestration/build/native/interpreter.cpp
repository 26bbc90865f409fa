// interpreter.cpp: the Python the slaves run in.  A host that has Python
// (fmpy, libcosimpy) lends its interpreter; in any other host the libpython
// that the FMU's resources/python_config.txt names (else the one this library
// was compiled for) is dlopen'ed RTLD_GLOBAL and an interpreter is started with
// the path configuration of the Python the FMUs were built with.
// An interpreter started here is never finalised.
#include "interpreter.hpp"

#include "python_api.hpp"

#include <dlfcn.h>
#include <pthread.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>

#ifndef PYFMI_LIBPYTHON
#define PYFMI_LIBPYTHON ""          // full path of the shared libpython (sysconfig LIBDIR/INSTSONAME)
#endif
#ifndef PYFMI_LIBPYTHON_SONAME
#define PYFMI_LIBPYTHON_SONAME ""   // its soname, found by the loader's search path
#endif
#ifndef PYFMI_PYTHON_EXECUTABLE
#define PYFMI_PYTHON_EXECUTABLE ""  // interpreter whose path configuration a started Python takes
#endif

namespace pyfmi {

namespace {

// The Python an FMU was built for, as its resources/python_config.txt names it
// (wrapper.py writes it into every FMU): one `key=value` per line, the keys
// executable, libpython and soname.  It comes before the values compiled in, so
// that one compiled wrapper (the one a wheel ships) serves every venv.
struct PythonPaths {
    std::string executable, libpython, soname;
};

std::string parent_folder(const std::string& path) {
    std::string::size_type slash = path.rfind('/');
    return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

// The FMU's python_config.txt, found from this library's own path:
// <fmu>/binaries/linux64/<id>.so -> <fmu>/resources/python_config.txt.
PythonPaths fmu_python_paths() {
    PythonPaths paths;
    Dl_info self;
    if (!dladdr(reinterpret_cast<void*>(&parent_folder), &self) || !self.dli_fname) return paths;
    std::string config = parent_folder(parent_folder(parent_folder(self.dli_fname))) + "/resources/python_config.txt";
    FILE* file = std::fopen(config.c_str(), "r");
    if (!file) return paths;
    char line[4096];
    while (std::fgets(line, sizeof line, file)) {
        std::string text(line);
        while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
        std::string::size_type equals = text.find('=');
        if (equals == std::string::npos) continue;
        std::string key = text.substr(0, equals), value = text.substr(equals + 1);
        if (key == "executable") paths.executable = value;
        else if (key == "libpython") paths.libpython = value;
        else if (key == "soname") paths.soname = value;
    }
    std::fclose(file);
    return paths;
}

// Plain data only: nothing runs for them at load or at exit.
bool api_ready = false;              // resolved, interpreter running, GIL released
bool owns_interpreter = false;       // this library called Py_InitializeFromConfig
char startup_failure[1024];          // why Python could not be started (sticky)
pthread_mutex_t startup_lock = PTHREAD_MUTEX_INITIALIZER;

bool start_interpreter(const PythonPaths& built_for, std::string& why) {
    PyConfig config;
    api.PyConfig_InitPythonConfig(&config);      // honours PYTHONPATH, PYTHONHOME, ...
    config.install_signal_handlers = 0;          // the host's signals stay the host's
    config.parse_argv = 0;
    const char* executable = built_for.executable.empty() ? PYFMI_PYTHON_EXECUTABLE : built_for.executable.c_str();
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

}  // namespace

bool ensure_python(std::string& why) {
    pthread_mutex_lock(&startup_lock);
    bool ok = api_ready;
    if (!ok && startup_failure[0]) {
        why = startup_failure;
    } else if (!ok) {
        void* handle = RTLD_DEFAULT;   // (a null pointer on glibc)
        bool found = true;
        PythonPaths built_for = fmu_python_paths();
        if (!dlsym(RTLD_DEFAULT, "Py_IsInitialized")) {
            // A host that is not Python: load the libpython we were built for,
            // with global symbols (extension modules such as numpy need them).
            const char* candidates[] = {built_for.libpython.c_str(), built_for.soname.c_str(),
                                        PYFMI_LIBPYTHON, PYFMI_LIBPYTHON_SONAME};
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
            if (!api.Py_IsInitialized()) ok = start_interpreter(built_for, why);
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

bool python_alive() {
    return api_ready && api.Py_IsInitialized() && !(api.IsFinalizing && api.IsFinalizing());
}

void flush_standard_streams() {
    if (!owns_interpreter) return;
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

}  // namespace pyfmi
