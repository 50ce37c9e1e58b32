#include "file_bytes.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "flowmotion/common/error.hpp"

namespace flowmotion::detail {

namespace {
std::string reason() { return errno ? std::strerror(errno) : "unknown error"; }
}  // namespace

std::string read_file_bytes(const std::string& path, const std::string& kind) {
  if (std::filesystem::is_directory(path)) throw IoError("cannot open " + kind + " file '" + path + "': it is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot open " + kind + " file '" + path + "': " + reason());
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) throw IoError("cannot read " + kind + " file '" + path + "': " + reason());
  return content.str();
}

void write_file_bytes(const std::string& path, const std::string& bytes, const std::string& kind) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError("cannot write " + kind + " file '" + path + "': " + reason());
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError("cannot write " + kind + " file '" + path + "': " + reason());
}

}  // namespace flowmotion::detail
