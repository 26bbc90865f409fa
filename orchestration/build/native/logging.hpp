// logging.hpp: messages to the host's logger and the status of a failed call.
// Messages collected during an FMI call (the slave's LogMsg queue, the
// wrapper's own reports) are passed on once the call is done and the GIL is
// released: a host's logger may block, or be Python that takes the GIL.
#ifndef PYFMI_LOGGING_HPP
#define PYFMI_LOGGING_HPP

#include "fmi2Functions.h"

#include <cstddef>
#include <string>

namespace pyfmi {

struct Instance;

struct Message {
    fmi2Status status;
    std::string category;
    std::string text;
};

// The FMI log category of a status ("logStatusError" ...; "logAll" for the others).
const char* status_category(fmi2Status s);

// One message to the host's logger (if it gave one), '%' escaped for its printf format.
void emit(const fmi2CallbackFunctions& cb, const std::string& instance, const Message& m);

// Queues a message of the wrapper's own, in the category of its status.
void report(Instance* in, fmi2Status status, const std::string& text);

// Moves the slave's queued LogMsg objects (pythonfmu's log_queue) that the
// instance's logging settings want to the outbox; returns how many.  GIL held.
size_t drain(Instance* in);

// Passes the instance's queued messages to the host's logger.  GIL released.
void pass_on(Instance* in);

// RAII: the messages of one FMI call passed on when it is done.
struct Outbox {
    Instance* in;
    explicit Outbox(Instance* i) : in(i) {}
    ~Outbox() { pass_on(in); }
    Outbox(const Outbox&) = delete;
    Outbox& operator=(const Outbox&) = delete;
};

// A failure of a Python call (or of what it returned): fmi2Error, the slave's
// queued messages and then the reason logged ("Python error in <fmi_call>
// (<method>): <detail>: <exception>").  The instance stays usable.
fmi2Status failure(Instance* in, const char* fmi_call, const char* method, const std::string& detail = "");

// The slave lacks the method an FMI call needs: fmi2Error, logged.
fmi2Status missing(Instance* in, const char* fmi_call, const char* method);

}  // namespace pyfmi

#endif  // PYFMI_LOGGING_HPP
