// The pickle walk: what LibTorch writes passes; a length beyond the pickle's end, a memo index
// beyond the next free one, a cut argument, a byte that is no opcode and a missing STOP are refused.
#include <gtest/gtest.h>
#include <torch/csrc/jit/serialization/pickle.h>
#include <torch/torch.h>

#include <string>
#include <vector>

#include "flowmotion/common/error.hpp"
#include "flowmotion/model/pickle_check.hpp"

namespace {

using flowmotion::check_pickle;
using namespace std::string_literals;

std::string refusal(const std::string& pickle) {
  try {
    check_pickle(pickle.data(), pickle.size());
  } catch (const flowmotion::FormatError& error) {
    return error.what();
  }
  return "accepted";
}

// `value` as `bytes` little-endian bytes.
std::string little_endian(uint64_t value, int bytes) {
  std::string out;
  for (int i = 0; i < bytes; ++i) out += char((value >> (8 * i)) & 0xff);
  return out;
}

const std::string kProtocol2 = "\x80\x02"s;

TEST(PickleCheck, AcceptsWhatLibTorchWrites) {
  c10::impl::GenericDict dict(c10::StringType::get(), c10::AnyType::get());
  dict.insert("format", std::string(300, 'f'));  // longer than a SHORT_BINUNICODE
  dict.insert("steps", int64_t(1) << 40);
  dict.insert("rate", 1e-4);
  dict.insert("flag", true);
  dict.insert("weights", torch::arange(6, torch::kFloat32));
  c10::List<std::string> words;
  for (int i = 0; i < 300; ++i) words.push_back("word" + std::to_string(i));  // memo indices beyond 255
  dict.insert("words", words);
  std::vector<at::Tensor> tensors;
  const std::vector<char> pickle = torch::jit::pickle(dict, &tensors);
  EXPECT_NO_THROW(check_pickle(pickle.data(), pickle.size()));
}

TEST(PickleCheck, AcceptsPythonsProtocolTwoOpcodes) {
  // {'a': [1, 2.5, None, True], 'b': b'xy', 'c': 'é'} as Python's pickle protocol 2 writes it, by hand.
  const std::string pickle = kProtocol2 + "}q\x00(X\x01\x00\x00\x00"s + "aq\x01]q\x02(K\x01G@\x04\x00\x00\x00\x00\x00\x00"s +
                             "N\x88"s + "eX\x01\x00\x00\x00"s + "bq\x03"s + "c_codecs\nencode\nq\x04X\x02\x00\x00\x00xyq\x05"s +
                             "X\x06\x00\x00\x00latin1q\x06\x86q\x07Rq\x08X\x01\x00\x00\x00"s +
                             "cq\x09X\x02\x00\x00\x00\xc3\xa9"s + "q\x0au."s;
  EXPECT_EQ(refusal(pickle), "accepted");
}

TEST(PickleCheck, AStringLongerThanTheRestIsRefused) {
  // BINUNICODE at byte 2 claiming 0xffffff00 bytes, followed by 5 bytes and STOP.
  const std::string unicode = kProtocol2 + "X" + little_endian(0xffffff00u, 4) + "hello.";
  EXPECT_EQ(refusal(unicode), "at byte 2, a string (BINUNICODE) claims 4294967040 bytes where 6 remain");
  const std::string bytes8 = kProtocol2 + "\x8e" + little_endian(uint64_t(1) << 62, 8) + "ab.";
  EXPECT_EQ(refusal(bytes8),
            "at byte 2, a string (BINBYTES8) claims " + std::to_string(uint64_t(1) << 62) + " bytes where 3 remain");
  const std::string short_string = kProtocol2 + "U\xc8" + "abc.";
  EXPECT_EQ(refusal(short_string), "at byte 2, a string (SHORT_BINSTRING) claims 200 bytes where 4 remain");
  // A negative BINSTRING length is no smaller claim.
  EXPECT_NE(refusal(kProtocol2 + "T" + little_endian(0xffffffffu, 4) + "ab.").find("claims 4294967295 bytes"), std::string::npos);
  // Exactly the bytes that remain is a string that fits.
  EXPECT_EQ(refusal(kProtocol2 + "X" + little_endian(5, 4) + "hello."), "accepted");
}

TEST(PickleCheck, AFrameLongerThanTheRestIsRefused) {
  EXPECT_EQ(refusal("\x80\x04\x95"s + little_endian(1000, 8) + "N."), "at byte 2, a FRAME claims 1000 bytes where 2 remain");
}

TEST(PickleCheck, AMemoEntryBeyondTheNextFreeIndexIsRefused) {
  EXPECT_EQ(refusal(kProtocol2 + "Nq\x00Nq\x01Nq\x00."s), "accepted");  // 0, 1, then overwriting 0
  EXPECT_EQ(refusal(kProtocol2 + "Nq\x00Nr"s + little_endian(4000000000u, 4) + "."),
            "at byte 6, LONG_BINPUT stores memo entry 4000000000 where the memo holds 1");
  EXPECT_EQ(refusal(kProtocol2 + "Nq\x05."), "at byte 3, BINPUT stores memo entry 5 where the memo holds 0");
}

TEST(PickleCheck, ACutOrForeignPickleIsRefused) {
  EXPECT_EQ(refusal(kProtocol2 + "X\x05\x00"s), "at byte 2, the pickle ends inside BINUNICODE");
  EXPECT_EQ(refusal(kProtocol2 + "J\x01\x02"), "at byte 2, the pickle ends inside BININT");
  EXPECT_EQ(refusal(kProtocol2 + "ctorch\nFloatStorage"), "at byte 2, the pickle ends inside the text argument of GLOBAL");
  EXPECT_EQ(refusal(kProtocol2 + "N\xff."), "at byte 3, byte 255 is no pickle opcode");
  EXPECT_EQ(refusal(kProtocol2 + "N"), "at byte 3, the pickle ends without its STOP opcode");
  EXPECT_EQ(refusal(""), "at byte 0, the pickle ends without its STOP opcode");
}

}  // namespace
