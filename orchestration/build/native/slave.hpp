// slave.hpp: creating and releasing the Python slave of an instance, as
// pythonfmu does: the module named in resources/slavemodule.txt imported with
// resources/ on sys.path, its Fmi2Slave subclass constructed with
// instance_name, resources, logger and visible, and its methods looked up once.
#ifndef PYFMI_SLAVE_HPP
#define PYFMI_SLAVE_HPP

#include "fmi2Functions.h"
#include "instance.hpp"
#include "python_api.hpp"

#include <string>

namespace pyfmi {

// Starts Python if need be, imports the slave's module and constructs the
// slave into `in` (the GIL is taken here).  False, with the reason in `why`
// and nothing of Python kept, if any step fails.
bool create(Instance* in, fmi2Type type, const char* location, std::string& why);

// Constructs a slave of in->cls as pythonfmu does and caches what the calls
// need (its methods, direct store and log queue).  On failure, returns false
// with the exception set.  GIL held.
bool construct(Instance* in, PyObject* resources, PyObject*& slave, PyObject*& queue, Methods& m);

// Releases the methods and stores of `m`.  GIL held.
void release_methods(Methods& m);

// Releases every Python object the instance holds.  GIL held.
void release_all(Instance* in);

}  // namespace pyfmi

#endif  // PYFMI_SLAVE_HPP
