#pragma once
// A parameter of pyre's C++ API out of range or malformed: pyre::Error(InvalidArgument)
// whose message is "parameter: reason", the parameter named as the API spells it (a
// settings struct's field, "MarchSettings::step_m"). Front ends that spell parameters
// otherwise re-word the message from parameter() and reason(): the command line names
// its flags (standalone/cli/parameter_flags.hpp).
#include "pyre/core/error.hpp"

#include <string>
#include <utility>

namespace pyre {

class InvalidParameter : public Error {
public:
    InvalidParameter(std::string parameter, std::string reason)
        : Error(ErrorKind::InvalidArgument, parameter + ": " + reason),
          parameter_(std::move(parameter)),
          reason_(std::move(reason)) {}
    const std::string& parameter() const { return parameter_; }
    const std::string& reason() const { return reason_; }

private:
    std::string parameter_;
    std::string reason_;
};

}  // namespace pyre
