// A walk of a pickle's opcodes (Python's pickle protocols 0-5, as pickletools documents them) that
// checks what makes an unpickler allocate before it reads: LibTorch's unpickler sizes a string by the
// length its opcode claims and fills that much before it finds the bytes missing, and grows its memo
// to whatever index a PUT names. Nothing is built; the checkpoint reader runs it on data.pkl first.
#pragma once

#include <cstddef>

namespace flowmotion {

// Throws FormatError saying where (the byte offset) and what is wrong when the pickle `data[size]`:
//   - holds a length-prefixed string or byte string (SHORT_BINSTRING, BINUNICODE, BINBYTES8, ...)
//     whose length exceeds the bytes after it ("a string claims N bytes where M remain"), or a FRAME
//     longer than the rest;
//   - stores a memo entry (BINPUT, LONG_BINPUT) beyond the next free index (picklers number their
//     entries 0, 1, 2, ...);
//   - ends inside an opcode's argument, holds an opcode no pickle protocol has, or has no STOP.
// The bytes after STOP are not read (nor are they by an unpickler).
void check_pickle(const char* data, size_t size);

}  // namespace flowmotion
