#pragma once
// Errors a user can cause (bad files, bad parameters). Their message names the problem;
// the command-line front end prints it and exits non-zero.
#include <stdexcept>
#include <string>

namespace triax {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace triax
