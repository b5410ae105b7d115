#pragma once
// The run configuration file (TOML). Every key is documented in docs/config.md; a key that
// does not exist, a value of the wrong type or an impossible value is an InputError naming
// the file and the key. Keys left out take the paper's values.
#include <cstdint>
#include <string>

#include "triax/granular/Model.hpp"

namespace triax {

struct RunConfig {
  Model model;
  double density = 7500.0;      // [particles] density [kg/m^3], for bodies that do not give one
  std::int64_t steps = 1000;    // [time] steps
};

RunConfig readConfigFile(const std::string& path);
RunConfig readConfigText(const std::string& text, const std::string& source_name);

}  // namespace triax
