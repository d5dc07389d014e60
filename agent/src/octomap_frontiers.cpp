#include "sightline/agent/octomap_frontiers.h"

#include <octomap/octomap.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace sightline::agent {

core::Status validate(const OctomapFrontierOptions& o) {
  auto bad = [](const std::string& m) {
    return core::make_error(core::ErrorCode::kInvalidArgument, m);
  };
  if (!(o.resolution_m >= 0.05 && o.resolution_m <= 2.0))
    return bad("resolution_m must be in [0.05, 2]");
  if (!(o.max_range_m > 0.0 && o.max_range_m <= 200.0))
    return bad("max_range_m must be in (0, 200]");
  if (!(o.refresh_margin_m >= 0.0 && o.refresh_margin_m <= 50.0))
    return bad("refresh_margin_m must be in [0, 50]");
  if (!(o.max_diameter_m > 0.0 && o.max_diameter_m <= 100.0))
    return bad("max_diameter_m must be in (0, 100]");
  if (!(o.min_area_m2 >= 0.0 && o.min_area_m2 <= 1e6))
    return bad("min_area_m2 must be in [0, 1e6]");
  if (o.region && !(o.region->first.allFinite() && o.region->second.allFinite() &&
                    (o.region->second.array() > o.region->first.array()).all()))
    return bad("region needs finite corners with min < max on every axis");
  if (o.id_base > (std::uint64_t{1} << 62)) return bad("id_base must lie in [0, 2^62]");
  return core::Ok{};
}

namespace {

using Key = std::uint64_t;

Key pack(const octomap::OcTreeKey& k) {
  return static_cast<Key>(k[0]) | (static_cast<Key>(k[1]) << 16) | (static_cast<Key>(k[2]) << 32);
}

octomap::OcTreeKey unpack(Key k) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(k & 0xffff),
                            static_cast<octomap::key_type>((k >> 16) & 0xffff),
                            static_cast<octomap::key_type>((k >> 32) & 0xffff));
}

struct Group {
  std::vector<Key> keys;  // sorted
  std::uint32_t version = 0;
  core::Gaussian3 gaussian;
  double area_m2 = 0.0;
  double updated_s = 0.0;
};

}  // namespace

struct OctomapFrontierMap::Impl {
  explicit Impl(const OctomapFrontierOptions& o)
      : options(o), tree(o.resolution_m), next_uid(o.id_base + 1) {}

  OctomapFrontierOptions options;
  octomap::OcTree tree;
  std::unordered_set<Key> frontier_keys;
  std::unordered_map<Key, std::uint64_t> owner;  // voxel -> group uid
  std::map<std::uint64_t, Group> groups;
  std::uint64_t next_uid;

  core::Vec3 centre(Key k) const {
    const octomap::point3d c = tree.keyToCoord(unpack(k));
    return {c.x(), c.y(), c.z()};
  }

  bool outside_region(const octomap::point3d& c) const {
    if (!options.region) return false;
    const core::Vec3 p(c.x(), c.y(), c.z());
    return (p.array() < options.region->first.array()).any() ||
           (p.array() > options.region->second.array()).any();
  }

  // Free leaves within `radius` of `a` with an unknown 6-neighbour, at the
  // finest resolution (a pruned free leaf contributes the voxels on its faces).
  void extract_keys(const core::Vec3& a, double radius, std::vector<Key>& out) const {
    const auto fa = a.cast<float>();
    const auto r = static_cast<float>(radius);
    const octomap::point3d lo(fa.x() - r, fa.y() - r, fa.z() - r);
    const octomap::point3d hi(fa.x() + r, fa.y() + r, fa.z() + r);
    const unsigned max_depth = tree.getTreeDepth();
    const double r2 = radius * radius;
    for (auto it = tree.begin_leafs_bbx(lo, hi), end = tree.end_leafs_bbx(); it != end; ++it) {
      if (tree.isNodeOccupied(*it)) continue;
      const int side = 1 << (max_depth - it.getDepth());
      const octomap::OcTreeKey base = it.getIndexKey();
      for (int x = 0; x < side; ++x) {
        for (int y = 0; y < side; ++y) {
          for (int z = 0; z < side; ++z) {
            const bool on_face =
                x == 0 || y == 0 || z == 0 || x == side - 1 || y == side - 1 || z == side - 1;
            if (!on_face) continue;
            const octomap::OcTreeKey k(static_cast<octomap::key_type>(base[0] + x),
                                       static_cast<octomap::key_type>(base[1] + y),
                                       static_cast<octomap::key_type>(base[2] + z));
            const octomap::point3d c = tree.keyToCoord(k);
            const double dx = c.x() - a.x(), dy = c.y() - a.y(), dz = c.z() - a.z();
            if (dx * dx + dy * dy + dz * dz > r2) continue;
            if (outside_region(c)) continue;
            bool frontier = false;
            for (int axis = 0; axis < 3 && !frontier; ++axis) {
              for (int sgn = -1; sgn <= 1 && !frontier; sgn += 2) {
                octomap::OcTreeKey n = k;
                n[axis] = static_cast<octomap::key_type>(n[axis] + sgn);
                if (tree.search(n) == nullptr) frontier = true;
              }
            }
            if (frontier) out.push_back(pack(k));
          }
        }
      }
    }
  }

  bool within(Key k, const core::Vec3& a, double r2) const {
    return (centre(k) - a).squaredNorm() <= r2;
  }

  void summarise(Group& g) const {
    std::vector<core::Vec3> pts;
    pts.reserve(g.keys.size());
    for (const Key k : g.keys) pts.push_back(centre(k));
    g.gaussian = core::fit_gaussian(pts);
    // A voxel is a cube, not a point: keep the covariance positive definite.
    const double res = options.resolution_m;
    g.gaussian.covariance += core::Mat3::Identity() * (res * res / 12.0);
    g.area_m2 = static_cast<double>(g.keys.size()) * res * res;
  }

  OctomapFrontier to_frontier(std::uint64_t uid, const Group& g) const {
    OctomapFrontier f;
    f.uid = uid;
    f.version = g.version;
    f.gaussian = g.gaussian;
    f.area_m2 = g.area_m2;
    f.updated_s = g.updated_s;
    f.voxels.reserve(g.keys.size());
    for (const Key k : g.keys) f.voxels.push_back(centre(k));
    return f;
  }

  OctomapUpdateReport update(const core::Vec3& a, double time_s) {
    OctomapUpdateReport report;
    const double radius = options.max_range_m + options.refresh_margin_m;
    const double r2 = radius * radius;

    // 1. Refresh the frontier voxels in range.
    for (auto it = frontier_keys.begin(); it != frontier_keys.end();) {
      it = within(*it, a, r2) ? frontier_keys.erase(it) : std::next(it);
    }
    std::vector<Key> fresh;
    extract_keys(a, radius, fresh);
    report.voxels_in_range = fresh.size();
    frontier_keys.insert(fresh.begin(), fresh.end());

    // 2. Dissolve the groups that touch the refreshed region (one voxel more:
    // a new voxel next to a group's edge may belong to it).
    const double touch = radius + 2.0 * options.resolution_m;
    const double t2 = touch * touch;
    std::map<std::uint64_t, Group> dissolved;
    for (auto it = groups.begin(); it != groups.end();) {
      const bool touches = std::any_of(it->second.keys.begin(), it->second.keys.end(),
                                       [&](Key k) { return within(k, a, t2); });
      if (touches) {
        for (const Key k : it->second.keys) owner.erase(k);
        dissolved.emplace(it->first, std::move(it->second));
        it = groups.erase(it);
      } else {
        ++it;
      }
    }

    // 3. Regrow every frontier voxel no kept group owns (Algorithm 1's region
    // growing over voxels, 26-neighbourhood, diameter limit from the seed).
    std::vector<Key> free_keys;
    for (const Key k : frontier_keys) {
      if (!owner.contains(k)) free_keys.push_back(k);
    }
    std::sort(free_keys.begin(), free_keys.end());  // deterministic seeds
    std::unordered_set<Key> unassigned(free_keys.begin(), free_keys.end());
    const double half = 0.5 * options.max_diameter_m;
    std::vector<std::vector<Key>> grown;
    for (const Key seed : free_keys) {
      if (!unassigned.contains(seed)) continue;
      unassigned.erase(seed);
      const core::Vec3 sc = centre(seed);
      std::vector<Key> members{seed};
      for (std::size_t head = 0; head < members.size(); ++head) {
        const octomap::OcTreeKey k = unpack(members[head]);
        for (int dx = -1; dx <= 1; ++dx) {
          for (int dy = -1; dy <= 1; ++dy) {
            for (int dz = -1; dz <= 1; ++dz) {
              if (dx == 0 && dy == 0 && dz == 0) continue;
              const octomap::OcTreeKey n(static_cast<octomap::key_type>(k[0] + dx),
                                         static_cast<octomap::key_type>(k[1] + dy),
                                         static_cast<octomap::key_type>(k[2] + dz));
              const Key nk = pack(n);
              if (!unassigned.contains(nk)) continue;
              if ((centre(nk) - sc).norm() > half) continue;
              unassigned.erase(nk);
              members.push_back(nk);
            }
          }
        }
      }
      const double area =
          static_cast<double>(members.size()) * options.resolution_m * options.resolution_m;
      if (area <= options.min_area_m2) continue;
      std::sort(members.begin(), members.end());
      grown.push_back(std::move(members));
    }

    // 4. Old/new correspondence by shared voxels, largest overlap first.
    std::unordered_map<Key, std::uint64_t> old_owner;
    for (const auto& [uid, g] : dissolved) {
      for (const Key k : g.keys) old_owner.emplace(k, uid);
    }
    struct Overlap {
      std::size_t count;
      std::size_t group;
      std::uint64_t uid;
    };
    std::vector<Overlap> overlaps;
    for (std::size_t i = 0; i < grown.size(); ++i) {
      std::map<std::uint64_t, std::size_t> counts;
      for (const Key k : grown[i]) {
        if (auto it = old_owner.find(k); it != old_owner.end()) ++counts[it->second];
      }
      for (const auto& [uid, n] : counts) overlaps.push_back({n, i, uid});
    }
    std::sort(overlaps.begin(), overlaps.end(), [](const Overlap& x, const Overlap& y) {
      if (x.count != y.count) return x.count > y.count;
      if (x.group != y.group) return x.group < y.group;
      return x.uid < y.uid;
    });
    std::vector<std::optional<std::uint64_t>> uid_of(grown.size());
    std::unordered_set<std::uint64_t> reused;
    for (const Overlap& o : overlaps) {
      if (uid_of[o.group] || reused.contains(o.uid)) continue;
      uid_of[o.group] = o.uid;
      reused.insert(o.uid);
    }
    for (std::size_t i = 0; i < grown.size(); ++i) {
      Group g;
      g.keys = std::move(grown[i]);
      std::uint64_t uid = 0;
      if (uid_of[i]) {
        uid = *uid_of[i];
        const Group& old = dissolved.at(uid);
        if (old.keys == g.keys) {
          g = old;  // unchanged
        } else {
          g.version = old.version + 1;
          g.updated_s = time_s;
          summarise(g);
          report.updated.push_back(uid);
        }
      } else {
        uid = next_uid++;
        g.updated_s = time_s;
        summarise(g);
        report.added.push_back(uid);
      }
      for (const Key k : g.keys) owner[k] = uid;
      groups.emplace(uid, std::move(g));
    }
    for (const auto& [uid, g] : dissolved) {
      if (!reused.contains(uid)) report.removed.push_back(uid);
    }
    return report;
  }
};

OctomapFrontierMap::OctomapFrontierMap(const OctomapFrontierOptions& options) {
  if (auto st = validate(options); !st) throw std::invalid_argument(st.error().message);
  impl_ = std::make_unique<Impl>(options);
}

OctomapFrontierMap::~OctomapFrontierMap() = default;
OctomapFrontierMap::OctomapFrontierMap(OctomapFrontierMap&&) noexcept = default;
OctomapFrontierMap& OctomapFrontierMap::operator=(OctomapFrontierMap&&) noexcept = default;

const OctomapFrontierOptions& OctomapFrontierMap::options() const { return impl_->options; }

void OctomapFrontierMap::insert(std::span<const core::Vec3f> points, const core::Vec3& origin) {
  if (!origin.allFinite()) return;
  octomap::Pointcloud cloud;
  cloud.reserve(points.size());
  for (const core::Vec3f& p : points) {
    if (p.allFinite()) cloud.push_back(p.x(), p.y(), p.z());
  }
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                           static_cast<float>(origin.z()));
  impl_->tree.insertPointCloud(cloud, o, impl_->options.max_range_m);
}

std::size_t OctomapFrontierMap::extract(const core::Vec3& center, double radius_m,
                                        std::vector<core::Vec3>* out) const {
  if (!center.allFinite() || !(radius_m > 0.0)) return 0;
  std::vector<Key> keys;
  impl_->extract_keys(center, radius_m, keys);
  if (out) {
    for (const Key k : keys) out->push_back(impl_->centre(k));
  }
  return keys.size();
}

OctomapUpdateReport OctomapFrontierMap::update(const core::Vec3& center, double time_s) {
  if (!center.allFinite()) return {};
  return impl_->update(center, time_s);
}

std::vector<OctomapFrontier> OctomapFrontierMap::frontiers() const {
  std::vector<OctomapFrontier> out;
  out.reserve(impl_->groups.size());
  for (const auto& [uid, g] : impl_->groups) out.push_back(impl_->to_frontier(uid, g));
  return out;
}

std::optional<OctomapFrontier> OctomapFrontierMap::frontier(std::uint64_t uid) const {
  const auto it = impl_->groups.find(uid);
  if (it == impl_->groups.end()) return std::nullopt;
  return impl_->to_frontier(uid, it->second);
}

std::size_t OctomapFrontierMap::frontier_count() const { return impl_->groups.size(); }
std::size_t OctomapFrontierMap::frontier_voxel_count() const { return impl_->frontier_keys.size(); }
std::size_t OctomapFrontierMap::tree_nodes() const { return impl_->tree.size(); }

}  // namespace sightline::agent
