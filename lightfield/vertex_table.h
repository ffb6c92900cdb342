// Internal to lightfield/ (not installed, not for other modules): what view
// selection answered at the rays of mesh vertices, kept over one render's
// SampleSpans calls, per thread (the triangles of neighbouring tiles share
// their vertices, so each vertex is selected once per render and thread instead
// of once per tile; DepthAtVertex and ViewsAtVertex).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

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
      local.Empty();
      local.generation = generation;
    }
    if (const Entry* found = local.Find(key)) return *found;
    Entry entry = make();
    local.Insert(key, entry);
    return entry;
  }

  void Clear() { generation_.store(NextGeneration(), std::memory_order_release); }

 private:
  static size_t Hash(const Key& key) {
    uint64_t hash = 0xcbf29ce484222325u;
    for (double v : key) {
      uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      hash = (hash ^ bits) * 0x100000001b3u;
      hash ^= hash >> 29;
    }
    return static_cast<size_t>(hash);
  }
  // 65536 entries per thread: the vertices of a mesh of about 8000 x 8000
  // pixels at 32 pixels per cell, a few hundred bytes each.
  static constexpr size_t kCapacity = 65536;
  // Open addressing with linear probing over a power-of-two array of slots,
  // at most half full. A slot is in use if its stamp is the table's: emptying
  // the table is a new stamp (its slots are kept, not freed).
  struct Slot {
    uint64_t stamp = 0;
    Key key;
    Entry entry;
  };
  struct Local {
    uint64_t generation = 0;  // (0: no table's)
    uint64_t stamp = 1;
    size_t size = 0;
    std::vector<Slot> slots;

    void Empty() {
      ++stamp;
      size = 0;
    }
    // The slot of `key`, or the empty slot where it would go.
    Slot& SlotOf(const Key& key) {
      const size_t mask = slots.size() - 1;
      for (size_t i = Hash(key) & mask;; i = (i + 1) & mask) {
        Slot& slot = slots[i];
        if (slot.stamp != stamp || std::memcmp(slot.key.data(), key.data(), sizeof(Key)) == 0) {
          return slot;
        }
      }
    }
    const Entry* Find(const Key& key) {
      if (slots.empty()) return nullptr;
      const Slot& slot = SlotOf(key);
      return slot.stamp == stamp ? &slot.entry : nullptr;
    }
    void Insert(const Key& key, const Entry& entry) {
      // Bounded memory: a full table starts again (a miss recomputes the same entry).
      if (size >= kCapacity) Empty();
      if (2 * (size + 1) > slots.size()) Grow();
      Slot& slot = SlotOf(key);
      slot = {stamp, key, entry};
      ++size;
    }
    void Grow() {
      std::vector<Slot> old(std::max<size_t>(1024, 2 * slots.size()));
      old.swap(slots);
      const uint64_t in_use = stamp;
      size = 0;
      for (Slot& slot : old) {
        if (slot.stamp != in_use) continue;
        SlotOf(slot.key) = slot;
        ++size;
      }
    }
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
