// Error kinds of the core. The bindings map them to Python exceptions:
//   std::invalid_argument -> ValueError   (bad values or shapes given by the caller)
//   IoError               -> OSError      (a file that cannot be opened, read or written)
//   FormatError           -> flowmotion.FormatError, a ValueError (a file whose content is malformed)
// Messages name the file and what is wrong, so a user can act on them.
#pragma once

#include <stdexcept>
#include <string>

namespace flowmotion {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws std::invalid_argument (a ValueError in Python) with the message unless ok.
inline void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace flowmotion
