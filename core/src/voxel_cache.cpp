#include "sightline/core/voxel_cache.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "sightline/core/floor.h"

namespace sightline::core {

Status validate(const VoxelCacheOptions& o) {
  if (!(o.voxel_size_m > 0.01 && o.voxel_size_m <= 10.0)) {
    return make_error(ErrorCode::kInvalidArgument,
                      "voxel_size_m must be in (0.01, 10], got " + std::to_string(o.voxel_size_m));
  }
  if (o.max_voxels < 1 || o.max_voxels > 100'000'000) {
    return make_error(ErrorCode::kInvalidArgument,
                      "max_voxels must be in [1, 1e8], got " + std::to_string(o.max_voxels));
  }
  return Ok{};
}

InsertCounts& InsertCounts::operator+=(const InsertCounts& o) {
  inserted += o.inserted;
  rejected_non_finite += o.rejected_non_finite;
  rejected_at_origin += o.rejected_at_origin;
  rejected_out_of_grid += o.rejected_out_of_grid;
  rejected_voxel_limit += o.rejected_voxel_limit;
  return *this;
}

namespace {

constexpr int kBlockBits = 3;  // 8 x 8 x 8 voxels per storage block
constexpr int kBlockSide = 1 << kBlockBits;
constexpr int kBlockVolume = kBlockSide * kBlockSide * kBlockSide;
constexpr std::int64_t kGridHalf = std::int64_t{1} << 20;  // 21 bits per axis

struct Voxel {
  double mean[3];
  double m2[6];  // xx xy xz yy yz zz: sum of squared deviations
  float ray[3];
  std::uint32_t count;
  std::uint16_t local;
  std::uint8_t above;  // some ray pointed down (VoxelStats::seen_from_above)
  // collect_means_near()'s kVertical and kThin bits with kShapeKnown, or 0
  // when a point has come since (in the padding: the struct stays 96 bytes).
  std::uint8_t shape;
};

static_assert(sizeof(Voxel) == 96, "Voxel grew past its padding");

// Marks Voxel::shape as computed (not a voxel_flags bit).
constexpr std::uint8_t kShapeKnown = 0x80;
static_assert((kShapeKnown & (voxel_flags::kSeenFromAbove | voxel_flags::kVertical |
                              voxel_flags::kSparse | voxel_flags::kThin)) == 0);

struct Block {
  std::array<std::int32_t, 3> coord{};
  std::array<std::uint16_t, kBlockVolume> slot{};  // 0 = empty, else index + 1
  std::vector<Voxel> voxels;
};

VoxelKey pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<VoxelKey>(x + kGridHalf) << 42) |
         (static_cast<VoxelKey>(y + kGridHalf) << 21) | static_cast<VoxelKey>(z + kGridHalf);
}

std::array<std::int64_t, 3> unpack(VoxelKey k) {
  constexpr VoxelKey mask = (VoxelKey{1} << 21) - 1;
  return {static_cast<std::int64_t>((k >> 42) & mask) - kGridHalf,
          static_cast<std::int64_t>((k >> 21) & mask) - kGridHalf,
          static_cast<std::int64_t>(k & mask) - kGridHalf};
}

VoxelStats to_stats(const Block& b, const Voxel& v) {
  VoxelStats s;
  const std::int64_t lx = v.local & (kBlockSide - 1);
  const std::int64_t ly = (v.local >> kBlockBits) & (kBlockSide - 1);
  const std::int64_t lz = v.local >> (2 * kBlockBits);
  s.key =
      pack(std::int64_t{b.coord[0]} * kBlockSide + lx, std::int64_t{b.coord[1]} * kBlockSide + ly,
           std::int64_t{b.coord[2]} * kBlockSide + lz);
  s.count = v.count;
  s.mean = Vec3(v.mean[0], v.mean[1], v.mean[2]);
  const double inv = 1.0 / static_cast<double>(v.count);
  s.covariance << v.m2[0], v.m2[1], v.m2[2], v.m2[1], v.m2[3], v.m2[4], v.m2[2], v.m2[4], v.m2[5];
  s.covariance *= inv;
  s.last_ray = Vec3(v.ray[0], v.ray[1], v.ray[2]);
  s.seen_from_above = v.above != 0;
  return s;
}

}  // namespace

namespace {

// Eigenvalues (least, greatest) of the horizontal 2 x 2 block of a
// covariance, and the unit direction of the greatest.
struct Horizontal {
  double least = 0.0, greatest = 0.0;
  double ux = 1.0, uy = 0.0;
};

Horizontal horizontal_spread(const Mat3& c) {
  const double a = c(0, 0), b = c(0, 1), d = c(1, 1);
  const double mid = 0.5 * (a + d);
  const double half = std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  Horizontal h;
  h.least = mid - half;
  h.greatest = mid + half;
  // (b, greatest - a) or (greatest - d, b) is its eigenvector; the longer is
  // the better conditioned.
  double ux = b, uy = h.greatest - a;
  if (std::hypot(h.greatest - d, b) > std::hypot(ux, uy)) {
    ux = h.greatest - d;
    uy = b;
  }
  const double n = std::hypot(ux, uy);
  if (n > 0.0) {
    h.ux = ux / n;
    h.uy = uy / n;
  }
  return h;
}

}  // namespace

namespace {

// is_vertical_surface() and is_thin() from the horizontal spread, computed
// once per voxel for both.
bool vertical_given(const Horizontal& h, const Mat3& covariance, double voxel_m) {
  double vz = covariance(2, 2);
  if (h.greatest > 0.0) {
    const double cuz = h.ux * covariance(0, 2) + h.uy * covariance(1, 2);
    vz -= cuz * cuz / h.greatest;
  }
  const double min_spread = 0.1 * voxel_m;
  if (!(vz >= min_spread * min_spread)) return false;
  return h.least <= 0.2 * vz;
}

bool thin_given(const Horizontal& h, double voxel_m) {
  const double w = 0.1 * voxel_m;
  return h.least < w * w;
}

}  // namespace

bool is_vertical_surface(std::uint32_t count, const Mat3& covariance, double voxel_m) {
  if (count < kMinShapePoints || !covariance.allFinite()) return false;
  return vertical_given(horizontal_spread(covariance), covariance, voxel_m);
}

bool is_thin(std::uint32_t count, const Mat3& covariance, double voxel_m) {
  if (count < kMinShapePoints || !covariance.allFinite()) return false;
  return thin_given(horizontal_spread(covariance), voxel_m);
}

struct VoxelCache::Impl {
  VoxelCacheOptions options;
  double inv_size = 0.0;
  std::vector<std::unique_ptr<Block>> blocks;
  std::unordered_map<VoxelKey, std::uint32_t> block_index;
  std::size_t voxel_count = 0;
  // One-entry lookup cache: consecutive scan points usually share a block.
  VoxelKey last_block_key = kNoVoxel;
  Block* last_block = nullptr;

  double block_size() const { return options.voxel_size_m * kBlockSide; }

  Block* find_block(VoxelKey bkey) const {
    auto it = block_index.find(bkey);
    return it == block_index.end() ? nullptr : blocks[it->second].get();
  }

  // Squared distance from `c` to the axis-aligned box of block `b`.
  double block_distance_sq(const Block& b, const Vec3& c) const {
    const double s = block_size();
    double d2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double lo = b.coord[i] * s;
      const double hi = lo + s;
      const double d = c[i] < lo ? lo - c[i] : (c[i] > hi ? c[i] - hi : 0.0);
      d2 += d * d;
    }
    return d2;
  }

  double block_far_distance_sq(const Block& b, const Vec3& c) const {
    const double s = block_size();
    double d2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double lo = b.coord[i] * s;
      const double d = std::max(std::abs(c[i] - lo), std::abs(c[i] - lo - s));
      d2 += d * d;
    }
    return d2;
  }

  void insert_one(const Vec3& p, const Vec3& a, InsertCounts& counts) {
    if (!p.allFinite() || !a.allFinite()) {
      ++counts.rejected_non_finite;
      return;
    }
    const Vec3 ray = p - a;
    if (ray.squaredNorm() <= 1e-18) {
      ++counts.rejected_at_origin;
      return;
    }
    const double sx = p.x() * inv_size;
    const double sy = p.y() * inv_size;
    const double sz = p.z() * inv_size;
    const double lim = static_cast<double>(kGridHalf - kBlockSide);
    if (std::abs(sx) >= lim || std::abs(sy) >= lim || std::abs(sz) >= lim) {
      ++counts.rejected_out_of_grid;
      return;
    }
    const std::int64_t ix = floor_to_int(sx);
    const std::int64_t iy = floor_to_int(sy);
    const std::int64_t iz = floor_to_int(sz);
    const std::int64_t bx = ix >> kBlockBits;  // arithmetic shift: floor division
    const std::int64_t by = iy >> kBlockBits;
    const std::int64_t bz = iz >> kBlockBits;
    const VoxelKey bkey = pack(bx, by, bz);
    Block* block = last_block;
    if (bkey != last_block_key) {
      block = find_block(bkey);
      if (block == nullptr) {
        if (voxel_count >= options.max_voxels) {
          ++counts.rejected_voxel_limit;
          return;
        }
        auto fresh = std::make_unique<Block>();
        fresh->coord = {static_cast<std::int32_t>(bx), static_cast<std::int32_t>(by),
                        static_cast<std::int32_t>(bz)};
        block = fresh.get();
        block_index.emplace(bkey, static_cast<std::uint32_t>(blocks.size()));
        blocks.push_back(std::move(fresh));
      }
      last_block_key = bkey;
      last_block = block;
    }
    const auto local = static_cast<std::uint16_t>((ix & (kBlockSide - 1)) |
                                                  ((iy & (kBlockSide - 1)) << kBlockBits) |
                                                  ((iz & (kBlockSide - 1)) << (2 * kBlockBits)));
    std::uint16_t& slot = block->slot[local];
    if (slot == 0) {
      if (voxel_count >= options.max_voxels) {
        ++counts.rejected_voxel_limit;
        return;
      }
      Voxel v{};
      v.mean[0] = p.x();
      v.mean[1] = p.y();
      v.mean[2] = p.z();
      v.ray[0] = static_cast<float>(ray.x());
      v.ray[1] = static_cast<float>(ray.y());
      v.ray[2] = static_cast<float>(ray.z());
      v.count = 1;
      v.local = local;
      v.above = ray.z() < 0.0 ? 1 : 0;
      block->voxels.push_back(v);
      slot = static_cast<std::uint16_t>(block->voxels.size());
      ++voxel_count;
      ++counts.inserted;
      return;
    }
    Voxel& v = block->voxels[slot - 1];
    // Welford's recursive update of mean and scatter (paper III-A.1).
    const double n = static_cast<double>(v.count);
    const double dx = p.x() - v.mean[0];
    const double dy = p.y() - v.mean[1];
    const double dz = p.z() - v.mean[2];
    const double inv_n1 = 1.0 / (n + 1.0);
    v.mean[0] += dx * inv_n1;
    v.mean[1] += dy * inv_n1;
    v.mean[2] += dz * inv_n1;
    const double w = n * inv_n1;
    v.m2[0] += w * dx * dx;
    v.m2[1] += w * dx * dy;
    v.m2[2] += w * dx * dz;
    v.m2[3] += w * dy * dy;
    v.m2[4] += w * dy * dz;
    v.m2[5] += w * dz * dz;
    v.ray[0] = static_cast<float>(ray.x());
    v.ray[1] = static_cast<float>(ray.y());
    v.ray[2] = static_cast<float>(ray.z());
    if (ray.z() < 0.0) v.above = 1;
    v.shape = 0;
    if (v.count < UINT32_MAX) ++v.count;
    ++counts.inserted;
  }
};

VoxelCache::VoxelCache(const VoxelCacheOptions& options) : impl_(std::make_unique<Impl>()) {
  if (auto st = validate(options); !st) throw std::invalid_argument(st.error().message);
  impl_->options = options;
  impl_->inv_size = 1.0 / options.voxel_size_m;
}

VoxelCache::~VoxelCache() = default;
VoxelCache::VoxelCache(VoxelCache&&) noexcept = default;
VoxelCache& VoxelCache::operator=(VoxelCache&&) noexcept = default;

const VoxelCacheOptions& VoxelCache::options() const { return impl_->options; }

InsertCounts VoxelCache::insert(std::span<const Vec3f> points, const Vec3f& origin) {
  InsertCounts counts;
  const Vec3 a = origin.cast<double>();
  for (const Vec3f& p : points) impl_->insert_one(p.cast<double>(), a, counts);
  return counts;
}

InsertCounts VoxelCache::insert(std::span<const Vec3f> points, std::span<const Vec3f> origins) {
  if (points.size() != origins.size()) {
    throw std::invalid_argument("VoxelCache::insert: points and origins differ in size");
  }
  InsertCounts counts;
  for (std::size_t i = 0; i < points.size(); ++i) {
    impl_->insert_one(points[i].cast<double>(), origins[i].cast<double>(), counts);
  }
  return counts;
}

InsertCounts VoxelCache::insert(const Vec3& point, const Vec3& origin) {
  InsertCounts counts;
  impl_->insert_one(point, origin, counts);
  return counts;
}

namespace {

// Calls `emit(block, voxel)` for every voxel whose mean lies within `radius_m`
// of `center`: scanning every block or probing the blocks of the query's
// bounding box, whichever touches fewer.
template <typename Impl, typename Emit>
void for_each_in_range(const Impl& impl, const Vec3& center, double radius_m, Emit&& emit,
                       double horizontal_m = std::numeric_limits<double>::infinity()) {
  if (!center.allFinite() || !(radius_m >= 0.0) || !(horizontal_m >= 0.0)) return;
  const double r2 = radius_m * radius_m;
  const double h = std::min(radius_m, horizontal_m);
  const double h2 = h * h;
  const bool cylinder = h < radius_m;
  const double bs = impl.block_size();
  auto visit = [&](const Block& b) {
    if (impl.block_distance_sq(b, center) > r2) return;
    const bool all_inside = !cylinder && impl.block_far_distance_sq(b, center) <= r2;
    for (const Voxel& v : b.voxels) {
      if (!all_inside) {
        const double dx = v.mean[0] - center.x();
        const double dy = v.mean[1] - center.y();
        const double dz = v.mean[2] - center.z();
        if (dx * dx + dy * dy + dz * dz > r2 || dx * dx + dy * dy > h2) continue;
      }
      emit(b, v);
    }
  };
  const auto lo = [&](int i) {
    return static_cast<std::int64_t>(std::floor((center[i] - (i < 2 ? h : radius_m)) / bs));
  };
  const auto hi = [&](int i) {
    return static_cast<std::int64_t>(std::floor((center[i] + (i < 2 ? h : radius_m)) / bs));
  };
  const double span_blocks = static_cast<double>(hi(0) - lo(0) + 1) *
                             static_cast<double>(hi(1) - lo(1) + 1) *
                             static_cast<double>(hi(2) - lo(2) + 1);
  if (span_blocks >= static_cast<double>(impl.blocks.size())) {
    for (const auto& b : impl.blocks) visit(*b);
    return;
  }
  for (std::int64_t x = lo(0); x <= hi(0); ++x) {
    for (std::int64_t y = lo(1); y <= hi(1); ++y) {
      for (std::int64_t z = lo(2); z <= hi(2); ++z) {
        if (const Block* b = impl.find_block(pack(x, y, z))) visit(*b);
      }
    }
  }
}

}  // namespace

void VoxelCache::collect_in_range(const Vec3& center, double radius_m,
                                  std::vector<VoxelStats>& out) const {
  for_each_in_range(*impl_, center, radius_m,
                    [&](const Block& b, const Voxel& v) { out.push_back(to_stats(b, v)); });
}

void VoxelCache::collect_means_in_range(const Vec3& center, double radius_m,
                                        std::vector<Vec3>& out) const {
  for_each_in_range(*impl_, center, radius_m, [&](const Block&, const Voxel& v) {
    out.emplace_back(v.mean[0], v.mean[1], v.mean[2]);
  });
}

void VoxelCache::collect_means_in_range(const Vec3& center, double radius_m, std::vector<Vec3>& out,
                                        std::vector<std::uint8_t>& flags) const {
  collect_means_near(center, radius_m, std::numeric_limits<double>::infinity(), out, flags);
}

void VoxelCache::collect_means_near(const Vec3& center, double radius_m, double horizontal_m,
                                    std::vector<Vec3>& out,
                                    std::vector<std::uint8_t>& flags) const {
  const double voxel_m = impl_->options.voxel_size_m;
  for_each_in_range(
      *impl_, center, radius_m,
      [&](const Block&, const Voxel& v) {
        out.emplace_back(v.mean[0], v.mean[1], v.mean[2]);
        std::uint8_t f = v.above != 0 ? voxel_flags::kSeenFromAbove : 0;
        if (v.count < kMinShapePoints) {
          f |= voxel_flags::kSparse;
        } else {
          // The shape bits are kept until the next point (most voxels in
          // range get none between two updates; computing them for every
          // voxel was most of this query's time late on the building).
          // atomic_ref: a const query may run beside another on this cache;
          // both would store the same bits. (The voxel itself is not const.)
          std::atomic_ref<std::uint8_t> cached(const_cast<std::uint8_t&>(v.shape));
          std::uint8_t shape = cached.load(std::memory_order_relaxed);
          if (shape == 0) {
            shape = kShapeKnown;
            const double inv = 1.0 / static_cast<double>(v.count);
            Mat3 c;
            c << v.m2[0], v.m2[1], v.m2[2], v.m2[1], v.m2[3], v.m2[4], v.m2[2], v.m2[4], v.m2[5];
            c *= inv;
            if (c.allFinite()) {
              const Horizontal h = horizontal_spread(c);
              if (vertical_given(h, c, voxel_m)) shape |= voxel_flags::kVertical;
              if (thin_given(h, voxel_m)) shape |= voxel_flags::kThin;
            }
            cached.store(shape, std::memory_order_relaxed);
          }
          f |= static_cast<std::uint8_t>(shape & ~kShapeKnown);
        }
        flags.push_back(f);
      },
      horizontal_m);
}

VoxelKey VoxelCache::key_of(const Vec3& point) const {
  if (!point.allFinite()) return kNoVoxel;
  const Vec3 f = (point * impl_->inv_size).array().floor();
  const double lim = static_cast<double>(kGridHalf - kBlockSide);
  if (f.cwiseAbs().maxCoeff() >= lim) return kNoVoxel;
  return pack(static_cast<std::int64_t>(f.x()), static_cast<std::int64_t>(f.y()),
              static_cast<std::int64_t>(f.z()));
}

VoxelStats VoxelCache::find(VoxelKey key) const {
  if (key == kNoVoxel) return {};
  const auto c = unpack(key);
  const Block* b =
      impl_->find_block(pack(c[0] >> kBlockBits, c[1] >> kBlockBits, c[2] >> kBlockBits));
  if (b == nullptr) return {};
  const auto local = static_cast<std::uint16_t>((c[0] & (kBlockSide - 1)) |
                                                ((c[1] & (kBlockSide - 1)) << kBlockBits) |
                                                ((c[2] & (kBlockSide - 1)) << (2 * kBlockBits)));
  const std::uint16_t slot = b->slot[local];
  if (slot == 0) return {};
  return to_stats(*b, b->voxels[slot - 1]);
}

std::size_t VoxelCache::evict_outside(const Vec3& center, double radius_m) {
  if (!center.allFinite() || !(radius_m >= 0.0)) return 0;
  const double r2 = radius_m * radius_m;
  std::size_t removed = 0;
  auto& blocks = impl_->blocks;
  std::size_t i = 0;
  while (i < blocks.size()) {
    if (impl_->block_distance_sq(*blocks[i], center) <= r2) {
      ++i;
      continue;
    }
    const auto& c = blocks[i]->coord;
    removed += blocks[i]->voxels.size();
    impl_->block_index.erase(pack(c[0], c[1], c[2]));
    if (i + 1 != blocks.size()) {
      blocks[i] = std::move(blocks.back());
      const auto& m = blocks[i]->coord;
      impl_->block_index[pack(m[0], m[1], m[2])] = static_cast<std::uint32_t>(i);
    }
    blocks.pop_back();
  }
  impl_->voxel_count -= removed;
  impl_->last_block_key = kNoVoxel;
  impl_->last_block = nullptr;
  return removed;
}

std::size_t VoxelCache::voxel_count() const { return impl_->voxel_count; }

void VoxelCache::clear() {
  impl_->blocks.clear();
  impl_->block_index.clear();
  impl_->voxel_count = 0;
  impl_->last_block_key = kNoVoxel;
  impl_->last_block = nullptr;
}

}  // namespace sightline::core
