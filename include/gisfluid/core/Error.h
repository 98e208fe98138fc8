#pragma once
/// @file Error.h
/// One error type for bad user input. Libraries throw it with a message that names the file,
/// the scene key or the value; only main() decides to print it and exit with code 2.
#include <stdexcept>
#include <string>

namespace gisfluid {

/// Bad input: a file that cannot be read, a scene key that is unknown or out of range, a value
/// that makes no sense. `what()` is the whole message a user reads.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace gisfluid
