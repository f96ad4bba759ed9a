#pragma once
// Content hashing (XXH3, 128 bits) for the work directory's skip-if-unchanged keys
// and for the checksums our file formats carry.

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace rayfold {

struct Hash128 {
  uint64_t low = 0;
  uint64_t high = 0;

  std::string hex() const;  // 32 lowercase hex digits, high word first
  friend bool operator==(const Hash128&, const Hash128&) = default;
};

Hash128 hash_bytes(std::span<const std::byte> bytes);
Hash128 hash_string(std::string_view text);
uint64_t hash64(std::span<const std::byte> bytes);

// Incremental hashing of several inputs into one key. Each value is length-prefixed,
// so ("ab","c") and ("a","bc") hash differently.
class Hasher {
 public:
  Hasher();
  ~Hasher();
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;

  Hasher& add(std::span<const std::byte> bytes);
  Hasher& add(std::string_view text);
  Hasher& add(int64_t value);
  Hasher& add(double value);
  Hash128 finish() const;

 private:
  void* state_;  // XXH3_state_t, kept opaque so xxhash.h stays out of our headers
};

}  // namespace rayfold
