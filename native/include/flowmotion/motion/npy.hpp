// NumPy .npy files (format versions 1.0, 2.0 and 3.0), read into and written from float32 arrays.
// Format: https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html
// Reading accepts float16/32/64, signed and unsigned integers of 1..8 bytes and bool, in either
// byte order and in C or Fortran order; everything is converted to C-ordered float32.
// Writing always produces version 1.0 (2.0 when the header would not fit), '<f4', C order.
#pragma once

#include <cstddef>
#include <string>

#include "flowmotion/motion/array.hpp"

namespace flowmotion {

// Throws IoError when the file cannot be opened or read, FormatError (naming `path` and the
// problem) when its content is not a supported .npy array.
FloatArray read_npy(const std::string& path);

// Parses a whole .npy file held in memory; `source` names it in error messages.
FloatArray parse_npy(const char* bytes, size_t size, const std::string& source);

// The bytes of a .npy file holding `array` as '<f4'.
std::string encode_npy(const FloatArray& array);

// Throws IoError naming `path` when it cannot be written.
void write_npy(const std::string& path, const FloatArray& array);

}  // namespace flowmotion
