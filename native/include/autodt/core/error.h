// Exceptions thrown by the autodt library on bad input or failed operations.
//
// Every message is one line, names the problem and, where there is one, the file. The CLI prints
// the message as it is; the Python module raises it as the same text.
#pragma once

#include <stdexcept>
#include <string>

namespace autodt {

// Base of every autodt error: bad input data, an unreadable file, a failed solve.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// The caller asked for something impossible (wrong argument, unknown option value). The CLI maps it
// to exit code 2.
class UsageError : public Error {
public:
  explicit UsageError(const std::string& message) : Error(message) {}
};

// A long operation was cancelled through its cancel token.
class Cancelled : public Error {
public:
  explicit Cancelled(const std::string& message = "cancelled") : Error(message) {}
};

}  // namespace autodt
