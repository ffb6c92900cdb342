// Internal to lightfield/ (not installed, not for other modules): what view
// selection answered at the rays of mesh vertices, kept over one render's
// SampleSpans calls on every thread (the triangles of neighbouring tiles share
// their vertices, so each vertex is selected once per render instead of once per
// tile; the depth-map proxy's DepthAtVertex).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <unordered_map>

namespace rayspace::lightfield {

// Entries keyed by a ray's six coordinates, compared bit for bit (a key is one
// exact ray: -0 and +0 differ, a NaN matches itself), in shards with their own
// locks. An entry must be a pure function of its key: then neither what the
// table holds, nor which thread made an entry, nor when it is cleared changes
// any answer. Thread-safe.
template <typename Entry>
class VertexTable {
 public:
  using Key = std::array<double, 6>;

  // The entry of `key`; make() computes it if the table has none (outside the
  // lock: two threads may both compute it, and get the same entry).
  template <typename Make>
  Entry Get(const Key& key, Make&& make) {
    Shard& shard = shards_[BitHash{}(key) % kShards];
    {
      std::lock_guard<std::mutex> lock(shard.mutex);
      const auto found = shard.entries.find(key);
      if (found != shard.entries.end()) return found->second;
    }
    Entry entry = make();
    std::lock_guard<std::mutex> lock(shard.mutex);
    // Bounded memory: a full shard starts again (a miss recomputes the same entry).
    if (shard.entries.size() >= kShardCapacity) shard.entries.clear();
    shard.entries.emplace(key, entry);
    return entry;
  }

  void Clear() {
    for (Shard& shard : shards_) {
      std::lock_guard<std::mutex> lock(shard.mutex);
      shard.entries.clear();
    }
  }

 private:
  struct BitHash {
    size_t operator()(const Key& key) const {
      uint64_t hash = 0xcbf29ce484222325u;
      for (double v : key) {
        uint64_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        hash = (hash ^ bits) * 0x100000001b3u;
        hash ^= hash >> 29;
      }
      return static_cast<size_t>(hash);
    }
  };
  struct BitEqual {
    bool operator()(const Key& a, const Key& b) const {
      return std::memcmp(a.data(), b.data(), sizeof(Key)) == 0;
    }
  };
  // 16 x 4096 entries: the vertices of a mesh of about 8000 x 8000 pixels at 32
  // pixels per cell, a few hundred bytes each.
  static constexpr size_t kShards = 16, kShardCapacity = 4096;
  struct Shard {
    std::mutex mutex;
    std::unordered_map<Key, Entry, BitHash, BitEqual> entries;
  };
  std::array<Shard, kShards> shards_;
};

}  // namespace rayspace::lightfield
