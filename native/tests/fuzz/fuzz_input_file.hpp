// For fuzz targets whose reader takes a path: the input written to this process's own file in
// /dev/shm, so that two fuzzers can run at once.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <stdexcept>
#include <string>

namespace flowmotion::fuzz {

inline std::string input_file(const uint8_t* data, size_t size, const std::string& extension) {
  const std::string path = "/dev/shm/flowmotion-fuzz-" + std::to_string(getpid()) + "." + extension;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  if (!out) throw std::runtime_error("cannot write the fuzz input to " + path);
  return path;
}

}  // namespace flowmotion::fuzz
