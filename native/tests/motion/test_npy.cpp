#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "flowmotion/common/error.hpp"
#include "flowmotion/motion/npy.hpp"
#include "test_support.hpp"

namespace flowmotion {
namespace {

// A .npy file assembled by hand from its parts (format version 1.0 unless told otherwise), so the
// parser is checked against the published layout rather than against our own writer.
std::string hand_made_npy(const std::string& header, const std::string& payload, int major = 1) {
  std::string out = "\x93NUMPY";
  out.push_back(static_cast<char>(major));
  out.push_back(0);
  const size_t size = header.size();
  out.push_back(static_cast<char>(size & 0xff));
  out.push_back(static_cast<char>((size >> 8) & 0xff));
  if (major > 1) {
    out.push_back(static_cast<char>((size >> 16) & 0xff));
    out.push_back(static_cast<char>((size >> 24) & 0xff));
  }
  return out + header + payload;
}

template <typename T>
std::string bytes_of(std::initializer_list<T> values, bool big_endian = false) {
  std::string out;
  for (T value : values) {
    char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if (big_endian)
      for (size_t i = sizeof(T); i-- > 0;) out.push_back(raw[i]);
    else out.append(raw, sizeof(T));
  }
  return out;
}

FloatArray parse(const std::string& bytes) { return parse_npy(bytes.data(), bytes.size(), "memory.npy"); }

std::string format_error_of(const std::string& bytes) {
  try {
    parse(bytes);
  } catch (const FormatError& error) {
    return error.what();
  }
  return "";
}

TEST(Npy, ReadsLittleEndianFloat32) {
  const auto array = parse(hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }\n",
                                         bytes_of<float>({1.5f, -2.0f, 0.25f, 1e30f})));
  EXPECT_EQ(array.shape, (std::vector<int64_t>{2, 2}));
  EXPECT_EQ(array.data, (std::vector<float>{1.5f, -2.0f, 0.25f, 1e30f}));
}

TEST(Npy, ConvertsFloat64FortranOrderToCOrderFloat32) {
  // Fortran order lists the 2x3 matrix [[1,2,3],[4,5,6]] column by column.
  const auto array =
      parse(hand_made_npy("{'fortran_order': True, 'shape': (2, 3), 'descr': '<f8'}", bytes_of<double>({1, 4, 2, 5, 3, 6})));
  EXPECT_EQ(array.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(array.data, (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST(Npy, ReadsBigEndianAndIntegerAndBoolAndHalfDtypes) {
  EXPECT_EQ(
      parse(hand_made_npy("{'descr': '>i2', 'fortran_order': False, 'shape': (3,), }", bytes_of<int16_t>({-300, 7, 32767}, true)))
          .data,
      (std::vector<float>{-300, 7, 32767}));
  EXPECT_EQ(parse(hand_made_npy("{'descr': '|u1', 'fortran_order': False, 'shape': (2,), }", bytes_of<uint8_t>({255, 3}))).data,
            (std::vector<float>{255, 3}));
  EXPECT_EQ(
      parse(hand_made_npy("{'descr': '<i8', 'fortran_order': False, 'shape': (2,), }", bytes_of<int64_t>({-5, 1LL << 40}))).data,
      (std::vector<float>{-5, static_cast<float>(1LL << 40)}));
  EXPECT_EQ(parse(hand_made_npy("{'descr': '|b1', 'fortran_order': False, 'shape': (2,), }", bytes_of<uint8_t>({1, 0}))).data,
            (std::vector<float>{1, 0}));
  // binary16: 0x3C00 = 1, 0xC000 = -2, 0x3800 = 0.5, 0x0001 = 2^-24 (smallest subnormal).
  EXPECT_EQ(parse(hand_made_npy("{'descr': '<f2', 'fortran_order': False, 'shape': (4,), }",
                                bytes_of<uint16_t>({0x3C00, 0xC000, 0x3800, 0x0001})))
                .data,
            (std::vector<float>{1.0f, -2.0f, 0.5f, std::ldexp(1.0f, -24)}));
}

TEST(Npy, ReadsVersion2ScalarsAndEmptyArrays) {
  const auto scalar =
      parse(hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (), }", bytes_of<float>({42.0f}), 2));
  EXPECT_TRUE(scalar.shape.empty());
  EXPECT_EQ(scalar.data, std::vector<float>{42.0f});
  const auto empty = parse(hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (0, 22, 3), }", ""));
  EXPECT_EQ(empty.shape, (std::vector<int64_t>{0, 22, 3}));
  EXPECT_EQ(empty.numel(), 0);
}

TEST(Npy, RejectsMalformedFilesSayingWhatIsWrong) {
  const std::string good_header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
  const std::string two_floats = bytes_of<float>({1, 2});
  const struct {
    std::string bytes;
    std::string expected;
  } cases[] = {
      {"\x93NUMPX" + hand_made_npy(good_header, two_floats).substr(6), "magic"},
      {hand_made_npy(good_header, two_floats, 4), "version 4.0"},
      {hand_made_npy("{'descr': '<f4', 'shape': (2,), }", two_floats), "lacks the key 'fortran_order'"},
      {hand_made_npy("{'descr': '|O', 'fortran_order': False, 'shape': (2,), }", two_floats), "unsupported dtype '|O'"},
      {hand_made_npy("{'descr': '<U4', 'fortran_order': False, 'shape': (2,), }", two_floats), "unsupported dtype '<U4'"},
      {hand_made_npy("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (2,), }", two_floats), "quoted string"},
      {hand_made_npy("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (2,), }", two_floats), "True or False"},
      {hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, x), }", two_floats), "dimension"},
      {hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'extra': 1}", two_floats),
       "unexpected header key 'extra'"},
      {hand_made_npy("{'descr' '<f4'}", ""), "expected ':'"},
      {hand_made_npy(good_header, two_floats.substr(0, 7)), "truncated"},
      {hand_made_npy(good_header, two_floats + "x"), "1 bytes more"},
      {hand_made_npy("{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999, 99999999999, 9999999), }", two_floats),
       "truncated"},
      {hand_made_npy(good_header, two_floats).substr(0, 9), "header length"},
      {hand_made_npy(good_header, two_floats).substr(0, 30), "header claims"},
  };
  for (const auto& c : cases) {
    const std::string message = format_error_of(c.bytes);
    EXPECT_NE(message.find("memory.npy"), std::string::npos) << message;
    EXPECT_NE(message.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << message;
  }
}

TEST(Npy, WritesAlignedVersion1HeadersThatReadBack) {
  const auto dir = testing::scratch_dir();
  std::mt19937 random(7);
  std::normal_distribution<float> value;
  for (const std::vector<int64_t>& shape : {std::vector<int64_t>{}, {0}, {5}, {170, 22, 3}, {2, 0, 4}, {1, 1, 1, 1, 263}}) {
    FloatArray array(shape);
    for (float& v : array.data) v = value(random);
    const std::string bytes = encode_npy(array);
    const auto header_size = static_cast<size_t>(static_cast<unsigned char>(bytes[8])) |
                             static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8;
    // The format's rule: the data starts at a multiple of 64 bytes, after a header ending in '\n'.
    EXPECT_EQ((10 + header_size) % 64, 0u);
    EXPECT_EQ(bytes[9 + header_size], '\n');
    EXPECT_EQ(bytes.size(), 10 + header_size + 4 * array.data.size());

    const auto path = (dir / "round_trip.npy").string();
    write_npy(path, array);
    const auto back = read_npy(path);
    EXPECT_EQ(back.shape, shape);
    EXPECT_EQ(back.data, array.data);
  }
}

TEST(Npy, ReadsTheReferenceClipWithItsPublishedBoneLengths) {
  FLOWMOTION_REQUIRE_REFERENCE_DATA(reference);
  const auto joints = read_npy(reference + "/new_joints/012314.npy");
  ASSERT_EQ(joints.shape, (std::vector<int64_t>{170, 22, 3}));
  // Spec: bone length of the left knee (joint 4, parent 1) is 0.39362 on every frame.
  auto at = [&](int frame, int joint, int axis) { return joints.data[(frame * 22 + joint) * 3 + axis]; };
  for (int frame : {0, 169}) {
    const double dx = at(frame, 4, 0) - at(frame, 1, 0), dy = at(frame, 4, 1) - at(frame, 1, 1),
                 dz = at(frame, 4, 2) - at(frame, 1, 2);
    EXPECT_NEAR(std::sqrt(dx * dx + dy * dy + dz * dz), 0.39362, 1e-5);
  }
  EXPECT_EQ(read_npy(reference + "/Mean.npy").shape, std::vector<int64_t>{263});
}

TEST(Npy, FileErrorsNameThePath) {
  const auto dir = testing::scratch_dir();
  const std::string missing = (dir / "missing.npy").string();
  try {
    read_npy(missing);
    FAIL() << "no error";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find(missing), std::string::npos) << error.what();
  }
  EXPECT_THROW(read_npy(dir.string()), IoError);
  const std::string unwritable = (dir / "no_such_folder" / "out.npy").string();
  try {
    write_npy(unwritable, FloatArray({2}));
    FAIL() << "no error";
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find(unwritable), std::string::npos) << error.what();
  }
  const std::string bad = (dir / "bad.npy").string();
  std::ofstream(bad) << "not an npy file";
  try {
    read_npy(bad);
    FAIL() << "no error";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find(bad), std::string::npos) << error.what();
  }
}

// Random damage to valid files must only ever produce FormatError (or, rarely, a different valid
// array), never a crash or another exception. Run under ASan/UBSan to catch memory errors too.
TEST(Npy, RandomlyDamagedFilesGiveFormatErrorsOnly) {
  std::mt19937 random(2024);
  const std::vector<std::string> seeds = {
      encode_npy(FloatArray({3, 4})),
      hand_made_npy("{'descr': '>f8', 'fortran_order': True, 'shape': (2, 2), }", bytes_of<double>({1, 2, 3, 4})),
      hand_made_npy("{'descr': '<i2', 'fortran_order': False, 'shape': (3L,), }", bytes_of<int16_t>({1, 2, 3}), 3),
  };
  const std::string header_alphabet = "{}()',:' TrueFalsdcp_ho<>|=fiub0123456789L\n\"";
  int format_errors = 0;
  constexpr int kMutations = 6000;
  for (int round = 0; round < kMutations; ++round) {
    std::string bytes = seeds[round % seeds.size()];
    const int edits = 1 + static_cast<int>(random() % 4);
    for (int e = 0; e < edits && !bytes.empty(); ++e) {
      const size_t at = random() % bytes.size();
      switch (random() % 5) {
        case 0:
          bytes[at] = static_cast<char>(bytes[at] ^ (1 << (random() % 8)));
          break;
        case 1:
          bytes[at] = static_cast<char>(random());
          break;
        case 2:
          bytes.resize(at);
          break;
        case 3:
          bytes.insert(at, 1, header_alphabet[random() % header_alphabet.size()]);
          break;
        default:
          bytes.erase(at, 1 + random() % 8);
          break;
      }
    }
    try {
      const FloatArray array = parse(bytes);
      EXPECT_EQ(static_cast<int64_t>(array.data.size()), shape_numel(array.shape));
    } catch (const FormatError&) {
      ++format_errors;
    }
  }
  EXPECT_GT(format_errors, kMutations / 2);
}

}  // namespace
}  // namespace flowmotion
