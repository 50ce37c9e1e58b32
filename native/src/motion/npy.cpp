#include "flowmotion/motion/npy.hpp"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "file_bytes.hpp"
#include "flowmotion/common/error.hpp"

namespace flowmotion {

namespace {

constexpr char kMagic[] = "\x93NUMPY";
constexpr size_t kMagicSize = 6;
// NumPy aligns the data to 64 bytes so it can be memory-mapped.
constexpr size_t kHeaderAlignment = 64;
constexpr size_t kMaxVersion1HeaderSize = 65535;

[[noreturn]] void fail(const std::string& source, const std::string& problem) {
  throw FormatError("'" + source + "' is not a valid NPY file: " + problem);
}

struct ElementType {
  char kind = 0;    // 'f' float, 'i' signed, 'u' unsigned, 'b' bool
  size_t size = 0;  // bytes per element
  bool big_endian = false;
};

struct Header {
  ElementType type;
  bool fortran_order = false;
  std::vector<int64_t> shape;
};

// The header is a Python dict literal, e.g. {'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }
// This parses exactly that subset: string keys, a string, a boolean and a tuple of ints.
class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  Header parse() {
    Header header;
    bool has_descr = false, has_fortran = false, has_shape = false;
    expect('{');
    while (true) {
      skip_space();
      if (peek() == '}') break;
      const std::string key = parse_string();
      expect(':');
      if (key == "descr") {
        if (has_descr) fail_here("key 'descr' appears twice");
        header.type = parse_element_type(parse_string());
        has_descr = true;
      } else if (key == "fortran_order") {
        if (has_fortran) fail_here("key 'fortran_order' appears twice");
        header.fortran_order = parse_bool();
        has_fortran = true;
      } else if (key == "shape") {
        if (has_shape) fail_here("key 'shape' appears twice");
        header.shape = parse_shape();
        has_shape = true;
      } else {
        fail_here("unexpected header key '" + key + "'");
      }
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != '}') fail_here("expected ',' or '}'");
    }
    ++pos_;
    skip_space();
    if (pos_ != text_.size()) fail_here("unexpected text after the header dictionary");
    if (!has_descr) fail(source_, "header lacks the key 'descr'");
    if (!has_fortran) fail(source_, "header lacks the key 'fortran_order'");
    if (!has_shape) fail(source_, "header lacks the key 'shape'");
    return header;
  }

 private:
  [[noreturn]] void fail_here(const std::string& problem) const {
    fail(source_, problem + " at character " + std::to_string(pos_) + " of the header");
  }

  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }

  void expect(char c) {
    skip_space();
    if (peek() != c) fail_here(std::string("expected '") + c + "'");
    ++pos_;
  }

  std::string parse_string() {
    skip_space();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail_here("expected a quoted string");
    const size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string::npos) fail_here("unterminated string");
    std::string value = text_.substr(pos_ + 1, end - pos_ - 1);
    pos_ = end + 1;
    return value;
  }

  bool parse_bool() {
    skip_space();
    for (const auto& [word, value] : {std::pair<const char*, bool>{"True", true}, {"False", false}}) {
      const size_t length = std::strlen(word);
      if (text_.compare(pos_, length, word) == 0) {
        pos_ += length;
        return value;
      }
    }
    fail_here("expected True or False");
  }

  std::vector<int64_t> parse_shape() {
    expect('(');
    std::vector<int64_t> shape;
    while (true) {
      skip_space();
      if (peek() == ')') break;
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail_here("expected a dimension");
      int64_t extent = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        const int digit = peek() - '0';
        if (extent > (std::numeric_limits<int64_t>::max() - digit) / 10) fail_here("dimension too large");
        extent = extent * 10 + digit;
        ++pos_;
      }
      if (peek() == 'L') ++pos_;  // Python 2 long literal, as written by old NumPy
      shape.push_back(extent);
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      if (peek() != ')') fail_here("expected ',' or ')' in the shape");
    }
    ++pos_;
    return shape;
  }

  ElementType parse_element_type(const std::string& descr) const {
    const std::string unsupported = "unsupported dtype '" + descr + "' (supported: float16/32/64, integers and bool)";
    if (descr.size() < 3) fail(source_, unsupported);
    ElementType type;
    const char order = descr[0];
    type.kind = descr[1];
    const std::string digits = descr.substr(2);
    if (order != '<' && order != '>' && order != '|' && order != '=') fail(source_, unsupported);
    if (digits.size() != 1 || !std::isdigit(static_cast<unsigned char>(digits[0]))) fail(source_, unsupported);
    type.size = static_cast<size_t>(digits[0] - '0');
    type.big_endian = order == '>';
    const bool size_ok =
        (type.kind == 'f' && (type.size == 2 || type.size == 4 || type.size == 8)) ||
        ((type.kind == 'i' || type.kind == 'u') && (type.size == 1 || type.size == 2 || type.size == 4 || type.size == 8)) ||
        (type.kind == 'b' && type.size == 1);
    if (!size_ok) fail(source_, unsupported);
    return type;
  }

  const std::string& text_;
  const std::string& source_;
  size_t pos_ = 0;
};

uint64_t load_unsigned(const unsigned char* bytes, size_t size, bool big_endian) {
  uint64_t value = 0;
  for (size_t i = 0; i < size; ++i) {
    const size_t index = big_endian ? i : size - 1 - i;
    value = (value << 8) | bytes[index];
  }
  return value;
}

// IEEE 754 binary16 -> float.
float half_to_float(uint16_t half) {
  const int sign = (half >> 15) & 1;
  const int exponent = (half >> 10) & 0x1f;
  const int mantissa = half & 0x3ff;
  float magnitude;
  if (exponent == 0) magnitude = std::ldexp(static_cast<float>(mantissa), -24);
  else if (exponent == 0x1f)
    magnitude = mantissa ? std::numeric_limits<float>::quiet_NaN() : std::numeric_limits<float>::infinity();
  else magnitude = std::ldexp(static_cast<float>(mantissa + 0x400), exponent - 25);
  return sign ? -magnitude : magnitude;
}

float load_element(const unsigned char* bytes, const ElementType& type) {
  const uint64_t raw = load_unsigned(bytes, type.size, type.big_endian);
  switch (type.kind) {
    case 'f':
      if (type.size == 2) return half_to_float(static_cast<uint16_t>(raw));
      if (type.size == 4) {
        const auto bits = static_cast<uint32_t>(raw);
        float value;
        std::memcpy(&value, &bits, sizeof value);
        return value;
      } else {
        double value;
        std::memcpy(&value, &raw, sizeof value);
        return static_cast<float>(value);
      }
    case 'i': {
      // Sign-extend from the element's width.
      const unsigned shift = static_cast<unsigned>(64 - 8 * type.size);
      const auto value = static_cast<int64_t>(raw << shift) >> shift;
      return static_cast<float>(value);
    }
    case 'b':
      return raw ? 1.0f : 0.0f;
    default:
      return static_cast<float>(raw);
  }
}

// For each element in C order, its index in the file's Fortran-ordered data.
std::vector<size_t> fortran_source_indices(const std::vector<int64_t>& shape, size_t count) {
  std::vector<size_t> indices(count);
  std::vector<int64_t> position(shape.size(), 0);
  for (size_t c = 0; c < count; ++c) {
    size_t offset = 0, stride = 1;
    for (size_t axis = 0; axis < shape.size(); ++axis) {
      offset += static_cast<size_t>(position[axis]) * stride;
      stride *= static_cast<size_t>(shape[axis]);
    }
    indices[c] = offset;
    for (size_t axis = shape.size(); axis-- > 0;) {
      if (++position[axis] < shape[axis]) break;
      position[axis] = 0;
    }
  }
  return indices;
}

}  // namespace

FloatArray parse_npy(const char* bytes, size_t size, const std::string& source) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes);
  if (size < kMagicSize + 2 || std::memcmp(bytes, kMagic, kMagicSize) != 0)
    fail(source, "it does not start with the NPY magic string \\x93NUMPY");
  const int major = data[kMagicSize], minor = data[kMagicSize + 1];
  if ((major != 1 && major != 2 && major != 3) || minor != 0)
    fail(source, "unsupported format version " + std::to_string(major) + "." + std::to_string(minor));
  const size_t length_size = major == 1 ? 2 : 4;
  const size_t prelude = kMagicSize + 2 + length_size;
  if (size < prelude) fail(source, "file ends inside the header length");
  const auto header_size = static_cast<size_t>(load_unsigned(data + kMagicSize + 2, length_size, false));
  if (header_size > size - prelude)
    fail(source, "header claims " + std::to_string(header_size) + " bytes but the file has only " +
                     std::to_string(size - prelude) + " after the prelude");
  const std::string header_text(bytes + prelude, header_size);
  const Header header = HeaderParser(header_text, source).parse();

  const size_t available = size - prelude - header_size;
  const size_t max_count = available / header.type.size;
  size_t count = 1;
  for (int64_t extent : header.shape) {
    if (extent != 0 && count > max_count / static_cast<size_t>(extent)) {
      count = max_count + 1;  // more elements than the data can hold, without overflowing
      break;
    }
    count *= static_cast<size_t>(extent);
  }
  for (int64_t extent : header.shape)
    if (extent == 0) count = 0;
  if (count > max_count)
    fail(source, "data is truncated: shape " + shape_string(header.shape) + " needs more than the " + std::to_string(available) +
                     " bytes present");
  if (count * header.type.size != available)
    fail(source, "data has " + std::to_string(available - count * header.type.size) + " bytes more than shape " +
                     shape_string(header.shape) + " needs");

  FloatArray out;
  out.shape = header.shape;
  out.data.resize(count);
  const unsigned char* payload = data + prelude + header_size;
  if (header.fortran_order && header.shape.size() > 1) {
    const std::vector<size_t> source_index = fortran_source_indices(header.shape, count);
    for (size_t i = 0; i < count; ++i) out.data[i] = load_element(payload + source_index[i] * header.type.size, header.type);
  } else {
    for (size_t i = 0; i < count; ++i) out.data[i] = load_element(payload + i * header.type.size, header.type);
  }
  return out;
}

FloatArray read_npy(const std::string& path) {
  const std::string bytes = detail::read_file_bytes(path, "NPY");
  return parse_npy(bytes.data(), bytes.size(), path);
}

std::string encode_npy(const FloatArray& array) {
  if (shape_numel(array.shape) != array.numel())
    throw std::invalid_argument("array of shape " + array.shape_string() + " holds " + std::to_string(array.numel()) + " values");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': " + array.shape_string() + ", }";
  const size_t length_size = kMagicSize + 2 + 2 + header.size() + 1 > kMaxVersion1HeaderSize ? 4 : 2;
  const size_t unpadded = kMagicSize + 2 + length_size + header.size() + 1;  // +1: the final '\n'
  header.append((kHeaderAlignment - unpadded % kHeaderAlignment) % kHeaderAlignment, ' ');
  header.push_back('\n');

  std::string out(kMagic, kMagicSize);
  out.push_back(static_cast<char>(length_size == 2 ? 1 : 2));
  out.push_back(0);
  for (size_t i = 0; i < length_size; ++i) out.push_back(static_cast<char>((header.size() >> (8 * i)) & 0xff));
  out += header;
  out.reserve(out.size() + array.data.size() * sizeof(float));
  for (float value : array.data) {
    uint32_t bits;
    std::memcpy(&bits, &value, sizeof bits);
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
  }
  return out;
}

void write_npy(const std::string& path, const FloatArray& array) { detail::write_file_bytes(path, encode_npy(array), "NPY"); }

}  // namespace flowmotion
