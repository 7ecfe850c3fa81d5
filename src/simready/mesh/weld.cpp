#include "simready/mesh/weld.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace simready {
namespace {

struct CellKey {
  std::int64_t x, y, z;
  bool operator==(const CellKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct CellHash {
  std::size_t operator()(const CellKey& k) const {
    std::uint64_t h = static_cast<std::uint64_t>(k.x) * 73856093ULL;
    h ^= static_cast<std::uint64_t>(k.y) * 19349663ULL;
    h ^= static_cast<std::uint64_t>(k.z) * 83492791ULL;
    return static_cast<std::size_t>(h);
  }
};

Index find_root(std::vector<Index>& parent, Index i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

std::vector<Index> coincident_point_map(const Mesh& mesh, double tolerance) {
  const std::size_t n = mesh.points.size();
  std::vector<Index> rep(n);
  if (tolerance <= 0.0) {
    // Sort by coordinates; equal runs map to their lowest index.
    std::vector<Index> order(n);
    std::iota(order.begin(), order.end(), Index{0});
    auto less = [&](Index a, Index b) {
      const Vec3 &p = mesh.points[a], &q = mesh.points[b];
      if (p.x() != q.x()) return p.x() < q.x();
      if (p.y() != q.y()) return p.y() < q.y();
      if (p.z() != q.z()) return p.z() < q.z();
      return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i + 1;
      while (j < n && mesh.points[order[j]] == mesh.points[order[i]]) ++j;
      for (std::size_t k = i; k < j; ++k) rep[order[k]] = order[i];
      i = j;
    }
    return rep;
  }
  // Grid of cell size = tolerance: neighbours within tolerance lie in the 27 surrounding cells.
  std::vector<Index> parent(n);
  std::iota(parent.begin(), parent.end(), Index{0});
  std::unordered_map<CellKey, std::vector<Index>, CellHash> grid;
  grid.reserve(n);
  auto cell_of = [&](const Vec3& p) {
    return CellKey{static_cast<std::int64_t>(std::floor(p.x() / tolerance)),
                   static_cast<std::int64_t>(std::floor(p.y() / tolerance)),
                   static_cast<std::int64_t>(std::floor(p.z() / tolerance))};
  };
  const double tol2 = tolerance * tolerance;
  for (Index i = 0; i < n; ++i) {
    const CellKey c = cell_of(mesh.points[i]);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(CellKey{c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (Index j : it->second)
            if ((mesh.points[i] - mesh.points[j]).squaredNorm() <= tol2) {
              Index a = find_root(parent, i), b = find_root(parent, j);
              if (a != b) parent[std::max(a, b)] = std::min(a, b);
            }
        }
    grid[c].push_back(i);
  }
  for (Index i = 0; i < n; ++i) rep[i] = find_root(parent, i);
  return rep;
}

std::size_t weld_points(Mesh& mesh, double tolerance) {
  const std::vector<Index> rep = coincident_point_map(mesh, tolerance);
  // Keep representatives that are referenced, in their original order.
  std::vector<char> used(mesh.points.size(), 0);
  for (Index& p : mesh.corner_point) {
    p = rep[p];
    used[p] = 1;
  }
  std::vector<Index> new_index(mesh.points.size(), kNone);
  std::vector<Vec3> points;
  points.reserve(mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i)
    if (used[i]) {
      new_index[i] = static_cast<Index>(points.size());
      points.push_back(mesh.points[i]);
    }
  for (Index& p : mesh.corner_point) p = new_index[p];
  const std::size_t removed = mesh.points.size() - points.size();
  mesh.points = std::move(points);
  return removed;
}

}  // namespace simready
