#pragma once
// The player's cache of decoded level images (thesis 4.7). An image of pyramid level ℓ, counted
// from the leaves (ℓ = 0 the finest level, shared by one sample; higher levels by 2^ℓ-fold more),
// stays alive for T = L·F^ℓ frames after the frame that last used it, so the coarse levels that a
// path through a block keeps needing are decoded once per block visit. Past the memory bound the
// cache evicts, first the expired images, then the least recently used ones, never one the
// current frame holds.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>

#include "engine/gpu/buffer.h"

namespace rayfold::player {

struct CacheSettings {
  double lifetime_frames = 20;              // L
  double lifetime_growth = 4;               // F
  size_t memory_bound = size_t{256} << 20;  // bytes of decoded images kept
};

struct CacheCounters {
  size_t decodes = 0;  // images inserted (each a decode)
  size_t hits = 0;
  size_t expired = 0;  // evicted at the end of their lifetime
  size_t evicted = 0;  // evicted early for the memory bound
  size_t bytes = 0;    // held now
  size_t peak_bytes = 0;
};

class LevelCache {
 public:
  explicit LevelCache(const CacheSettings& settings = {}) : settings_(settings) {}

  // Frames an image of level ℓ (from the leaves) lives after its last use: L·F^ℓ.
  double lifetime(uint32_t level_from_leaf) const;

  // Starts frame `frame` (increasing): drops images whose lifetime ended before it.
  void begin_frame(uint64_t frame);
  // The decoded image, marked used by the current frame; null if absent.
  const gpu::Buffer* find(uint32_t image);
  bool contains(uint32_t image) const { return entries_.count(image) != 0; }
  // The decoded image without counting a use (for a frame that already looked it up); null if absent.
  const gpu::Buffer* held(uint32_t image) const;
  // Adds a freshly decoded image used by the current frame, evicting others if the bound needs
  // it (the current frame's images stay even beyond the bound).
  const gpu::Buffer& insert(uint32_t image, uint32_t level_from_leaf, gpu::Buffer buffer);

  const CacheCounters& counters() const { return counters_; }
  size_t size() const { return entries_.size(); }
  const CacheSettings& settings() const { return settings_; }

 private:
  struct Entry {
    gpu::Buffer buffer;
    uint32_t level = 0;
    uint64_t last_used = 0;
  };
  bool expired(const Entry& e, uint64_t frame) const;
  void enforce_bound();

  CacheSettings settings_;
  std::map<uint32_t, Entry> entries_;
  uint64_t frame_ = 0;
  CacheCounters counters_;
};

}  // namespace rayfold::player
