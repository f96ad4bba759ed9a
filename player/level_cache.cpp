#include "player/level_cache.h"

#include <cmath>

namespace rayfold::player {

double LevelCache::lifetime(uint32_t level_from_leaf) const {
  return settings_.lifetime_frames * std::pow(settings_.lifetime_growth, double(level_from_leaf));
}

bool LevelCache::expired(const Entry& e, uint64_t frame) const {
  return double(frame - e.last_used) > lifetime(e.level);
}

void LevelCache::begin_frame(uint64_t frame) {
  frame_ = frame;
  for (auto it = entries_.begin(); it != entries_.end();) {
    if (expired(it->second, frame)) {
      counters_.bytes -= size_t(it->second.buffer.size());
      ++counters_.expired;
      it = entries_.erase(it);
    } else {
      ++it;
    }
  }
}

const gpu::Buffer* LevelCache::find(uint32_t image) {
  auto it = entries_.find(image);
  if (it == entries_.end()) return nullptr;
  it->second.last_used = frame_;
  ++counters_.hits;
  return &it->second.buffer;
}

const gpu::Buffer* LevelCache::held(uint32_t image) const {
  const auto it = entries_.find(image);
  return it == entries_.end() ? nullptr : &it->second.buffer;
}

const gpu::Buffer& LevelCache::insert(uint32_t image, uint32_t level_from_leaf, gpu::Buffer buffer) {
  ++counters_.decodes;
  counters_.bytes += size_t(buffer.size());
  Entry& e = entries_[image];
  if (e.buffer.size()) counters_.bytes -= size_t(e.buffer.size());
  e = Entry{std::move(buffer), level_from_leaf, frame_};
  enforce_bound();
  counters_.peak_bytes = std::max(counters_.peak_bytes, counters_.bytes);
  return entries_.at(image).buffer;
}

void LevelCache::enforce_bound() {
  while (counters_.bytes > settings_.memory_bound) {
    // The least recently used image not held by the current frame; among equals the one whose
    // lifetime is shortest, as it would go first anyway.
    auto victim = entries_.end();
    for (auto it = entries_.begin(); it != entries_.end(); ++it) {
      if (it->second.last_used == frame_) continue;
      if (victim == entries_.end() || it->second.last_used < victim->second.last_used ||
          (it->second.last_used == victim->second.last_used && it->second.level < victim->second.level))
        victim = it;
    }
    if (victim == entries_.end()) return;  // everything left is in use this frame
    counters_.bytes -= size_t(victim->second.buffer.size());
    ++counters_.evicted;
    entries_.erase(victim);
  }
}

}  // namespace rayfold::player
