// slave.cpp: creating and releasing the Python slave of an instance (slave.hpp).
#include "slave.hpp"

#include "direct_store.hpp"
#include "interpreter.hpp"
#include "logging.hpp"
#include "python_text.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace pyfmi {

namespace {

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

}  // namespace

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

}  // namespace pyfmi
