// variable_types.hpp: what differs between the four FMI 2.0 variable types
// in fmi2Get* and fmi2Set* (variables.cpp): the names of the FMI call and of
// the slave's method (pythonfmu's get_real ...), the direct store (Reals and
// Integers only), and the conversions between Python objects and FMI values.
// fmi2Integer and fmi2Boolean are both int, so each type is a tag struct.
//
// Each has: Value; get_call, set_call, getter_name, setter_name; getter and
// setter (the cached methods); store (the direct store, or nullptr) with
// store_type and from_store where there is one; begin_get, from_python and
// to_python.
#ifndef PYFMI_VARIABLE_TYPES_HPP
#define PYFMI_VARIABLE_TYPES_HPP

#include "fmi2Functions.h"
#include "instance.hpp"
#include "python_api.hpp"

#include <climits>
#include <cstring>
#include <string>

namespace pyfmi {

// from_store(item, v): a store item (exactly of store_type: store_positions
//   checked) as the value; false if it does not fit, then the slave's method
//   is called instead.
// begin_get(in): once per fmi2Get call, before the returned values are converted.
// from_python(in, o, v, problem): what the slave's getter returned for one
//   reference, as the value; false, with what is wrong after "the value of
//   value reference N" in `problem`, if it cannot be one.
// to_python(v): the value as a new Python object, or null with the exception set.

struct RealType {
    using Value = fmi2Real;
    static constexpr const char* get_call = "fmi2GetReal";
    static constexpr const char* set_call = "fmi2SetReal";
    static constexpr const char* getter_name = "get_real";
    static constexpr const char* setter_name = "set_real";
    static constexpr PyObject* Methods::*getter = &Methods::get_real;
    static constexpr PyObject* Methods::*setter = &Methods::set_real;
    static constexpr Store Methods::*store = &Methods::reals;
    static constexpr PyTypeObject* Api::*store_type = &Api::FloatType;

    static bool from_store(PyObject* item, Value& v) {
        v = PyFloat_AS_DOUBLE(item);
        return true;
    }
    static void begin_get(Instance*) {}
    static bool from_python(Instance*, PyObject* o, Value& v, std::string& problem) {
        if (is_exact(o, api.FloatType)) {
            v = PyFloat_AS_DOUBLE(o);
            return true;
        }
        v = api.PyFloat_AsDouble(o);
        if (v == -1.0 && api.PyErr_Occurred()) {
            problem = " is not a Real";
            return false;
        }
        return true;
    }
    static PyObject* to_python(Value v) { return api.PyFloat_FromDouble(v); }
};

struct IntegerType {
    using Value = fmi2Integer;
    static constexpr const char* get_call = "fmi2GetInteger";
    static constexpr const char* set_call = "fmi2SetInteger";
    static constexpr const char* getter_name = "get_integer";
    static constexpr const char* setter_name = "set_integer";
    static constexpr PyObject* Methods::*getter = &Methods::get_integer;
    static constexpr PyObject* Methods::*setter = &Methods::set_integer;
    static constexpr Store Methods::*store = &Methods::integers;
    static constexpr PyTypeObject* Api::*store_type = &Api::LongType;

    static bool from_store(PyObject* item, Value& v) {
        long l = api.PyLong_AsLong(item);
        v = static_cast<fmi2Integer>(l);
        return !(l == -1 && api.PyErr_Occurred()) && l >= INT_MIN && l <= INT_MAX;
    }
    static void begin_get(Instance*) {}
    static bool from_python(Instance*, PyObject* o, Value& v, std::string& problem) {
        long l = api.PyLong_AsLong(o);
        if (l == -1 && api.PyErr_Occurred()) {
            problem = " is not an Integer";
            return false;
        }
        if (l < INT_MIN || l > INT_MAX) {
            problem = " = " + std::to_string(l) + " does not fit an fmi2Integer";
            return false;
        }
        v = static_cast<fmi2Integer>(l);
        return true;
    }
    static PyObject* to_python(Value v) { return api.PyLong_FromLong(v); }
};

struct BooleanType {
    using Value = fmi2Boolean;
    static constexpr const char* get_call = "fmi2GetBoolean";
    static constexpr const char* set_call = "fmi2SetBoolean";
    static constexpr const char* getter_name = "get_boolean";
    static constexpr const char* setter_name = "set_boolean";
    static constexpr PyObject* Methods::*getter = &Methods::get_boolean;
    static constexpr PyObject* Methods::*setter = &Methods::set_boolean;
    static constexpr Store Methods::*store = nullptr;

    static void begin_get(Instance*) {}
    static bool from_python(Instance*, PyObject* o, Value& v, std::string& problem) {
        int t = api.PyObject_IsTrue(o);
        if (t < 0) {
            problem = " has no truth value";
            return false;
        }
        v = t ? fmi2True : fmi2False;
        return true;
    }
    static PyObject* to_python(Value v) { return api.PyBool_FromLong(v != fmi2False); }
};

struct StringType {
    using Value = fmi2String;
    static constexpr const char* get_call = "fmi2GetString";
    static constexpr const char* set_call = "fmi2SetString";
    static constexpr const char* getter_name = "get_string";
    static constexpr const char* setter_name = "set_string";
    static constexpr PyObject* Methods::*getter = &Methods::get_string;
    static constexpr PyObject* Methods::*setter = &Methods::set_string;
    static constexpr Store Methods::*store = nullptr;

    // The strings handed out stay valid until the next fmi2GetString or fmi2FreeInstance.
    static void begin_get(Instance* in) {
        for (PyObject*& o : in->strings) clear(o);
        in->strings.clear();
    }
    static bool from_python(Instance* in, PyObject* o, Value& v, std::string& problem) {
        PyObject* s = o;
        if (is_exact(s, api.UnicodeType)) {
            Py_INCREF(s);
        } else {
            s = api.PyObject_Str(s);
        }
        const char* text = s ? api.PyUnicode_AsUTF8AndSize(s, nullptr) : nullptr;
        if (s) in->strings.push_back(s);
        if (!text) {
            problem = " is not a String";
            return false;
        }
        v = text;
        return true;
    }
    static PyObject* to_python(Value v) {
        const char* s = v ? v : "";
        return api.PyUnicode_DecodeUTF8(s, static_cast<Py_ssize_t>(std::strlen(s)), "strict");
    }
};

}  // namespace pyfmi

#endif  // PYFMI_VARIABLE_TYPES_HPP
