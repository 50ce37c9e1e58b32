// SHA-256 (FIPS 180-4), the digest the checkpoint archive stores with its contents: fed in pieces,
// finished once into 32 bytes, shown as 64 lowercase hex digits.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace flowmotion {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t size);
  // The digest of everything fed so far, as hex; the object cannot be fed afterwards.
  std::string hex_digest();

 private:
  void compress(const uint8_t* block);  // one 64-byte block into state_

  std::array<uint32_t, 8> state_;
  std::array<uint8_t, 64> buffer_{};
  size_t buffered_ = 0;
  uint64_t total_bytes_ = 0;
  bool finished_ = false;
};

}  // namespace flowmotion
