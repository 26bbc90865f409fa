// fmi2_python.cpp: an FMI 2.0 co-simulation wrapper that runs a pythonfmu slave
// (a subclass of pythonfmu.Fmi2Slave shipped in the FMU's resources/) in CPython.
//
// It replaces pythonfmu 0.7.0's binary and keeps pythonfmu's Python API: the
// module named in resources/slavemodule.txt is imported with resources/ on
// sys.path, the Fmi2Slave subclass found in it is constructed with
// instance_name, resources, logger and visible, and the same methods are called
// (setup_experiment, do_step, get_real, _get_fmu_state, _fmu_state_to_bytes ...).
// What differs from pythonfmu's binary, and why, is in docs/c_hosts.md.  In short:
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
//  * A slave may offer its value stores (fmi_direct_store, direct_store.hpp):
//    fmi2Get/SetReal and fmi2Get/SetInteger then read and write those lists
//    here, under the GIL, without calling get_real and the others.
//
// This file is the one translation unit the library is compiled from: it
// includes the parts below, each of one concern, with its own includes (each
// also compiles on its own).  Separate units would take two to three times the
// compiler's time, each parsing Python.h and the standard headers again; one
// unit also lets the compiler inline across the parts.
//
// Build (wrapper.py does this): g++ -std=c++17 -O2 -fPIC -shared
//   -fvisibility=hidden -I<python include> -I<fmi2 headers> -DPYFMI_LIBPYTHON=...
//   -Wl,-z,defs fmi2_python.cpp

// The bridge to Python: the C-API looked up at run time, the interpreter,
// exceptions as text.
#include "python_api.cpp"
#include "interpreter.cpp"
#include "python_text.cpp"
// Logging and the status of a failed call.
#include "logging.cpp"
// The slave: its creation, its direct store, the lists its methods take.
#include "slave.cpp"
#include "direct_store.cpp"
#include "value_lists.cpp"
// The FMI 2.0 functions.
#include "lifetime.cpp"
#include "stepping.cpp"
#include "variables.cpp"
#include "fmu_state.cpp"
#include "not_provided.cpp"
