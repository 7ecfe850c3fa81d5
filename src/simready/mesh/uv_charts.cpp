#include "simready/mesh/uv_charts.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace simready {
namespace {

struct Corner {
  Index lo, hi;  // undirected edge
  Index face;
};

/// Signed UV area (times two) of triangle face f.
double uv_area2(const Mesh& mesh, std::size_t f) {
  const Index b = mesh.face_begin(f);
  const Vec2& a = mesh.uvs[mesh.corner_uv[b]];
  const Vec2& c1 = mesh.uvs[mesh.corner_uv[b + 1]];
  const Vec2& c2 = mesh.uvs[mesh.corner_uv[b + 2]];
  return signed_area2(a, c1, c2);
}

/// UV value of face f at point p (the face has UVs and contains p).
const Vec2& uv_at(const Mesh& mesh, std::size_t f, Index p) {
  for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c)
    if (mesh.corner_point[c] == p) return mesh.uvs[mesh.corner_uv[c]];
  throw std::logic_error("uv_at: point not on face");
}

std::vector<Index> label_islands(const Mesh& mesh, Index part, std::size_t* count, std::size_t* seam_edges) {
  const std::size_t nf = mesh.num_faces();
  for (std::size_t f = 0; f < nf; ++f)
    if (mesh.face_size(f) != 3) throw std::invalid_argument("uv charts: mesh is not triangulated");
  std::vector<Corner> edges;
  edges.reserve(3 * nf);
  for (Index f = 0; f < nf; ++f) {
    if (!mesh.face_has_uv(f) || (part != kNone && mesh.face_part[f] != part)) continue;
    const Index b = mesh.face_begin(f);
    for (int k = 0; k < 3; ++k) {
      const Index a = mesh.corner_point[b + k], c = mesh.corner_point[b + (k + 1) % 3];
      if (a != c) edges.push_back({std::min(a, c), std::max(a, c), f});
    }
  }
  std::sort(edges.begin(), edges.end(),
            [](const Corner& x, const Corner& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  std::vector<Index> parent(nf);
  std::iota(parent.begin(), parent.end(), Index{0});
  auto find = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  std::size_t seams = 0;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i + 1;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    if (j - i == 2) {  // interior manifold edge between two UV-mapped triangles
      const Index f = edges[i].face, g = edges[i + 1].face;
      const bool same = uv_at(mesh, f, edges[i].lo) == uv_at(mesh, g, edges[i].lo) &&
                        uv_at(mesh, f, edges[i].hi) == uv_at(mesh, g, edges[i].hi);
      if (same) {
        const Index x = find(f), y = find(g);
        if (x != y) parent[std::max(x, y)] = std::min(x, y);
      } else {
        ++seams;
      }
    }
    i = j;
  }
  std::vector<Index> label(nf, kNone), label_of_root(nf, kNone);
  Index next = 0;
  for (Index f = 0; f < nf; ++f) {
    if (!mesh.face_has_uv(f) || (part != kNone && mesh.face_part[f] != part)) continue;
    const Index r = find(f);
    if (label_of_root[r] == kNone) label_of_root[r] = next++;
    label[f] = label_of_root[r];
  }
  if (count) *count = next;
  if (seam_edges) *seam_edges = seams;
  return label;
}

/// Islands connected through shared UV edges (by UV value), ignoring 3D adjacency.
std::size_t count_uv_space_islands(const Mesh& mesh, Index part) {
  struct UVEdge {
    Vec2 a, b;
    Index face;
  };
  auto less = [](const Vec2& x, const Vec2& y) { return x.x() != y.x() ? x.x() < y.x() : x.y() < y.y(); };
  std::vector<UVEdge> edges;
  for (Index f = 0; f < mesh.num_faces(); ++f) {
    if (!mesh.face_has_uv(f) || (part != kNone && mesh.face_part[f] != part)) continue;
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      const Index d = c + 1 < mesh.face_end(f) ? c + 1 : mesh.face_begin(f);
      Vec2 a = mesh.uvs[mesh.corner_uv[c]], b = mesh.uvs[mesh.corner_uv[d]];
      if (less(b, a)) std::swap(a, b);
      if (a != b) edges.push_back({a, b, f});
    }
  }
  std::sort(edges.begin(), edges.end(), [&](const UVEdge& x, const UVEdge& y) {
    return x.a != y.a ? less(x.a, y.a) : less(x.b, y.b);
  });
  std::vector<Index> parent(mesh.num_faces());
  std::iota(parent.begin(), parent.end(), Index{0});
  auto find = [&](Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (edges[i].a == edges[i - 1].a && edges[i].b == edges[i - 1].b) {
      const Index x = find(edges[i].face), y = find(edges[i - 1].face);
      if (x != y) parent[std::max(x, y)] = std::min(x, y);
    }
  std::size_t count = 0;
  for (Index f = 0; f < mesh.num_faces(); ++f)
    if (mesh.face_has_uv(f) && (part == kNone || mesh.face_part[f] == part) && find(f) == f) ++count;
  return count;
}

}  // namespace

std::vector<Index> uv_island_labels(const Mesh& mesh, std::size_t* count, std::size_t* seam_edges) {
  return label_islands(mesh, kNone, count, seam_edges);
}

UVChartStats analyze_uv_charts(const Mesh& mesh, Index part) {
  UVChartStats s;
  const std::vector<Index> island = label_islands(mesh, part, &s.islands, &s.seam_edges);
  s.uv_space_islands = count_uv_space_islands(mesh, part);
  std::vector<double> island_area(s.islands, 0.0);
  std::vector<double> area2(mesh.num_faces(), 0.0);
  bool first_uv = true;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (part != kNone && mesh.face_part[f] != part) continue;
    if (!mesh.face_has_uv(f)) {
      ++s.triangles_without_uv;
      continue;
    }
    ++s.triangles_with_uv;
    area2[f] = uv_area2(mesh, f);
    island_area[island[f]] += area2[f];
    for (Index c = mesh.face_begin(f); c < mesh.face_end(f); ++c) {
      const Vec2& t = mesh.uvs[mesh.corner_uv[c]];
      if (first_uv) {
        s.uv_min = s.uv_max = t;
        first_uv = false;
      }
      s.uv_min = s.uv_min.cwiseMin(t);
      s.uv_max = s.uv_max.cwiseMax(t);
      if (t.x() < 0 || t.x() > 1 || t.y() < 0 || t.y() > 1) ++s.corners_outside_unit_square;
    }
  }
  for (double a : island_area) s.mirrored_islands += a < 0;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (island.size() <= f || island[f] == kNone) continue;
    // Zero relative to the triangle's own UV extent, so tiny charts are judged fairly.
    const Index b = mesh.face_begin(f);
    const Vec2& a = mesh.uvs[mesh.corner_uv[b]];
    const Vec2& c1 = mesh.uvs[mesh.corner_uv[b + 1]];
    const Vec2& c2 = mesh.uvs[mesh.corner_uv[b + 2]];
    const double extent2 = std::max({(c1 - a).squaredNorm(), (c2 - a).squaredNorm(), (c2 - c1).squaredNorm()});
    if (std::abs(area2[f]) <= 1e-12 * extent2 || extent2 == 0) {
      ++s.zero_area_uv_triangles;
      continue;
    }
    const double dominant = island_area[island[f]];
    if (dominant != 0 && (area2[f] < 0) != (dominant < 0)) ++s.flipped_uv_triangles;
  }
  return s;
}

}  // namespace simready
