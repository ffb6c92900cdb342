// Internal to lightfield/ (not installed, not for other modules): what view
// selection answered at the rays of mesh vertices, kept over one render's
// SampleSpans calls, per thread (the triangles of neighbouring tiles share
// their vertices, so each vertex is selected once per render and thread instead
// of once per tile; DepthAtVertex and ViewsAtVertex).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <unordered_map>

namespace rayspace::lightfield {

// Entries keyed by a ray's six coordinates, compared bit for bit (a key is one
// exact ray: -0 and +0 differ, a NaN matches itself). Each thread keeps its own
// entries (no lock: with a shared table the two threads' lookups contended for
// longer than the selections they saved), tagged with the table's generation;
// Clear starts a new generation, which every thread's entries then fall out of.
// An entry must be a pure function of its key: then neither what a thread
// holds, nor which thread made an entry, nor when the table is cleared changes
// any answer. Thread-safe. (Tables of one Entry type share each thread's
// storage: a thread switching between two tables starts again, correctly.)
template <typename Entry>
class VertexTable {
 public:
  using Key = std::array<double, 6>;

  // The entry of `key`; make() computes it if this thread holds none.
  template <typename Make>
  Entry Get(const Key& key, Make&& make) {
    Local& local = ThreadEntries();
    const uint64_t generation = generation_.load(std::memory_order_acquire);
    if (local.generation != generation) {
      local.entries.clear();
      local.generation = generation;
    }
    const auto found = local.entries.find(key);
    if (found != local.entries.end()) return found->second;
    Entry entry = make();
    // Bounded memory: a full table starts again (a miss recomputes the same entry).
    if (local.entries.size() >= kCapacity) local.entries.clear();
    local.entries.emplace(key, entry);
    return entry;
  }

  void Clear() { generation_.store(NextGeneration(), std::memory_order_release); }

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
  // 65536 entries per thread: the vertices of a mesh of about 8000 x 8000
  // pixels at 32 pixels per cell, a few hundred bytes each.
  static constexpr size_t kCapacity = 65536;
  struct Local {
    uint64_t generation = 0;  // (0: no table's)
    std::unordered_map<Key, Entry, BitHash, BitEqual> entries;
  };
  static Local& ThreadEntries() {
    thread_local Local local;
    return local;
  }
  // Generations are unique over all tables of the process (from 1).
  static uint64_t NextGeneration() {
    static std::atomic<uint64_t> next{1};
    return next.fetch_add(1, std::memory_order_relaxed);
  }
  std::atomic<uint64_t> generation_{NextGeneration()};
};

}  // namespace rayspace::lightfield
