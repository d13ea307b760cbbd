// The one error type for bad user input (scenario, study, route, schedule, measured
// data, command line). Its message names the file and line (or --set), the key, the
// value and what is allowed; the commands turn it into exit code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace haulsim::io {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace haulsim::io
