#include "flowmotion/model/pickle_check.hpp"

#include <cstdint>
#include <string>

#include "flowmotion/common/error.hpp"

namespace flowmotion {
namespace {

// How an opcode's argument is laid out (pickletools' argument descriptors).
enum class Argument {
  none,
  fixed,     // `bytes` bytes
  counted,   // a little-endian length of `bytes` bytes, then that many bytes of string data
  line,      // text up to a newline
  two_lines  // GLOBAL and INST: module and name, each up to a newline
};

struct Opcode {
  const char* name = nullptr;  // nullptr: no protocol has this opcode
  Argument argument = Argument::none;
  int bytes = 0;
};

// The opcodes of protocols 0 to 5 by their byte.
struct OpcodeTable {
  Opcode codes[256];
  OpcodeTable() {
    auto set = [&](unsigned char code, const char* name, Argument argument = Argument::none, int bytes = 0) {
      codes[code] = {name, argument, bytes};
    };
    for (unsigned char code :
         {'(', '.', '0', '1', '2', 'N', 'Q', 'R', 'a', 'b', 'd', '}', 'e', 'l', ']', 'o', 's', 't', ')', 'u'})
      set(code, "an opcode without argument");
    for (unsigned char code = 0x81; code <= 0x94; ++code) set(code, "an opcode without argument");
    set(0x97, "NEXT_BUFFER");
    set(0x98, "READONLY_BUFFER");
    set('K', "BININT1", Argument::fixed, 1);
    set('h', "BINGET", Argument::fixed, 1);
    set('q', "BINPUT", Argument::fixed, 1);
    set(0x80, "PROTO", Argument::fixed, 1);
    set(0x82, "EXT1", Argument::fixed, 1);
    set('M', "BININT2", Argument::fixed, 2);
    set(0x83, "EXT2", Argument::fixed, 2);
    set('J', "BININT", Argument::fixed, 4);
    set('j', "LONG_BINGET", Argument::fixed, 4);
    set('r', "LONG_BINPUT", Argument::fixed, 4);
    set(0x84, "EXT4", Argument::fixed, 4);
    set('G', "BINFLOAT", Argument::fixed, 8);
    set(0x95, "FRAME", Argument::fixed, 8);
    set('U', "SHORT_BINSTRING", Argument::counted, 1);
    set('C', "SHORT_BINBYTES", Argument::counted, 1);
    set(0x8c, "SHORT_BINUNICODE", Argument::counted, 1);
    set(0x8a, "LONG1", Argument::counted, 1);
    set('T', "BINSTRING", Argument::counted, 4);
    set('B', "BINBYTES", Argument::counted, 4);
    set('X', "BINUNICODE", Argument::counted, 4);
    set(0x8b, "LONG4", Argument::counted, 4);
    set(0x8d, "BINUNICODE8", Argument::counted, 8);
    set(0x8e, "BINBYTES8", Argument::counted, 8);
    set(0x96, "BYTEARRAY8", Argument::counted, 8);
    for (unsigned char code : {'I', 'L', 'F', 'S', 'V', 'g', 'p', 'P'}) set(code, "a text opcode", Argument::line);
    set('c', "GLOBAL", Argument::two_lines);
    set('i', "INST", Argument::two_lines);
  }
};

// The little-endian unsigned integer of `bytes` bytes at `at`.
uint64_t little_endian(const unsigned char* at, int bytes) {
  uint64_t value = 0;
  for (int i = bytes - 1; i >= 0; --i) value = value << 8 | at[i];
  return value;
}

}  // namespace

void check_pickle(const char* data, size_t size) {
  static const OpcodeTable table;
  const auto* bytes = reinterpret_cast<const unsigned char*>(data);
  uint64_t memo_entries = 0;  // one past the highest memo index stored so far
  size_t at = 0;
  auto fail = [&](size_t offset, const std::string& problem) {
    throw FormatError("at byte " + std::to_string(offset) + ", " + problem);
  };
  while (at < size) {
    const size_t start = at;
    const unsigned char code = bytes[at++];
    const Opcode& opcode = table.codes[code];
    if (!opcode.name) fail(start, "byte " + std::to_string(code) + " is no pickle opcode");
    if (code == '.') return;           // STOP
    if (code == 0x94) ++memo_entries;  // MEMOIZE stores at the next free index
    const size_t remaining = size - at;
    switch (opcode.argument) {
      case Argument::none:
        break;
      case Argument::fixed: {
        if (remaining < static_cast<size_t>(opcode.bytes)) fail(start, "the pickle ends inside " + std::string(opcode.name));
        const uint64_t value = little_endian(bytes + at, opcode.bytes);
        at += static_cast<size_t>(opcode.bytes);
        if (code == 'q' || code == 'r') {
          if (value > memo_entries)
            fail(start, std::string(opcode.name) + " stores memo entry " + std::to_string(value) + " where the memo holds " +
                            std::to_string(memo_entries));
          if (value == memo_entries) ++memo_entries;
        } else if (code == 0x95 && value > size - at) {
          fail(start, "a FRAME claims " + std::to_string(value) + " bytes where " + std::to_string(size - at) + " remain");
        }
        break;
      }
      case Argument::counted: {
        if (remaining < static_cast<size_t>(opcode.bytes)) fail(start, "the pickle ends inside " + std::string(opcode.name));
        const uint64_t length = little_endian(bytes + at, opcode.bytes);
        at += static_cast<size_t>(opcode.bytes);
        // BINSTRING and LONG4 lengths are signed: a negative one reads as a huge unsigned value here.
        if (length > size - at)
          fail(start, "a string (" + std::string(opcode.name) + ") claims " + std::to_string(length) + " bytes where " +
                          std::to_string(size - at) + " remain");
        at += static_cast<size_t>(length);
        break;
      }
      case Argument::line:
      case Argument::two_lines:
        for (int line = 0; line < (opcode.argument == Argument::line ? 1 : 2); ++line) {
          while (at < size && bytes[at] != '\n') ++at;
          if (at == size) fail(start, "the pickle ends inside the text argument of " + std::string(opcode.name));
          ++at;
        }
        break;
    }
  }
  fail(size, "the pickle ends without its STOP opcode");
}

}  // namespace flowmotion
