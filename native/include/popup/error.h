// Errors the user can act on. Every failure of the solver is a popup::Error
// whose message says what is wrong and, where it applies, where; the Python
// binding and the command line translate it once.
#pragma once

#include <stdexcept>
#include <string>

namespace popup {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace popup
