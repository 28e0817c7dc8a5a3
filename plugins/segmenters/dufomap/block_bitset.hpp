// block_bitset.hpp — a sparse set of voxels stored as 64×64×64-voxel blocks of bits (32 KiB each)
// in a hash map keyed by the block coordinates, as DUFOMap keeps its per-scan free and hit sets.
// Voxel (x, y, z) lives in block (x >> 6, y >> 6, z >> 6) (floor division), word [z & 63][y & 63],
// bit x & 63, so one word holds 64 voxels along x. Not thread-safe; use one per thread and Or().
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <unordered_map>

namespace teflow::plugins::dufo {

constexpr int kBlockBits = 6;
constexpr int64_t kBlockSize = int64_t{1} << kBlockBits;  // voxels per block side
constexpr int kWordsPerBlock = 64 * 64;

using Block = std::array<uint64_t, kWordsPerBlock>;

/// Packs block coordinates (each within ±2^20 blocks) into one key.
inline int64_t BlockKey(int64_t bx, int64_t by, int64_t bz) {
  constexpr int64_t kHalf = int64_t{1} << 20;
  return static_cast<int64_t>(static_cast<uint64_t>(bx + kHalf) << 42 |
                              static_cast<uint64_t>(by + kHalf) << 21 |
                              static_cast<uint64_t>(bz + kHalf));
}
inline void BlockCoords(int64_t key, int64_t& bx, int64_t& by, int64_t& bz) {
  constexpr int64_t kHalf = int64_t{1} << 20, kMask = (int64_t{1} << 21) - 1;
  bx = ((key >> 42) & kMask) - kHalf;
  by = ((key >> 21) & kMask) - kHalf;
  bz = (key & kMask) - kHalf;
}
inline int WordIndex(int64_t y, int64_t z) { return static_cast<int>((z & 63) * 64 + (y & 63)); }

class BlockBitset {
 public:
  using Map = std::unordered_map<int64_t, std::unique_ptr<Block>>;

  void Set(int64_t x, int64_t y, int64_t z) {
    Block& b = Get(BlockKey(x >> kBlockBits, y >> kBlockBits, z >> kBlockBits));
    b[static_cast<std::size_t>(WordIndex(y, z))] |= uint64_t{1} << (x & 63);
  }
  bool Test(int64_t x, int64_t y, int64_t z) const {
    const Block* b = Find(BlockKey(x >> kBlockBits, y >> kBlockBits, z >> kBlockBits));
    return b != nullptr && ((*b)[static_cast<std::size_t>(WordIndex(y, z))] >> (x & 63) & 1) != 0;
  }
  /// The block with `key`, created (all zero) if absent.
  Block& Get(int64_t key) {
    if (key == cached_key_ && cached_ != nullptr) return *cached_;
    auto& slot = blocks_[key];
    if (!slot) slot = std::make_unique<Block>(Block{});
    cached_key_ = key;
    cached_ = slot.get();
    return *slot;
  }
  /// The block with `key`, or nullptr. Safe to call from several threads (no cache).
  const Block* Find(int64_t key) const {
    const auto it = blocks_.find(key);
    return it == blocks_.end() ? nullptr : it->second.get();
  }
  /// this |= other.
  void Or(const BlockBitset& other) {
    for (const auto& [key, block] : other.blocks_) {
      Block& mine = Get(key);
      for (int w = 0; w < kWordsPerBlock; ++w)
        mine[static_cast<std::size_t>(w)] |= (*block)[static_cast<std::size_t>(w)];
    }
  }
  const Map& blocks() const { return blocks_; }

 private:
  Map blocks_;
  int64_t cached_key_ = -1;  // the writer's last block (rays stay in one block for many steps)
  Block* cached_ = nullptr;
};

/// Read access with its own last-block cache: one per thread.
class BlockReader {
 public:
  explicit BlockReader(const BlockBitset& set) : set_(set) {}
  bool Test(int64_t x, int64_t y, int64_t z) {
    const int64_t key = BlockKey(x >> kBlockBits, y >> kBlockBits, z >> kBlockBits);
    if (key != key_) {
      key_ = key;
      block_ = set_.Find(key);
    }
    return block_ != nullptr &&
           ((*block_)[static_cast<std::size_t>(WordIndex(y, z))] >> (x & 63) & 1) != 0;
  }

 private:
  const BlockBitset& set_;
  int64_t key_ = -1;
  const Block* block_ = nullptr;
};

}  // namespace teflow::plugins::dufo
