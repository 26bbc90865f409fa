// python_text.hpp: Python objects and exceptions as text for the host's log.
#ifndef PYFMI_PYTHON_TEXT_HPP
#define PYFMI_PYTHON_TEXT_HPP

#include "python_api.hpp"

#include <string>

namespace pyfmi {

// A str object as UTF-8; "?" (the error cleared) if it is not one.
std::string utf8(PyObject* o);

// str(o) as UTF-8; "<unprintable>" (the error cleared) if str() fails.
std::string str_of(PyObject* o);

// The pending Python exception as "Type: message [file:line in function]", cleared.
std::string take_exception();

}  // namespace pyfmi

#endif  // PYFMI_PYTHON_TEXT_HPP
