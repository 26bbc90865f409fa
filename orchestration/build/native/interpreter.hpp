// interpreter.hpp: finding or starting the Python interpreter the slaves run in.
#ifndef PYFMI_INTERPRETER_HPP
#define PYFMI_INTERPRETER_HPP

#include <string>

namespace pyfmi {

// Resolves the C-API and makes sure an interpreter runs, with the GIL released.
// Runs once per load of this library; a failure is remembered (Python cannot be
// started twice) and given again, in `why`, to every later call.
bool ensure_python(std::string& why);

// Python can be called now (an interpreter being finalised is left alone:
// objects of an instance freed that late are left to the process's end).
bool python_alive();

// An interpreter this library started is never finalised (docs/c_hosts.md,
// section 2): this flushes its sys.stdout and sys.stderr instead, so what the
// slaves printed is not lost.  Nothing for a host's own interpreter.  GIL held.
void flush_standard_streams();

}  // namespace pyfmi

#endif  // PYFMI_INTERPRETER_HPP
