#include "simready/mesh/topology.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace simready {
namespace {

struct UnionFind {
  std::vector<Index> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), Index{0}); }
  Index find(Index i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void unite(Index a, Index b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

bool collapsed(const Triangle& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

struct HalfEdge {
  Index lo, hi;      // undirected key
  Index triangle;
  bool forward;      // traversed lo -> hi by its triangle
};

/// Walks unused boundary edges from vertex to vertex until the walk closes (or sticks, at
/// inconsistent configurations); returns one start vertex per walk, i.e. per boundary loop.
std::vector<Index> boundary_loop_starts(const std::vector<std::pair<Index, Index>>& boundary) {
  std::vector<std::pair<Index, std::size_t>> incidence;  // (vertex, boundary edge), sorted
  incidence.reserve(2 * boundary.size());
  for (std::size_t e = 0; e < boundary.size(); ++e) {
    incidence.emplace_back(boundary[e].first, e);
    incidence.emplace_back(boundary[e].second, e);
  }
  std::sort(incidence.begin(), incidence.end());
  std::vector<char> used(boundary.size(), 0);
  std::vector<Index> starts;
  for (std::size_t first = 0; first < boundary.size(); ++first) {
    if (used[first]) continue;
    used[first] = 1;
    starts.push_back(boundary[first].first);
    const Index origin = boundary[first].first;
    Index current = boundary[first].second;
    while (current != origin) {
      auto it = std::lower_bound(incidence.begin(), incidence.end(), std::make_pair(current, std::size_t{0}));
      while (it != incidence.end() && it->first == current && used[it->second]) ++it;
      if (it == incidence.end() || it->first != current) break;
      used[it->second] = 1;
      const auto& e = boundary[it->second];
      current = e.first == current ? e.second : e.first;
    }
  }
  return starts;
}

}  // namespace

std::vector<Triangle> mesh_triangles(const Mesh& mesh, Index part) {
  std::vector<Triangle> out;
  out.reserve(mesh.num_faces());
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (mesh.face_size(f) != 3) throw std::invalid_argument("mesh_triangles: mesh is not triangulated");
    if (part != kNone && mesh.face_part[f] != part) continue;
    const Index b = mesh.face_begin(f);
    out.push_back({mesh.corner_point[b], mesh.corner_point[b + 1], mesh.corner_point[b + 2]});
  }
  return out;
}

PointTriangles triangles_around_points(const std::vector<Triangle>& triangles, std::size_t num_points) {
  PointTriangles r;
  r.start.assign(num_points + 1, 0);
  for (const Triangle& t : triangles)
    for (const Index v : t) ++r.start[v + 1];
  for (std::size_t v = 0; v < num_points; ++v) r.start[v + 1] += r.start[v];
  r.triangles.resize(r.start[num_points]);
  std::vector<std::uint32_t> fill(r.start.begin(), r.start.end() - 1);
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (const Index v : triangles[t]) r.triangles[fill[v]++] = static_cast<Index>(t);
  return r;
}

std::vector<Index> triangle_components(const std::vector<Triangle>& triangles, std::size_t num_points,
                                       std::size_t* count) {
  UnionFind uf(num_points);
  for (const Triangle& t : triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  std::vector<Index> label_of_root(num_points, kNone);
  std::vector<Index> labels(triangles.size());
  Index next = 0;
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const Index r = uf.find(triangles[i][0]);
    if (label_of_root[r] == kNone) label_of_root[r] = next++;
    labels[i] = label_of_root[r];
  }
  if (count) *count = next;
  return labels;
}

TopologyStats analyze_topology(const std::vector<Triangle>& triangles, std::size_t num_points) {
  TopologyStats s;
  std::vector<Triangle> tris;
  tris.reserve(triangles.size());
  for (const Triangle& t : triangles) {
    if (collapsed(t))
      ++s.collapsed_triangles;
    else
      tris.push_back(t);
  }
  std::vector<char> referenced(num_points, 0);
  for (const Triangle& t : triangles)
    for (Index p : t) referenced[p] = 1;
  s.referenced_points = static_cast<std::size_t>(std::count(referenced.begin(), referenced.end(), 1));
  s.unreferenced_points = num_points - s.referenced_points;

  // Edges by sorting half-edges on their undirected key.
  std::vector<HalfEdge> half;
  half.reserve(3 * tris.size());
  for (Index i = 0; i < tris.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const Index a = tris[i][k], b = tris[i][(k + 1) % 3];
      half.push_back({std::min(a, b), std::max(a, b), i, a < b});
    }
  std::sort(half.begin(), half.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.triangle < y.triangle;
  });

  std::size_t num_components = 0;
  const std::vector<Index> component = triangle_components(tris, num_points, &num_components);
  std::vector<long> comp_vertices(num_components, 0), comp_edges(num_components, 0), comp_faces(num_components, 0),
      comp_loops(num_components, 0);
  std::vector<char> comp_bad(num_components, 0);  // non-manifold or non-orientable
  for (Index i = 0; i < tris.size(); ++i) ++comp_faces[component[i]];

  // Boundary edges as an undirected graph, to count loops.
  std::vector<std::pair<Index, Index>> boundary;
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i + 1;
    while (j < half.size() && half[j].lo == half[i].lo && half[j].hi == half[i].hi) ++j;
    const std::size_t n = j - i;
    const Index c = component[half[i].triangle];
    ++s.edges;
    ++comp_edges[c];
    if (n == 1) {
      ++s.boundary_edges;
      boundary.emplace_back(half[i].lo, half[i].hi);
    } else if (n == 2) {
      if (half[i].forward == half[i + 1].forward) {
        ++s.inconsistent_edges;
        comp_bad[c] = 1;
      }
    } else {
      ++s.non_manifold_edges;
      comp_bad[c] = 1;
    }
    i = j;
  }

  // Holes: one walk per closed curve of boundary edges.
  const std::vector<Index> loop_starts = boundary_loop_starts(boundary);
  s.boundary_loops = loop_starts.size();

  // Non-manifold vertices: the triangles around a vertex must form one fan (connected through
  // the edges at that vertex). Vertex -> triangles in compressed rows.
  {
    std::vector<Index> start(num_points + 1, 0);
    for (const Triangle& t : tris)
      for (Index p : t) ++start[p + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    std::vector<Index> around(start.back());
    std::vector<Index> fill(start.begin(), start.end() - 1);
    for (Index i = 0; i < tris.size(); ++i)
      for (Index p : tris[i]) around[fill[p]++] = i;
    std::vector<Index> local_parent;
    std::vector<std::pair<Index, Index>> neighbour_triangle;  // (other vertex, local triangle)
    for (Index v = 0; v < num_points; ++v) {
      const Index b = start[v], e = start[v + 1];
      if (e - b <= 1) continue;
      local_parent.resize(e - b);
      std::iota(local_parent.begin(), local_parent.end(), Index{0});
      auto find = [&](Index i) {
        while (local_parent[i] != i) i = local_parent[i] = local_parent[local_parent[i]];
        return i;
      };
      neighbour_triangle.clear();
      for (Index k = b; k < e; ++k) {
        const Triangle& t = tris[around[k]];
        for (Index p : t)
          if (p != v) neighbour_triangle.emplace_back(p, k - b);
      }
      std::sort(neighbour_triangle.begin(), neighbour_triangle.end());
      for (std::size_t k = 1; k < neighbour_triangle.size(); ++k)
        if (neighbour_triangle[k].first == neighbour_triangle[k - 1].first) {
          const Index x = find(neighbour_triangle[k].second), y = find(neighbour_triangle[k - 1].second);
          if (x != y) local_parent[std::max(x, y)] = std::min(x, y);
        }
      std::size_t fans = 0;
      for (Index k = 0; k < e - b; ++k) fans += find(k) == k;
      if (fans > 1) {
        ++s.non_manifold_vertices;
        comp_bad[component[around[b]]] = 1;
      }
    }
  }

  // Per-component Euler characteristic and boundary loops, for the genus.
  {
    std::vector<Index> point_component(num_points, kNone);
    for (Index i = 0; i < tris.size(); ++i)
      for (Index p : tris[i]) point_component[p] = component[i];
    for (Index p = 0; p < num_points; ++p)
      if (point_component[p] != kNone) ++comp_vertices[point_component[p]];
    for (Index v : loop_starts) ++comp_loops[point_component[v]];
    long chi = 0;
    long genus = 0;
    bool defined = true;
    for (std::size_t c = 0; c < num_components; ++c) {
      const long chi_c = comp_vertices[c] - comp_edges[c] + comp_faces[c];
      chi += chi_c;
      const long twice = 2 - chi_c - comp_loops[c];
      if (comp_bad[c] || twice < 0 || twice % 2 != 0)
        defined = false;
      else
        genus += twice / 2;
    }
    s.components = num_components;
    s.euler_characteristic = chi;
    if (defined) s.genus = genus;
  }
  return s;
}

}  // namespace simready
