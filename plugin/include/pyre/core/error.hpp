#pragma once
// The one exception type of pyre's C++ API. Messages name the file, grid or
// parameter at fault and the reason; the C ABI turns them into codes + messages.
#include <stdexcept>
#include <string>

namespace pyre {

enum class ErrorKind {
    InvalidArgument = 2,  // a parameter or option is out of range or malformed
    InputFile = 3,        // an input file is missing, unreadable or malformed
    OutputFile = 4,       // an output could not be written
    Numerical = 5,        // NaN/Inf or a blow-up during computation
    External = 6,         // an external tool (povray, OCIO config) failed
};

class Error : public std::runtime_error {
public:
    Error(ErrorKind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
    ErrorKind kind() const { return kind_; }

private:
    ErrorKind kind_;
};

}  // namespace pyre
