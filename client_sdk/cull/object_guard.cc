#include "pointcull/object_guard.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include "vector_clones.h"

namespace pointcull {
namespace {

// 21 bits per axis: +-1 million cells, +-30 km at 3 cm.
std::uint64_t CellKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kBias = 1 << 20;
  constexpr std::uint64_t kMask = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x + kBias) & kMask) << 42) |
         ((static_cast<std::uint64_t>(y + kBias) & kMask) << 21) | (static_cast<std::uint64_t>(z + kBias) & kMask);
}

// Cell key -> a small number: open addressing with linear probing, sized for every voxel in its
// own cell and reused across frames. (std::unordered_map allocated a node per insert attempt:
// 3.7 ms on office1's 33,354 voxels; hashing by the product's top bits matters as much, since
// the low bits of the product never see the key's x.)
class CellTable {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // CellKey never makes it
  static constexpr std::uint32_t kMissing = ~0u;

  // Room for `entries` at most half full.
  void Reset(std::size_t entries) {
    std::size_t capacity = 64;
    while (capacity < 2 * entries) capacity *= 2;
    shift_ = 64 - std::countr_zero(capacity);
    mask_ = capacity - 1;
    slots_.assign(capacity, Entry{kEmpty, 0});
  }
  // The value already stored for `key`, or kMissing after storing `value` for it.
  std::uint32_t FindOrInsert(std::uint64_t key, std::uint32_t value) {
    for (std::size_t i = Slot(key);; i = (i + 1) & mask_) {
      Entry& e = slots_[i];
      if (e.key == key) return e.value;
      if (e.key == kEmpty) {
        e = Entry{key, value};
        return kMissing;
      }
    }
  }
  std::uint32_t Find(std::uint64_t key) const {
    for (std::size_t i = Slot(key);; i = (i + 1) & mask_) {
      const Entry& e = slots_[i];
      if (e.key == key) return e.value;
      if (e.key == kEmpty) return kMissing;
    }
  }

 private:
  struct Entry {
    std::uint64_t key;
    std::uint32_t value;
  };
  // Fibonacci hashing: the product's top bits depend on every bit of the key.
  std::size_t Slot(std::uint64_t key) const { return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_); }
  std::size_t mask_ = 0;
  int shift_ = 58;
  std::vector<Entry> slots_;
};

// A coordinate's cell, clamped to +-2^60 cells: a finite but huge coordinate (1e30) would make the
// conversion to int64 undefined. (CellKey keeps 21 bits of it: such points share far cells.) The
// clamp by min and max, not std::clamp's branches.
[[gnu::always_inline]] inline std::int64_t CellOf(float v, double inverse) {
  constexpr double kFar = 1152921504606846976.0;  // 2^60
  return static_cast<std::int64_t>(std::min(std::max(std::floor(v * inverse), -kFar), kFar));
}

// Each finite voxel's cell and index, and the box of the cells: a loop of its own so that it is
// built for AVX2 too (floor is one instruction there, a dozen on baseline x86-64). Returns false
// when no voxel is finite. (In an anonymous namespace: GCC exports a clone's resolver otherwise.)
POINTCULL_VECTOR_CLONES bool FiniteVoxelCells(const PointCloud& voxels, double inverse,
                                              std::vector<std::array<std::int64_t, 3>>& cells,
                                              std::vector<std::uint32_t>& index, std::array<std::int64_t, 3>& lo,
                                              std::array<std::int64_t, 3>& hi) {
  cells.resize(voxels.points.size());
  index.resize(voxels.points.size());
  std::size_t finite = 0;
  constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::max();
  lo = {kNone, kNone, kNone};
  hi = {-kNone, -kNone, -kNone};
  for (std::size_t i = 0; i < voxels.points.size(); ++i) {
    const PointXYZRGB& p = voxels.points[i];
    const bool keep = p.IsFinite();  // a filtered frame's voxels are; the public API takes any cloud
    // (A point that is not is placed at 0 and then not kept: NaN has no cell to convert.)
    const std::array<std::int64_t, 3> c = {CellOf(keep ? p.x : 0.0F, inverse), CellOf(keep ? p.y : 0.0F, inverse),
                                           CellOf(keep ? p.z : 0.0F, inverse)};
    cells[finite] = c;
    index[finite] = static_cast<std::uint32_t>(i);
    finite += keep ? 1U : 0U;
    for (int d = 0; d < 3; ++d) {
      lo[d] = keep ? std::min(lo[d], c[d]) : lo[d];
      hi[d] = keep ? std::max(hi[d], c[d]) : hi[d];
    }
  }
  cells.resize(finite);
  index.resize(finite);
  return finite > 0;
}

}  // namespace

// The box of cells a frame's voxels occupy, with a cell of margin where a neighbour may be looked
// for (x + 1, y and z either side), as a dense table's layout. A table of the box, cleared each
// frame, answers "which cell is here" with one read instead of a hash probe. It is used while
// clearing it costs less than the probes it saves: up to kCellsPerVoxel cells a voxel (office1's
// voxels thinned to 4 k, 151 cells each: 0.41-0.50 ms through the hash, 0.17 through the table; at
// 300 cells a voxel 0.16-0.18 against 0.09; even at about 600), never fewer than kMinCells (a
// workspace's box: a few tens of thousands of cells) nor more than kMaxCells (16 MB, kept between
// frames; a Kinect's frustum to the default 3.5 m is about 1 M cells). Boxes beyond (a few voxels
// metres apart) use the hash.
struct CellBox {
  static constexpr std::int64_t kMinCells = 1 << 18;
  static constexpr std::int64_t kCellsPerVoxel = 256;
  static constexpr std::int64_t kMaxCells = 1 << 22;
  std::array<std::int64_t, 3> lo{};
  std::int64_t nx = 0, ny = 0, nz = 0;
  bool fits = false;

  CellBox(const std::array<std::int64_t, 3>& low, const std::array<std::int64_t, 3>& high, std::size_t voxels)
      : lo(low) {
    const std::int64_t limit = static_cast<std::int64_t>(
        std::clamp<std::uint64_t>(std::uint64_t{kCellsPerVoxel} * voxels, kMinCells, kMaxCells));
    // Spans in unsigned arithmetic: cells at opposite ends of the int64 range would overflow a
    // signed difference (and wrap it to a "small" negative box).
    std::array<std::uint64_t, 3> span{};
    for (int d = 0; d < 3; ++d) span[d] = static_cast<std::uint64_t>(high[d]) - static_cast<std::uint64_t>(low[d]);
    const auto max_span = static_cast<std::uint64_t>(limit);
    if (span[0] >= max_span || span[1] >= max_span || span[2] >= max_span) return;
    nx = static_cast<std::int64_t>(span[0]) + 2, ny = static_cast<std::int64_t>(span[1]) + 3;
    nz = static_cast<std::int64_t>(span[2]) + 3;
    fits = nx * ny <= limit && nx * ny * nz <= limit;
  }
  std::size_t cells() const { return static_cast<std::size_t>(nx * ny * nz); }
  std::size_t At(const std::array<std::int64_t, 3>& c) const {
    return static_cast<std::size_t>(((c[0] - lo[0]) * ny + (c[1] - lo[1] + 1)) * nz + (c[2] - lo[2] + 1));
  }
  std::ptrdiff_t Step(std::int64_t dx, std::int64_t dy, std::int64_t dz) const {
    return static_cast<std::ptrdiff_t>((dx * ny + dy) * nz + dz);
  }
};

// Hidden: the public class is exported, and its members with it, but not its buffers.
struct __attribute__((visibility("hidden"))) ObjectCounter::Buffers {
  CellTable cell_of_key;                          // occupied cell -> its index below
  std::vector<std::array<std::int64_t, 3>> cells;  // per occupied cell: its coordinates
  std::vector<std::uint64_t> points;               // per occupied cell: sensor points in it
  std::vector<std::uint32_t> parent;               // union-find over cells
  std::vector<std::array<std::int64_t, 3>> voxel_cells;  // per finite voxel: its cell
  std::vector<std::uint32_t> voxel_index;                // per finite voxel: its index
  std::vector<std::uint32_t> dense;  // cell indices over the cells' box, when it is small (CellBox)

  std::uint32_t Find(std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];  // path halving
      x = parent[x];
    }
    return x;
  }
};

ObjectCounter::ObjectCounter(const ObjectGuardOptions& options)
    : options_(options), buffers_(std::make_unique<Buffers>()) {}
ObjectCounter::~ObjectCounter() = default;
ObjectCounter::ObjectCounter(ObjectCounter&&) noexcept = default;
ObjectCounter& ObjectCounter::operator=(ObjectCounter&&) noexcept = default;

std::uint32_t ObjectCounter::Count(const PointCloud& voxels, const std::vector<std::uint32_t>& voxel_points) {
  Buffers& b = *buffers_;
  const std::size_t n = voxels.points.size();
  b.cells.clear();
  b.points.clear();
  const bool weighted = voxel_points.size() == n;
  const double inverse = 1.0 / options_.link_m;
  // A link the Culler refuses (0, denormal, NaN) has no cells to count in; counting in them would
  // convert NaN to an integer.
  if (!std::isfinite(inverse)) return 0;
  // Each voxel's cell, and the box they span.
  std::array<std::int64_t, 3> lo{}, hi{};
  if (!FiniteVoxelCells(voxels, inverse, b.voxel_cells, b.voxel_index, lo, hi)) lo = hi = {0, 0, 0};
  const CellBox box(lo, hi, b.voxel_cells.size());
  // Voxels -> occupied cells (numbered as first met), with the sensor points each cell holds.
  if (box.fits) {
    b.dense.assign(box.cells(), CellTable::kMissing);
  } else {
    b.cell_of_key.Reset(n);  // at most one cell per voxel
  }
  for (std::size_t v = 0; v < b.voxel_cells.size(); ++v) {
    const std::array<std::int64_t, 3>& c = b.voxel_cells[v];
    const auto next = static_cast<std::uint32_t>(b.cells.size());
    std::uint32_t cell = 0;
    if (box.fits) {
      std::uint32_t& slot = b.dense[box.At(c)];
      if (slot == CellTable::kMissing) slot = next;
      cell = slot;
    } else {
      cell = b.cell_of_key.FindOrInsert(CellKey(c[0], c[1], c[2]), next);
      if (cell == CellTable::kMissing) cell = next;
    }
    if (cell == next) {
      b.cells.push_back(c);
      b.points.push_back(0);
    }
    b.points[cell] += weighted ? voxel_points[b.voxel_index[v]] : 1;
  }
  // Each occupied cell joins its occupied neighbours; half of the 26 suffice, as every pair of
  // neighbours is then seen from one side.
  const auto cells = static_cast<std::uint32_t>(b.cells.size());
  b.parent.resize(cells);
  std::iota(b.parent.begin(), b.parent.end(), 0u);
  constexpr int kHalf = 13;
  std::array<std::array<int, 3>, kHalf> half{};
  for (int dx = 0, k = 0; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (dx == 0 && (dy < 0 || (dy == 0 && dz <= 0))) continue;
        half[k++] = {dx, dy, dz};
      }
    }
  }
  std::array<std::ptrdiff_t, kHalf> step{};
  for (int k = 0; k < kHalf; ++k) step[k] = box.Step(half[k][0], half[k][1], half[k][2]);
  for (std::uint32_t cell = 0; cell < cells; ++cell) {
    const auto& c = b.cells[cell];
    // The neighbours read first, which are occupied as bits, and only those joined: whether a
    // neighbour is occupied is a coin toss, and a branch on each of the 13 was most of this loop.
    std::array<std::uint32_t, kHalf> other{};
    unsigned occupied = 0;
    if (box.fits) {
      const std::uint32_t* here = b.dense.data() + box.At(c);
      for (int k = 0; k < kHalf; ++k) other[k] = here[step[k]];
    } else {
      for (int k = 0; k < kHalf; ++k) {
        other[k] = b.cell_of_key.Find(CellKey(c[0] + half[k][0], c[1] + half[k][1], c[2] + half[k][2]));
      }
    }
    for (int k = 0; k < kHalf; ++k) occupied |= static_cast<unsigned>(other[k] != CellTable::kMissing) << k;
    if (occupied == 0) continue;
    // The cell's root found once and kept, not again for each neighbour (a room's guard a fifth to
    // a third faster); the larger root joins the smaller (a few per cent more).
    std::uint32_t root = b.Find(cell);
    for (; occupied != 0; occupied &= occupied - 1) {
      const std::uint32_t r = b.Find(other[std::countr_zero(occupied)]);
      b.parent[std::max(root, r)] = std::min(root, r);
      root = std::min(root, r);
    }
  }
  // Points per object, summed at each set's root.
  for (std::uint32_t cell = 0; cell < cells; ++cell) {
    const std::uint32_t root = b.Find(cell);
    if (root != cell) b.points[root] += b.points[cell];
  }
  std::uint32_t objects = 0;
  for (std::uint32_t cell = 0; cell < cells; ++cell) {
    if (b.parent[cell] == cell && b.points[cell] >= options_.min_points) ++objects;
  }
  return objects;
}

}  // namespace pointcull
