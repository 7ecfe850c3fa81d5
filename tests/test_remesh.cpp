// The remesher, its halfedge mesh and the curvature sizing, on surfaces built in code whose
// geometry is known analytically (spheres, torus, box, ellipsoid, a marching-tetrahedra sphere
// full of slivers), so every assertion is against an exact reference.
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/intersections.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/remesh/halfedge_mesh.hpp"
#include "simready/remesh/remesh.hpp"
#include "simready/remesh/sizing.hpp"
#include "shapes.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <unordered_map>

using simready::HalfedgeMesh;
using simready::Index;
using simready::kNone;
using simready::RemeshOptions;
using simready::RemeshStats;
using simready::Triangle;
using simready::TriangleSurface;
using simready::Vec3;

namespace {

const double kPi = std::acos(-1.0);

// --- Surfaces ---------------------------------------------------------------------------------

/// Adds p unless a bit-identical point exists; returns its index.
struct PointWelder {
  std::map<std::array<double, 3>, Index> index;
  std::vector<Vec3>* points;
  Index operator()(const Vec3& p) {
    const auto [it, added] = index.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, Index(points->size()));
    if (added) points->push_back(p);
    return it->second;
  }
};

/// Geodesic sphere: every icosahedron face cut into n^2 triangles, points pushed onto the sphere.
TriangleSurface icosphere(int n, double radius = 1.0) {
  return simready::test::as<TriangleSurface>(simready::test::geodesic_sphere(n, radius));
}

/// Latitude-longitude sphere; the ring at theta = pi/2 (when rings is even) lies exactly on z = 0.
/// With \p upper_half_only, only the triangles above the equator: an open hemisphere.
TriangleSurface uv_sphere(int segments, int rings, bool upper_half_only = false) {
  TriangleSurface s;
  s.points.push_back({0, 0, 1});
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = kPi * i / rings, ph = 2 * kPi * j / segments;
      const double z = 2 * i == rings ? 0.0 : std::cos(th);
      s.points.push_back({std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), z});
    }
  s.points.push_back({0, 0, -1});
  const Index south = Index(s.points.size() - 1);
  auto pt = [&](int i, int j) { return Index(1 + (i - 1) * segments + j % segments); };
  const int last_ring = upper_half_only ? rings / 2 : rings;
  for (int j = 0; j < segments; ++j) s.triangles.push_back({0, pt(1, j), pt(1, j + 1)});
  for (int i = 1; i + 1 < rings && i < last_ring; ++i)
    for (int j = 0; j < segments; ++j) {
      s.triangles.push_back({pt(i, j), pt(i + 1, j), pt(i + 1, j + 1)});
      s.triangles.push_back({pt(i, j), pt(i + 1, j + 1), pt(i, j + 1)});
    }
  if (!upper_half_only)
    for (int j = 0; j < segments; ++j) s.triangles.push_back({pt(rings - 1, j), south, pt(rings - 1, j + 1)});
  if (upper_half_only) {  // drop the lower points
    s.points.resize(1 + (rings / 2) * segments);
  }
  return s;
}

TriangleSurface torus(double R, double r, int nu, int nv) {
  TriangleSurface s;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * j / nv;
      s.points.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  auto id = [&](int i, int j) { return Index((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return s;
}

Vec3 project_sphere(const Vec3& p) { return p.normalized(); }

Vec3 project_torus(const Vec3& p, double R, double r) {
  Vec3 q(p.x(), p.y(), 0);
  q = R * q.normalized();
  return q + r * (p - q).normalized();
}

/// Closest point on the surface of the cube [-1, 1]^3.
Vec3 project_box(const Vec3& p) {
  const Vec3 c = p.cwiseMax(-1.0).cwiseMin(1.0);
  if (c != p) return c;
  int axis = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(p[a]) > std::abs(p[axis])) axis = a;
  Vec3 q = p;
  q[axis] = p[axis] < 0 ? -1.0 : 1.0;
  return q;
}

/// The cube [-1, 1]^3 with every face an n x n grid of split squares; its 12 edges are hard.
TriangleSurface box(int n) {
  TriangleSurface s;
  PointWelder weld{{}, &s.points};
  for (int axis = 0; axis < 3; ++axis)
    for (int side = -1; side <= 1; side += 2) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      auto point = [&](int i, int j) {
        Vec3 p;
        p[axis] = side;
        p[u] = -1.0 + 2.0 * i / n;
        p[v] = -1.0 + 2.0 * j / n;
        return weld(p);
      };
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const Index a = point(i, j), b = point(i + 1, j), c = point(i + 1, j + 1), d = point(i, j + 1);
          // u x v = axis direction, so (a, b, c) faces +axis; reverse on the negative side.
          if (side > 0) {
            s.triangles.push_back({a, b, c});
            s.triangles.push_back({a, c, d});
          } else {
            s.triangles.push_back({a, c, b});
            s.triangles.push_back({a, d, c});
          }
        }
    }
  auto on_box_edge = [](const Vec3& p) {
    int at_bound = 0;
    for (int a = 0; a < 3; ++a) at_bound += std::abs(p[a]) == 1.0;
    return at_bound >= 2;
  };
  std::set<std::pair<Index, Index>> seen;
  for (const Triangle& t : s.triangles)
    for (int i = 0; i < 3; ++i) {
      const Index a = t[i], b = t[(i + 1) % 3];
      const Vec3 &pa = s.points[a], &pb = s.points[b];
      if (!on_box_edge(pa) || !on_box_edge(pb)) continue;
      // Both ends on box edges and the segment along one of them: two shared coordinates at +-1.
      int shared = 0;
      for (int ax = 0; ax < 3; ++ax) shared += std::abs(pa[ax]) == 1.0 && pa[ax] == pb[ax];
      if (shared >= 2 && seen.insert({std::min(a, b), std::max(a, b)}).second) s.hard_edges.emplace_back(a, b);
    }
  return s;
}

/// Marching tetrahedra (Kuhn split of every cube into 6 tetrahedra) of |x| = radius on a regular
/// grid: the kind of input a segmentation produces, with slivers and near-coincident points
/// wherever the surface passes close to a grid node.
TriangleSurface marching_tetrahedra_sphere(int cells, double radius, double half_width) {
  const double h = 2 * half_width / cells;
  auto node = [&](int i, int j, int k) { return Vec3(-half_width + i * h, -half_width + j * h, -half_width + k * h); };
  auto value = [&](const Vec3& p) { return p.norm() - radius; };
  const int n1 = cells + 1;
  auto node_id = [&](int i, int j, int k) { return std::uint64_t((std::uint64_t(k) * n1 + j) * n1 + i); };
  TriangleSurface s;
  std::unordered_map<std::uint64_t, Index> edge_point;
  auto cut = [&](std::uint64_t ia, const Vec3& pa, double fa, std::uint64_t ib, const Vec3& pb, double fb) {
    const std::uint64_t key = std::min(ia, ib) * (std::uint64_t(n1) * n1 * n1) + std::max(ia, ib);
    auto [it, added] = edge_point.emplace(key, Index(s.points.size()));
    if (added) {
      // Interpolate from the lower id so both cubes sharing the edge compute the same point.
      const bool swap = ib < ia;
      const Vec3 &p0 = swap ? pb : pa, &p1 = swap ? pa : pb;
      const double f0 = swap ? fb : fa, f1 = swap ? fa : fb;
      s.points.push_back(p0 + (f0 / (f0 - f1)) * (p1 - p0));
    }
    return it->second;
  };
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < cells; ++k)
    for (int j = 0; j < cells; ++j)
      for (int i = 0; i < cells; ++i)
        for (const auto& perm : perms) {
          int c[3] = {i, j, k};
          std::uint64_t id[4];
          Vec3 p[4];
          double f[4];
          for (int q = 0; q < 4; ++q) {
            if (q > 0) ++c[perm[q - 1]];
            id[q] = node_id(c[0], c[1], c[2]);
            p[q] = node(c[0], c[1], c[2]);
            f[q] = value(p[q]);
          }
          std::vector<int> in, out;
          for (int q = 0; q < 4; ++q) (f[q] < 0 ? in : out).push_back(q);
          if (in.empty() || out.empty()) continue;
          auto emit = [&](Index a, Index b, Index cc) {
            const Vec3 nrm = (s.points[b] - s.points[a]).cross(s.points[cc] - s.points[a]);
            Vec3 dir = Vec3::Zero();
            for (int q : out) dir += p[q] / double(out.size());
            for (int q : in) dir -= p[q] / double(in.size());
            if (nrm.dot(dir) < 0) std::swap(b, cc);
            s.triangles.push_back({a, b, cc});
          };
          auto e = [&](int a, int b) { return cut(id[a], p[a], f[a], id[b], p[b], f[b]); };
          if (in.size() == 1 || out.size() == 1) {
            const bool one_in = in.size() == 1;
            const int apex = one_in ? in[0] : out[0];
            const std::vector<int>& rest = one_in ? out : in;
            emit(e(apex, rest[0]), e(apex, rest[1]), e(apex, rest[2]));
          } else {
            const Index ac = e(in[0], out[0]), ad = e(in[0], out[1]), bd = e(in[1], out[1]), bc = e(in[1], out[0]);
            emit(ac, ad, bd);
            emit(ac, bd, bc);
          }
        }
  return s;
}

// --- Measurements -----------------------------------------------------------------------------

struct AngleStats {
  double min_degrees = 180;
  double fraction_at_least_25 = 0;
};

AngleStats angle_stats(const TriangleSurface& s) {
  AngleStats st;
  std::size_t good = 0, total = 0;
  for (const Triangle& t : s.triangles)
    for (int i = 0; i < 3; ++i) {
      const Vec3 a = s.points[t[(i + 1) % 3]] - s.points[t[i]], b = s.points[t[(i + 2) % 3]] - s.points[t[i]];
      const double deg = std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / kPi;
      st.min_degrees = std::min(st.min_degrees, deg);
      good += deg >= 25.0;
      ++total;
    }
  st.fraction_at_least_25 = total ? double(good) / total : 0;
  return st;
}

std::vector<std::pair<Index, Index>> unique_edges(const std::vector<Triangle>& triangles) {
  std::vector<std::pair<Index, Index>> edges;
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) edges.emplace_back(std::min(t[i], t[(i + 1) % 3]), std::max(t[i], t[(i + 1) % 3]));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  return edges;
}

double mean_edge_length(const TriangleSurface& s) {
  const auto edges = unique_edges(s.triangles);
  double sum = 0;
  for (const auto& [a, b] : edges) sum += (s.points[a] - s.points[b]).norm();
  return sum / edges.size();
}

/// Closed, manifold, consistently oriented, of the given genus and component count.
void expect_closed_manifold(const TriangleSurface& s, long genus, std::size_t components = 1) {
  const simready::TopologyStats t = simready::analyze_topology(s.triangles, s.points.size());
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.inconsistent_edges, 0u);
  EXPECT_EQ(t.unreferenced_points, 0u);
  EXPECT_EQ(t.collapsed_triangles, 0u);
  EXPECT_EQ(t.components, components);
  ASSERT_TRUE(t.genus.has_value());
  EXPECT_EQ(*t.genus, genus);
}

void expect_no_self_intersections(const TriangleSurface& s) {
  EXPECT_TRUE(simready::intersecting_triangle_pairs(s.points, s.triangles).empty());
  const auto degenerate = simready::degenerate_triangles(s.points, s.triangles);
  EXPECT_EQ(std::count(degenerate.begin(), degenerate.end(), 1), 0);
}

/// The acceptance bar for smooth closed models.
void expect_good_angles(const TriangleSurface& s) {
  const AngleStats a = angle_stats(s);
  EXPECT_GE(a.fraction_at_least_25, 0.99);
  EXPECT_GE(a.min_degrees, 10.0);
  std::printf("    angles: min %.2f deg, %.3f%% >= 25 deg, %zu triangles\n", a.min_degrees, 100 * a.fraction_at_least_25,
              s.triangles.size());
}

/// Checks the halfedge invariants through the public interface.
void expect_consistent(const HalfedgeMesh& m) {
  for (Index e = 0; e < m.num_edges(); ++e) {
    if (m.is_removed_edge(e)) continue;
    for (int i = 0; i < 2; ++i) {
      const Index h = HalfedgeMesh::halfedge(e, i);
      ASSERT_EQ(m.prev(m.next(h)), h);
      ASSERT_EQ(m.next(m.prev(h)), h);
      ASSERT_EQ(m.from_vertex(m.next(h)), m.to_vertex(h));
      ASSERT_EQ(m.face(m.next(h)), m.face(h));
      ASSERT_FALSE(m.is_removed_vertex(m.to_vertex(h)));
      if (m.face(h) != kNone) {
        ASSERT_FALSE(m.is_removed_face(m.face(h)));
        ASSERT_EQ(m.next(m.next(m.next(h))), h);
      }
    }
  }
  for (Index v = 0; v < m.num_vertices(); ++v) {
    if (m.is_removed_vertex(v) || m.is_isolated(v)) continue;
    ASSERT_EQ(m.from_vertex(m.vertex_halfedge(v)), v);
    bool any_boundary = false;
    m.for_each_outgoing(v, [&](Index h) { any_boundary |= m.is_boundary_halfedge(h); });
    ASSERT_EQ(any_boundary, m.is_boundary_vertex(v));
  }
}

TriangleSurface export_surface(const HalfedgeMesh& m) {
  TriangleSurface s;
  m.export_triangles(s.points, s.triangles);
  return s;
}

RemeshOptions uniform(double length, std::function<Vec3(const Vec3&)> project) {
  RemeshOptions o;
  o.target_edge_length = [length](const Vec3&) { return length; };
  o.project = std::move(project);
  return o;
}

/// Hard-edge valence of every point of s.
std::vector<int> hard_valence(const TriangleSurface& s) {
  std::vector<int> v(s.points.size(), 0);
  for (const auto& [a, b] : s.hard_edges) ++v[a], ++v[b];
  return v;
}

double distance_to_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

/// Spearman rank correlation.
double rank_correlation(const std::vector<double>& x, const std::vector<double>& y) {
  auto ranks = [](const std::vector<double>& v) {
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
    std::vector<double> r(v.size());
    for (std::size_t i = 0; i < order.size(); ++i) r[order[i]] = double(i);
    return r;
  };
  const std::vector<double> rx = ranks(x), ry = ranks(y);
  const double n = double(x.size()), mean = (n - 1) / 2;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (rx[i] - mean) * (ry[i] - mean);
    sxx += (rx[i] - mean) * (rx[i] - mean);
    syy += (ry[i] - mean) * (ry[i] - mean);
  }
  return sxy / std::sqrt(sxx * syy);
}

/// Largest principal curvature of the ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 at a point on it,
/// from the closed forms K = 1 / ((abc)^2 h^4) and |H| = |p^2 - a^2 - b^2 - c^2| / (2 (abc)^2 h^3)
/// with h^2 = x^2/a^4 + y^2/b^4 + z^2/c^4.
double ellipsoid_kmax(const Vec3& p, const Vec3& axes) {
  const double a2 = axes.x() * axes.x(), b2 = axes.y() * axes.y(), c2 = axes.z() * axes.z();
  const double h = std::sqrt(p.x() * p.x() / (a2 * a2) + p.y() * p.y() / (b2 * b2) + p.z() * p.z() / (c2 * c2));
  const double abc2 = a2 * b2 * c2;
  const double K = 1 / (abc2 * std::pow(h, 4));
  const double H = std::abs(p.squaredNorm() - a2 - b2 - c2) / (2 * abc2 * std::pow(h, 3));
  return H + std::sqrt(std::max(H * H - K, 0.0));
}

}  // namespace

// --- HalfedgeMesh -----------------------------------------------------------------------------

TEST(HalfedgeMesh, RoundTripsAClosedSphere) {
  const TriangleSurface s = icosphere(4);
  const HalfedgeMesh m(s.points, s.triangles);
  expect_consistent(m);
  EXPECT_EQ(m.num_faces(), s.triangles.size());
  EXPECT_EQ(m.num_edges(), 3 * s.triangles.size() / 2);
  for (Index v = 0; v < m.num_vertices(); ++v) {
    EXPECT_FALSE(m.is_boundary_vertex(v));
    const Index val = m.valence(v);
    EXPECT_TRUE(val == 5 || val == 6) << val;
  }
  const TriangleSurface out = export_surface(m);
  ASSERT_EQ(out.triangles.size(), s.triangles.size());
  for (std::size_t f = 0; f < s.triangles.size(); ++f) {
    // Same triangle up to a rotation of its corners.
    Triangle a = s.triangles[f], b = out.triangles[f];
    std::rotate(a.begin(), std::min_element(a.begin(), a.end()), a.end());
    std::rotate(b.begin(), std::min_element(b.begin(), b.end()), b.end());
    EXPECT_EQ(a, b);
  }
}

TEST(HalfedgeMesh, DetectsTheBoundaryOfAnOpenMesh) {
  const TriangleSurface s = uv_sphere(16, 8, true);
  const HalfedgeMesh m(s.points, s.triangles);
  expect_consistent(m);
  std::size_t boundary_vertices = 0, boundary_edges = 0;
  for (Index v = 0; v < m.num_vertices(); ++v) boundary_vertices += m.is_boundary_vertex(v);
  for (Index e = 0; e < m.num_edges(); ++e) boundary_edges += m.is_boundary_edge(e);
  EXPECT_EQ(boundary_vertices, 16u);
  EXPECT_EQ(boundary_edges, 16u);
  for (Index v = 0; v < m.num_vertices(); ++v)
    if (m.is_boundary_vertex(v)) {
      EXPECT_EQ(s.points[v].z(), 0.0);
    }
}

TEST(HalfedgeMesh, RejectsNonManifoldInput) {
  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}, {1, 1, 1}, {2, 2, 2}};
  // Three triangles on edge 0-1.
  EXPECT_THROW(HalfedgeMesh(pts, {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}), std::invalid_argument);
  // Edge 0-1 traversed 0 -> 1 twice.
  EXPECT_THROW(HalfedgeMesh(pts, {{0, 1, 2}, {0, 1, 3}}), std::invalid_argument);
  // Bow-tie: two triangles sharing only vertex 0.
  EXPECT_THROW(HalfedgeMesh(pts, {{0, 1, 2}, {0, 5, 6}}), std::invalid_argument);
  // Bad indices.
  EXPECT_THROW(HalfedgeMesh(pts, {{0, 1, 9}}), std::invalid_argument);
  EXPECT_THROW(HalfedgeMesh(pts, {{0, 1, 1}}), std::invalid_argument);
  // A closed fan around vertex 0 plus a second, separate fan: non-manifold vertex without boundary.
  const TriangleSurface a = icosphere(1), b = icosphere(1);
  TriangleSurface joined = a;
  const Index offset = Index(a.points.size());
  for (const Vec3& p : b.points) joined.points.push_back(p + Vec3(3, 0, 0));
  for (Triangle t : b.triangles) {
    for (Index& v : t) v = v == 0 ? 0 : v + offset;  // b's vertex 0 is a's vertex 0
    joined.triangles.push_back(t);
  }
  EXPECT_THROW(HalfedgeMesh(joined.points, joined.triangles), std::invalid_argument);
}

TEST(HalfedgeMesh, RefusesCollapsesThatChangeTopology) {
  // A tetrahedron: every collapse would leave two triangles on three points.
  const std::vector<Vec3> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const HalfedgeMesh tet(pts, {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}});
  for (Index h = 0; h < tet.num_halfedges(); ++h) EXPECT_FALSE(tet.is_collapse_ok(h));
  // A coarse torus (3 x 3 grid): collapsing any edge would cut a handle or pinch.
  const TriangleSurface t = torus(1, 0.4, 3, 3);
  const HalfedgeMesh m(t.points, t.triangles);
  for (Index h = 0; h < m.num_halfedges(); ++h) EXPECT_FALSE(m.is_collapse_ok(h));
  // A single triangle: no collapse (it would vanish), no flip.
  const HalfedgeMesh one(pts, {{0, 1, 2}});
  for (Index h = 0; h < one.num_halfedges(); ++h) EXPECT_FALSE(one.is_collapse_ok(h));
  for (Index e = 0; e < one.num_edges(); ++e) EXPECT_FALSE(one.is_flip_ok(e));
}

TEST(HalfedgeMesh, RandomSplitsFlipsAndCollapsesKeepATorusATorus) {
  const TriangleSurface t = torus(1, 0.4, 24, 12);
  HalfedgeMesh m(t.points, t.triangles);
  m.set_hard(0, true);
  std::mt19937 rng(7);
  std::size_t splits = 0, flips = 0, collapses = 0;
  for (int round = 0; round < 6; ++round) {
    for (int op = 0; op < 400; ++op) {
      const Index e = std::uniform_int_distribution<Index>(0, m.num_edges() - 1)(rng);
      if (m.is_removed_edge(e)) continue;
      const int kind = op % 3;
      if (kind == 0) {
        const bool hard = m.is_hard(e);
        const Index h = HalfedgeMesh::halfedge(e, 0);
        const Index a = m.from_vertex(h), b = m.to_vertex(h);
        const Index v = m.split_edge(e, 0.5 * (m.point(a) + m.point(b)));
        const Index ha = m.find_halfedge(a, v), hb = m.find_halfedge(v, b);
        ASSERT_NE(ha, kNone);
        ASSERT_NE(hb, kNone);
        EXPECT_EQ(m.is_hard(HalfedgeMesh::edge(ha)), hard);
        EXPECT_EQ(m.is_hard(HalfedgeMesh::edge(hb)), hard);
        EXPECT_EQ(m.find_halfedge(a, b), kNone);
        ++splits;
      } else if (m.is_hard(e)) {
        continue;  // the remesher's policy, not the mesh's: hard edges are only split
      } else if (kind == 1) {
        if (m.is_flip_ok(e)) {
          m.flip_edge(e);
          ++flips;
        }
      } else {
        const Index h = HalfedgeMesh::halfedge(e, op % 2);
        if (m.is_collapse_ok(h)) {
          m.collapse_edge(h);
          ++collapses;
        }
      }
    }
    expect_consistent(m);
    if (round % 2) m.garbage_collection();
    const TriangleSurface s = export_surface(m);
    expect_closed_manifold(s, 1);
    const simready::TopologyStats st = simready::analyze_topology(s.triangles, s.points.size());
    EXPECT_EQ(st.euler_characteristic, 0);
  }
  EXPECT_GT(splits, 500u);
  EXPECT_GT(flips, 200u);
  EXPECT_GT(collapses, 200u);
  EXPECT_FALSE(m.hard_edges().empty());
}

TEST(HalfedgeMesh, CollapsesAndSplitsOnTheBoundary) {
  TriangleSurface s = uv_sphere(16, 8, true);
  HalfedgeMesh m(s.points, s.triangles);
  // Split every boundary edge, then collapse some boundary halfedges back.
  const Index ne = m.num_edges();
  for (Index e = 0; e < ne; ++e)
    if (m.is_boundary_edge(e)) {
      const Index h = HalfedgeMesh::halfedge(e, 0);
      m.split_edge(e, 0.5 * (m.point(m.from_vertex(h)) + m.point(m.to_vertex(h))));
    }
  expect_consistent(m);
  std::size_t collapsed = 0;
  for (Index h = 0; h < m.num_halfedges() && collapsed < 8; ++h)
    if (!m.is_removed_edge(HalfedgeMesh::edge(h)) && m.is_boundary_halfedge(h) && m.is_collapse_ok(h)) {
      m.collapse_edge(h);
      ++collapsed;
    }
  EXPECT_EQ(collapsed, 8u);
  expect_consistent(m);
  m.garbage_collection();
  expect_consistent(m);
  const TriangleSurface out = export_surface(m);
  const simready::TopologyStats st = simready::analyze_topology(out.triangles, out.points.size());
  EXPECT_EQ(st.boundary_loops, 1u);
  EXPECT_EQ(st.boundary_edges, 32u - 8u);
  EXPECT_EQ(st.non_manifold_vertices, 0u);
  EXPECT_EQ(st.genus, 0);
}

// --- Remesh -----------------------------------------------------------------------------------

TEST(Remesh, UniformSphereIsClosedWellShapedAndOnTheSphere) {
  const TriangleSurface in = icosphere(6);
  const double L = 0.08;
  RemeshStats stats;
  const TriangleSurface out = simready::remesh(in, uniform(L, project_sphere), &stats);
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  const double mean = mean_edge_length(out);
  EXPECT_NEAR(mean / L, 1.0, 0.1) << mean;
  for (const Vec3& p : out.points) EXPECT_NEAR(p.norm(), 1.0, 1e-9);
  EXPECT_EQ(stats.iterations, 10);
  EXPECT_GT(stats.splits, 0u);
  EXPECT_GT(stats.collapses, 0u);
  EXPECT_GT(stats.flips, 0u);
  EXPECT_GT(stats.seconds, 0.0);
  EXPECT_TRUE(out.hard_edges.empty());
}

TEST(Remesh, CoarseningKeepsTheSphereClosed) {
  const TriangleSurface in = icosphere(20);  // 8000 triangles, edges ~0.06
  const TriangleSurface out = simready::remesh(in, uniform(0.2, project_sphere));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  EXPECT_LT(out.triangles.size(), in.triangles.size() / 5);
  EXPECT_NEAR(mean_edge_length(out) / 0.2, 1.0, 0.1);
}

TEST(Remesh, UniformTorusKeepsGenusOne) {
  const double R = 1.0, r = 0.4;
  const TriangleSurface in = torus(R, r, 40, 16);
  const double L = 0.07;
  const TriangleSurface out = simready::remesh(in, uniform(L, [&](const Vec3& p) { return project_torus(p, R, r); }));
  expect_closed_manifold(out, 1);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  EXPECT_NEAR(mean_edge_length(out) / L, 1.0, 0.1);
  for (const Vec3& p : out.points) EXPECT_NEAR((p - project_torus(p, R, r)).norm(), 0.0, 1e-9);
}

TEST(Remesh, UvSpherePolesOfHighValenceAreRemeshed) {
  const TriangleSurface in = uv_sphere(48, 24);  // valence-48 poles and slivers near them
  const TriangleSurface out = simready::remesh(in, uniform(0.1, project_sphere));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
}

TEST(Remesh, MarchingTetrahedraSphereWithSliversBecomesWellShaped) {
  const TriangleSurface in = marching_tetrahedra_sphere(22, 1.0, 1.27);
  {
    expect_closed_manifold(in, 0);  // the input is valid but ugly:
    const AngleStats a = angle_stats(in);
    EXPECT_LT(a.min_degrees, 1.0);
    EXPECT_LT(a.fraction_at_least_25, 0.9);
    std::printf("    marching-tetrahedra input: min angle %.4f, %.3f%% >= 25 deg\n", a.min_degrees, 100 * a.fraction_at_least_25);
  }
  const TriangleSurface out = simready::remesh(in, uniform(0.08, project_sphere));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  for (const Vec3& p : out.points) EXPECT_NEAR(p.norm(), 1.0, 1e-9);
  EXPECT_NEAR(mean_edge_length(out) / 0.08, 1.0, 0.1);
}

TEST(Remesh, StrongRefinementOfACoarseFacetedInputStaysWellShaped) {
  // L twenty times below the input edges, projected onto the flat facets of the input itself.
  // Splitting in index order fans needles out of every long edge, which projection onto the
  // facets' creases then flattens (this case used to give 0-degree angles, self-intersections
  // and 25x too many triangles); longest-edge-first bisection does not.
  const TriangleSurface in = icosphere(2);  // 80 triangles, edges ~0.6
  const simready::ReferenceSurface ref(in.points, in.triangles);
  const double L = 0.03;
  const TriangleSurface out = simready::remesh(in, uniform(L, [&](const Vec3& x) { return ref.closest_point(x); }));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  double area = 0;
  for (const Triangle& t : in.triangles)
    area += 0.5 * (in.points[t[1]] - in.points[t[0]]).cross(in.points[t[2]] - in.points[t[0]]).norm();
  const double equilateral = area / (std::sqrt(3.0) / 4 * L * L);  // triangles of side L covering it
  // Every edge length within the 4/5 L .. 4/3 L band is a fixed point of the remesher (here a
  // regular 16x subdivision of the facets, edges 1.26 L, is reached): count and mean within it.
  EXPECT_GT(out.triangles.size(), 0.5 * equilateral);
  EXPECT_LT(out.triangles.size(), 1.6 * equilateral);
  EXPECT_GT(mean_edge_length(out), 0.8 * L);
  EXPECT_LT(mean_edge_length(out), 4.0 / 3.0 * L);
  for (const Vec3& p : out.points) EXPECT_LT((p - ref.closest_point(p)).norm(), 1e-12);
}

TEST(Remesh, TwoComponentsStayTwo) {
  TriangleSurface in = icosphere(4);
  const TriangleSurface b = icosphere(4);
  const Index offset = Index(in.points.size());
  for (const Vec3& p : b.points) in.points.push_back(p + Vec3(3, 0, 0));
  for (Triangle t : b.triangles) in.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const TriangleSurface out = simready::remesh(in, uniform(0.3, [](const Vec3& p) {
    const Vec3 c = p.x() > 1.5 ? Vec3(3, 0, 0) : Vec3::Zero();
    return Vec3(c + (p - c).normalized());
  }));
  expect_closed_manifold(out, 0, 2);
  expect_no_self_intersections(out);
}

TEST(Remesh, HardEquatorStaysOneClosedLoopOnZeroWithFixedVertices) {
  TriangleSurface in = uv_sphere(32, 16);
  // Ring 8 is the equator: points 1 + 7*32 .. 1 + 8*32 - 1, all with z exactly 0.
  const Index first = 1 + 7 * 32;
  std::vector<Vec3> equator;
  for (Index j = 0; j < 32; ++j) {
    ASSERT_EQ(in.points[first + j].z(), 0.0);
    equator.push_back(in.points[first + j]);
    in.hard_edges.emplace_back(first + j, first + (j + 1) % 32);
  }
  const double L = 0.06;  // the input equator edges are ~0.196: each is split in about three
  const TriangleSurface out = simready::remesh(in, uniform(L, project_sphere));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);

  // The hard edges are edges of the output and form a single closed loop.
  const auto edges = unique_edges(out.triangles);
  for (const auto& [a, b] : out.hard_edges)
    EXPECT_TRUE(std::binary_search(edges.begin(), edges.end(), std::make_pair(std::min(a, b), std::max(a, b))));
  const std::vector<int> hv = hard_valence(out);
  std::size_t loop_vertices = 0;
  for (std::size_t v = 0; v < hv.size(); ++v) {
    EXPECT_TRUE(hv[v] == 0 || hv[v] == 2);
    loop_vertices += hv[v] == 2;
  }
  EXPECT_EQ(loop_vertices, out.hard_edges.size());
  {  // walk it
    std::vector<std::vector<Index>> adj(out.points.size());
    for (const auto& [a, b] : out.hard_edges) adj[a].push_back(b), adj[b].push_back(a);
    const Index start = out.hard_edges.front().first;
    Index prev = kNone, cur = start;
    std::size_t steps = 0;
    do {
      const Index next = adj[cur][0] != prev ? adj[cur][0] : adj[cur][1];
      prev = cur;
      cur = next;
      ++steps;
    } while (cur != start && steps <= out.hard_edges.size());
    EXPECT_EQ(steps, out.hard_edges.size());
  }
  // Refined, not coarsened: every input edge split into pieces shorter than 4/3 L.
  EXPECT_GE(out.hard_edges.size(), 3u * 32u);
  for (const auto& [a, b] : out.hard_edges) EXPECT_LE((out.points[a] - out.points[b]).norm(), 4.0 / 3.0 * L + 1e-12);

  // Every hard vertex is on z = 0 and on the input polyline; the input equator points are all
  // still there, bit for bit.
  std::set<std::array<double, 3>> hard_positions;
  for (std::size_t v = 0; v < hv.size(); ++v) {
    if (!hv[v]) continue;
    const Vec3& p = out.points[v];
    EXPECT_EQ(p.z(), 0.0);
    double d = 1e9;
    for (Index j = 0; j < 32; ++j) d = std::min(d, distance_to_segment(p, equator[j], equator[(j + 1) % 32]));
    EXPECT_LT(d, 1e-15);
    hard_positions.insert({p.x(), p.y(), p.z()});
  }
  for (const Vec3& p : equator) EXPECT_TRUE(hard_positions.count({p.x(), p.y(), p.z()}));
  // Free vertices are on the sphere.
  for (std::size_t v = 0; v < hv.size(); ++v)
    if (!hv[v]) {
      EXPECT_NEAR(out.points[v].norm(), 1.0, 1e-9);
    }
  const AngleStats a = angle_stats(out);
  EXPECT_GE(a.min_degrees, 10.0);
  EXPECT_GE(a.fraction_at_least_25, 0.98);
}

TEST(Remesh, OpenHemisphereKeepsItsBoundaryExactly) {
  const TriangleSurface in = uv_sphere(32, 16, true);
  std::vector<Vec3> rim;
  for (Index j = 0; j < 32; ++j) rim.push_back(in.points[1 + 7 * 32 + j]);
  const TriangleSurface out = simready::remesh(in, uniform(0.07, project_sphere));
  const simready::TopologyStats t = simready::analyze_topology(out.triangles, out.points.size());
  EXPECT_EQ(t.boundary_loops, 1u);
  EXPECT_EQ(t.non_manifold_edges, 0u);
  EXPECT_EQ(t.non_manifold_vertices, 0u);
  EXPECT_EQ(t.components, 1u);
  EXPECT_EQ(t.genus, 0);
  EXPECT_EQ(out.hard_edges.size(), t.boundary_edges);  // boundary edges are the hard ones
  expect_no_self_intersections(out);

  const std::vector<int> hv = hard_valence(out);
  std::set<std::array<double, 3>> rim_out;
  for (std::size_t v = 0; v < hv.size(); ++v) {
    if (!hv[v]) continue;
    EXPECT_EQ(hv[v], 2);
    const Vec3& p = out.points[v];
    EXPECT_EQ(p.z(), 0.0);
    double d = 1e9;
    for (Index j = 0; j < 32; ++j) d = std::min(d, distance_to_segment(p, rim[j], rim[(j + 1) % 32]));
    EXPECT_LT(d, 1e-15);
    rim_out.insert({p.x(), p.y(), p.z()});
  }
  for (const Vec3& p : rim) EXPECT_TRUE(rim_out.count({p.x(), p.y(), p.z()}));
  for (std::size_t v = 0; v < hv.size(); ++v)
    if (!hv[v]) {
      EXPECT_NEAR(out.points[v].norm(), 1.0, 1e-9);
      EXPECT_GT(out.points[v].z(), 0.0);
    }
  const AngleStats a = angle_stats(out);
  EXPECT_GE(a.min_degrees, 10.0);
  EXPECT_GE(a.fraction_at_least_25, 0.98);
}

TEST(Remesh, BoxKeepsSharpEdgesAndCorners) {
  const TriangleSurface in = box(3);
  ASSERT_EQ(in.hard_edges.size(), 12u * 3u);
  const double L = 0.15;
  const TriangleSurface out = simready::remesh(in, uniform(L, project_box));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  // Every point on the box surface; every triangle inside one face (none cut a sharp edge).
  for (const Vec3& p : out.points) EXPECT_EQ(p.cwiseAbs().maxCoeff(), 1.0);
  for (const Triangle& t : out.triangles) {
    bool in_one_face = false;
    for (int a = 0; a < 3; ++a)
      in_one_face |= std::abs(out.points[t[0]][a]) == 1.0 && out.points[t[0]][a] == out.points[t[1]][a] &&
                     out.points[t[0]][a] == out.points[t[2]][a];
    EXPECT_TRUE(in_one_face);
  }
  // The 8 corners survive, with hard valence 3; all other hard vertices have 2.
  const std::vector<int> hv = hard_valence(out);
  int corners = 0;
  for (std::size_t v = 0; v < hv.size(); ++v) {
    if (!hv[v]) continue;
    const Vec3 p = out.points[v].cwiseAbs();
    const int at_bound = (p.x() == 1.0) + (p.y() == 1.0) + (p.z() == 1.0);
    EXPECT_GE(at_bound, 2);
    if (at_bound == 3) {
      ++corners;
      EXPECT_EQ(hv[v], 3);
    } else {
      EXPECT_EQ(hv[v], 2);
    }
  }
  EXPECT_EQ(corners, 8);
  EXPECT_GE(out.hard_edges.size(), 12u * 10u);  // each edge of length 2 in pieces <= 4/3 L
  const AngleStats a = angle_stats(out);
  EXPECT_GE(a.min_degrees, 10.0);
  EXPECT_GE(a.fraction_at_least_25, 0.98);
  std::printf("    box: %zu triangles, min angle %.2f, %.3f%% >= 25\n", out.triangles.size(), a.min_degrees,
              100 * a.fraction_at_least_25);
  EXPECT_NEAR(mean_edge_length(out) / L, 1.0, 0.1);
}

TEST(Remesh, AdaptiveEllipsoidFollowsCurvatureWithinTheGradation) {
  const Vec3 axes(1.6, 1.0, 0.6);
  TriangleSurface fine = icosphere(24);
  for (Vec3& p : fine.points) p = p.cwiseProduct(axes);
  const double tol = 0.002, min_l = 0.02, max_l = 0.3, g = 0.3;
  const std::vector<double> sizing = simready::curvature_sizing(fine.points, fine.triangles, tol, min_l, max_l, g);
  const simready::ReferenceSurface ref(fine.points, fine.triangles);
  RemeshOptions o;
  o.target_edge_length = [&](const Vec3& x) { return ref.interpolate(sizing, x); };
  o.project = [&](const Vec3& x) { return ref.closest_point(x); };
  TriangleSurface coarse = icosphere(8);
  for (Vec3& p : coarse.points) p = p.cwiseProduct(axes);
  const TriangleSurface out = simready::remesh(coarse, o);
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  const AngleStats a = angle_stats(out);
  EXPECT_GE(a.min_degrees, 10.0);
  EXPECT_GE(a.fraction_at_least_25, 0.97);
  std::printf("    adaptive ellipsoid: %zu triangles, min angle %.2f, %.3f%% >= 25\n", out.triangles.size(),
              a.min_degrees, 100 * a.fraction_at_least_25);

  // Edge lengths follow 1 / curvature (rank correlation), and sit near the target.
  std::vector<double> lengths, inverse_k;
  std::size_t near_target = 0;
  const auto edges = unique_edges(out.triangles);
  for (const auto& [u, v] : edges) {
    const Vec3 mid = ref.closest_point(0.5 * (out.points[u] + out.points[v]));
    const double l = (out.points[u] - out.points[v]).norm();
    lengths.push_back(l);
    inverse_k.push_back(1 / ellipsoid_kmax(mid, axes));
    const double target = 0.5 * (o.target_edge_length(out.points[u]) + o.target_edge_length(out.points[v]));
    near_target += l > 0.5 * target && l < 1.5 * target;
  }
  const double rho = rank_correlation(lengths, inverse_k);
  std::printf("    rank correlation(edge length, 1/kmax) = %.3f\n", rho);
  EXPECT_GT(rho, 0.8);
  EXPECT_GT(double(near_target) / edges.size(), 0.95);
  // The shortest edges are where the curvature is largest (the tips of the long axis).
  double longest = 0, shortest = 1e9;
  for (double l : lengths) longest = std::max(longest, l), shortest = std::min(shortest, l);
  EXPECT_GT(longest / shortest, 3.0);

  // The target field at the output vertices obeys the gradation bound along output edges (up to
  // the difference between chords and the reference's edge paths).
  std::vector<double> at(out.points.size());
  for (std::size_t v = 0; v < at.size(); ++v) at[v] = o.target_edge_length(out.points[v]);
  std::size_t violations = 0;
  for (const auto& [u, v] : edges)
    violations += std::abs(at[u] - at[v]) > 1.1 * g * (out.points[u] - out.points[v]).norm() + 1e-9;
  EXPECT_EQ(violations, 0u);
  for (const Vec3& p : out.points) EXPECT_LT((p - ref.closest_point(p)).norm(), 1e-9);
}

TEST(Remesh, WithoutProjectionOrRelaxationStillValid) {
  const TriangleSurface in = icosphere(5);
  RemeshOptions o = uniform(0.12, nullptr);
  o.relax = false;
  o.iterations = 3;
  const TriangleSurface out = simready::remesh(in, o);
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
}

TEST(Remesh, RejectsBadOptionsAndInput) {
  const TriangleSurface in = icosphere(2);
  RemeshOptions none;
  EXPECT_THROW(simready::remesh(in, none), std::invalid_argument);
  EXPECT_THROW(simready::remesh(in, uniform(-1.0, nullptr)), std::invalid_argument);
  EXPECT_THROW(simready::remesh(in, uniform(std::nan(""), nullptr)), std::invalid_argument);
  TriangleSurface bad_hard = in;
  bad_hard.hard_edges.emplace_back(0, 0);
  EXPECT_THROW(simready::remesh(bad_hard, uniform(0.3, nullptr)), std::invalid_argument);
  TriangleSurface non_manifold = in;
  non_manifold.triangles.push_back(in.triangles[0]);
  EXPECT_THROW(simready::remesh(non_manifold, uniform(0.3, nullptr)), std::invalid_argument);
}

// --- Repair of the triangles the iterations and the cleanup leave bad -------------------------

namespace {

/// Replaces interior vertex v (valence >= 3) by a tiny triangle of three vertices \p size apart,
/// each taking a third of v's fan, joined to the fan by three needles: the cluster of nearly
/// coincident vertices marching cubes leaves where the surface passes through a grid corner (and
/// the configuration a real femur isosurface kept through the whole remesh: every collapse of a
/// tiny edge leaves the other needles degenerate, every flip or move keeps one, so each was refused).
void blow_up_vertex(TriangleSurface& s, Index v, double size) {
  // v's neighbours in counter-clockwise order, from its triangles (v, a, b).
  std::map<Index, Index> next;
  std::vector<std::size_t> fan;
  for (std::size_t t = 0; t < s.triangles.size(); ++t)
    for (int i = 0; i < 3; ++i)
      if (s.triangles[t][i] == v) {
        next[s.triangles[t][(i + 1) % 3]] = s.triangles[t][(i + 2) % 3];
        fan.push_back(t);
      }
  ASSERT_GE(next.size(), 3u);
  std::vector<Index> ring{next.begin()->first};
  while (ring.size() < next.size()) ring.push_back(next.at(ring.back()));
  for (auto it = fan.rbegin(); it != fan.rend(); ++it) s.triangles.erase(s.triangles.begin() + std::ptrdiff_t(*it));
  const std::size_t k = ring.size();
  const std::size_t cut[4] = {0, k / 3, 2 * k / 3, k};  // sector j: ring[cut[j]] .. ring[cut[j + 1]]
  Index p[3];
  for (int j = 0; j < 3; ++j) {
    Vec3 towards = Vec3::Zero();
    for (std::size_t i = cut[j]; i <= cut[j + 1]; ++i) towards += s.points[ring[i % k]];
    towards = towards / double(cut[j + 1] - cut[j] + 1) - s.points[v];
    p[j] = Index(s.points.size());
    s.points.push_back(s.points[v] + size * towards.normalized());
  }
  for (int j = 0; j < 3; ++j) {
    for (std::size_t i = cut[j]; i < cut[j + 1]; ++i) s.triangles.push_back({p[j], ring[i], ring[(i + 1) % k]});
    s.triangles.push_back({p[j], ring[cut[j + 1] % k], p[(j + 1) % 3]});  // the needle between sectors
  }
  s.triangles.push_back({p[0], p[1], p[2]});
  // v is now unreferenced: move the last point into its slot.
  const Index last = Index(s.points.size() - 1);
  s.points[v] = s.points[last];
  s.points.pop_back();
  for (Triangle& t : s.triangles)
    for (Index& c : t)
      if (c == last) c = v;
}

}  // namespace

TEST(RemeshRepair, ClustersOfNearlyCoincidentVerticesAreCollapsed) {
  // Reproduces the femur's 0.007-degree needles: at L equal to the mesh's own edges nothing is
  // long or short except the tiny edges, whose collapses used to be refused for leaving the
  // cluster's other needles degenerate.
  TriangleSurface in = icosphere(8);
  const double L = mean_edge_length(in);
  for (Index v : {Index(100), Index(250), Index(400), Index(555)}) blow_up_vertex(in, v, 1e-6);
  for (Vec3& p : in.points) p.normalize();
  expect_closed_manifold(in, 0);
  ASSERT_LT(angle_stats(in).min_degrees, 0.01);
  const TriangleSurface out = simready::remesh(in, uniform(L, project_sphere));
  expect_closed_manifold(out, 0);
  expect_no_self_intersections(out);
  expect_good_angles(out);
  for (const Vec3& p : out.points) EXPECT_NEAR(p.norm(), 1.0, 1e-9);
}

TEST(RemeshRepair, CrumpledFoldOfTheMakehumanBodyIsRepaired) {
  // The neighbourhood (three rings) of the two bad triangles (2.4 and 8.4 degrees) the default
  // conversion of makehuman_body_only_EXTRACTED.obj left between two toes: a fold whose
  // neighbouring normals are up to 154 degrees apart, at the remesher's output state. The
  // cleanup cannot fix them (its flips and collapses turn triangles too much or break the link
  // condition, its tangential relaxation has no meaningful tangent plane there); the repair's
  // moves towards the neighbours' average can. Projected onto the patch itself, whose open
  // boundary stays fixed.
  TriangleSurface in;
  in.points = {
      {2.1131761123826558, -8.1157991995700449, 1.4700872427258951},
      {2.086422390401844, -8.1451055977166398, 1.404214823302173},
      {2.1498509652784281, -8.1215414795904071, 1.4095856157505529},
      {2.0433407125049126, -8.0922661139329826, 1.4558375119957465},
      {2.1316784121839683, -8.0960971557456389, 1.523991307349484},
      {2.0718970724738424, -8.0764622037431799, 1.5084659429560532},
      {2.0947416912695318, -8.0609896491111481, 1.5670872071021735},
      {2.1581518023797699, -7.8763463591989673, 1.4782762674065351},
      {2.1241801825526192, -7.872889957345472, 1.5275265522601218},
      {2.1708214853431116, -7.8780514395941514, 1.5381440541858395},
      {2.2104618680734363, -8.1272736745543224, 1.3682128932902573},
      {2.2029924211424565, -8.0761427676881645, 1.4211518543265023},
      {2.1417043613415396, -8.1441933719517632, 1.3433507397423519},
      {2.1747303014776236, -8.0974118302126019, 1.4771744743015969},
      {2.184652290156218, -8.0702040000634518, 1.5322543936888795},
      {2.2029549503390133, -8.0428579485628831, 1.4811115187268364},
      {2.2023025472502371, -7.9022447163175027, 1.4285809773369698},
      {2.1949089618659876, -7.9243153012801848, 1.4862607824056076},
      {2.2201902922723837, -7.9564964998449925, 1.4541614422732811},
      {2.1463642245128334, -7.8602405594954536, 1.4159657051980832},
      {2.0989482021966839, -7.8766646195254308, 1.469710837824407},
      {2.2054016611148861, -7.9247435362736178, 1.5318075006644389},
      {2.2107304146264122, -8.1574614276689665, 1.2877060322100395},
      {2.2573085506299222, -8.1118026458180026, 1.4118424264715708},
      {2.2481950761868696, -8.0690949495695463, 1.4645402246564414},
      {2.2215082094303842, -8.0151911539426361, 1.4861887524793205},
      {2.2517007472466091, -8.0618597021025948, 1.5124798758194582},
      {2.3065986020619089, -8.1042031683326368, 1.4747850089607069},
      {2.2807122718042341, -8.087580627410647, 1.5535679825197346},
      {2.2052578246167256, -7.990298416872827, 1.4831179258082985},
      {2.26491241229688, -7.9215497089731048, 1.457162207105174},
      {2.265594160056585, -7.8918652122444284, 1.3989870399296498},
      {2.2723190453659274, -7.9195481792470739, 1.5121580256879561},
      {2.2518527790334564, -7.9543230280884067, 1.4960226107972443},
      {2.2089363062452092, -7.8596604743885035, 1.351322135157514},
      {2.283557313162667, -8.148961883038762, 1.3333966525427396},
      {2.2832419091997433, -8.1372700535122711, 1.2370912573122046},
      {2.3450344198820123, -8.0859720234958612, 1.5375990701804441},
      {2.3301740358332328, -7.8982675797141821, 1.4680950449017274},
      {2.3007226541469099, -7.8907648510037092, 1.5352406955209612},
      {2.3433581076168917, -8.115089541581284, 1.379429881815927},
      {2.3552081725631271, -8.1431390657544824, 1.2818242175534131},
      {2.42143126863402, -8.1449802825871611, 1.3274875778741366},
      {2.378606651967567, -8.0872271630647727, 1.4578837590479892},
      {2.4082928735095499, -8.0985230660357956, 1.5286301024039028},
      {2.3649816240659565, -7.9394750186130674, 1.4746066121410273},
      {2.3474165950973553, -7.9151971771631198, 1.3919632626884515},
      {2.3632912882210975, -7.9203612967001273, 1.5275741911020972},
      {2.4212160575971056, -8.1095112840230641, 1.3948261562790916},
      {2.4309650182528917, -8.1092377276749055, 1.456850969322409},
      {2.1619701223461996, -8.0854101709076858, 1.5800934789123415},
      {2.1179774980491368, -8.0888693265676697, 1.6342894286853213},
      {2.1394546601756477, -7.863434099534536, 1.592285156012571},
      {2.1995895691572946, -8.074549824401327, 1.6381607696108567},
      {2.2263685867059202, -8.0491034653168683, 1.5774050895599427},
      {2.2104138416514507, -7.9063047656246743, 1.5918572872719539},
      {2.2632888464578071, -8.0900060947048775, 1.6211228928957311},
      {2.2663220356766902, -7.9207444728432428, 1.5831235670427388},
      {2.1740087444651763, -7.8820399801673098, 1.649711422568956},
      {2.2139971391257696, -7.9312658624678587, 1.6551404549385871},
      {2.3298103967455446, -8.1082758533978225, 1.5953938381753479},
      {2.2916387574118211, -7.9212450216797121, 1.6528047901858871},
      {2.4092105523884486, -8.0839409732363556, 1.6009430182672304},
      {2.3420354684915776, -7.9021639368980479, 1.5968629076580489},
      {2.2974882646473178, -7.8745580107581592, 1.3260966019225746}};
  in.triangles = {
      {0, 1, 2}, {0, 3, 1}, {4, 5, 0}, {0, 5, 3}, {6, 5, 4}, {7, 8, 9}, {2, 10, 11}, {10, 2, 12}, {13, 2, 11},
      {13, 0, 2}, {13, 14, 4}, {11, 15, 13}, {15, 14, 13}, {16, 17, 18}, {19, 7, 16}, {16, 7, 17},
      {20, 7, 19}, {7, 9, 17}, {17, 9, 21}, {8, 7, 20}, {12, 22, 10}, {23, 24, 11}, {24, 15, 11},
      {25, 26, 15}, {26, 27, 28}, {24, 29, 15}, {16, 30, 31}, {30, 16, 18}, {32, 30, 33}, {33, 30, 18},
      {21, 32, 33}, {34, 16, 31}, {19, 16, 34}, {35, 22, 36}, {35, 10, 22}, {35, 23, 10}, {23, 11, 10},
      {24, 23, 27}, {37, 28, 27}, {31, 30, 38}, {38, 32, 39}, {40, 41, 42}, {41, 35, 36}, {41, 40, 35},
      {23, 35, 40}, {43, 27, 40}, {40, 27, 23}, {44, 37, 43}, {43, 37, 27}, {38, 45, 46}, {39, 47, 38},
      {38, 47, 45}, {48, 40, 42}, {43, 48, 49}, {48, 43, 40}, {49, 44, 43}, {50, 6, 4}, {51, 6, 50},
      {52, 9, 8}, {14, 50, 4}, {53, 51, 50}, {26, 14, 15}, {14, 54, 50}, {54, 53, 50}, {9, 55, 21},
      {9, 52, 55}, {54, 28, 56}, {14, 26, 54}, {53, 54, 56}, {55, 57, 21}, {21, 57, 32}, {58, 59, 55},
      {55, 59, 57}, {60, 28, 37}, {28, 60, 56}, {57, 39, 32}, {59, 61, 57}, {62, 37, 44}, {62, 60, 37},
      {57, 63, 39}, {39, 63, 47}, {61, 63, 57}, {0, 13, 4}, {29, 17, 33}, {33, 17, 21}, {32, 38, 30},
      {31, 64, 34}, {1, 12, 2}, {64, 31, 46}, {46, 31, 38}, {52, 58, 55}, {17, 29, 18}, {29, 24, 25},
      {25, 18, 29}, {18, 25, 33}, {26, 25, 24}, {54, 26, 28}, {27, 26, 24}, {33, 15, 29}, {15, 33, 25},};
  const double L = 0.06507;  // the sizing field there
  ASSERT_LT(angle_stats(in).min_degrees, 3.0);
  ASSERT_TRUE(simready::intersecting_triangle_pairs(in.points, in.triangles).empty());
  const simready::TopologyStats before = simready::analyze_topology(in.triangles, in.points.size());
  const simready::ReferenceSurface ref(in.points, in.triangles);
  for (int iterations : {0, 3}) {
    SCOPED_TRACE(iterations);
    RemeshOptions o = uniform(L, [&](const Vec3& x) { return ref.closest_point(x); });
    o.iterations = iterations;
    const TriangleSurface out = simready::remesh(in, o);
    const simready::TopologyStats t = simready::analyze_topology(out.triangles, out.points.size());
    EXPECT_EQ(t.boundary_loops, before.boundary_loops);
    EXPECT_EQ(t.components, before.components);
    EXPECT_EQ(t.non_manifold_edges + t.non_manifold_vertices + t.inconsistent_edges, 0u);
    EXPECT_EQ(t.genus, before.genus);
    expect_no_self_intersections(out);
    const AngleStats a = angle_stats(out);
    EXPECT_GE(a.min_degrees, 10.0);
    std::printf("    crumpled fold: min angle %.2f deg\n", a.min_degrees);
    for (const Vec3& p : out.points) EXPECT_LT((p - ref.closest_point(p)).norm(), 1e-9);
  }
}

// --- Real models (skipped when ../shared/data is absent) ----------------------------------------

namespace {

TriangleSurface read_surface(const std::string& path) {
  simready::Mesh mesh = simready::triangulate(simready::io::read_mesh(path));
  simready::weld_points(mesh);
  return {mesh.points, simready::mesh_triangles(mesh), {}};
}

/// Uniform remeshing at factor x the input's mean edge length, projected onto the input.
TriangleSurface remesh_onto_itself(const TriangleSurface& in, double factor) {
  const simready::ReferenceSurface ref(in.points, in.triangles);
  return simready::remesh(in, uniform(factor * mean_edge_length(in), [&](const Vec3& x) { return ref.closest_point(x); }));
}

}  // namespace

TEST(RemeshRealModels, CrumpledFemurKeepsGenusTwoAndGainsNoSelfIntersections) {
  // The femur has a crumpled spot (neighbouring normals 120 degrees apart, features far below
  // L) where collapses and flips that pass every per-triangle normal test still fold the surface
  // through itself (18 and 10 intersecting pairs at factors 1 and 2 without the exact local
  // check, which refuses them).
  SIMREADY_REQUIRE_MODEL(path, "anatomical_nouv/cgal_femur.off");
  const TriangleSurface in = read_surface(path);
  ASSERT_TRUE(simready::intersecting_triangle_pairs(in.points, in.triangles).empty());
  for (double factor : {0.5, 1.0, 2.0}) {
    SCOPED_TRACE(factor);
    const TriangleSurface out = remesh_onto_itself(in, factor);
    expect_closed_manifold(out, 2);
    expect_no_self_intersections(out);
    EXPECT_GE(angle_stats(out).fraction_at_least_25, 0.99);  // the crumpled spot keeps a few bad ones
  }
}

TEST(RemeshRealModels, SpotAndBobBecomeTetGenReady) {
  for (const auto& [relative, genus] : {std::pair<const char*, long>{"classic_uv/spot_triangulated.obj", 0},
                                        std::pair<const char*, long>{"classic_uv/bob_tri.obj", 1}}) {
    SIMREADY_REQUIRE_MODEL(path, relative);
    SCOPED_TRACE(path);
    const TriangleSurface in = read_surface(path);
    for (double factor : {0.5, 1.0, 2.0}) {
      SCOPED_TRACE(factor);
      const TriangleSurface out = remesh_onto_itself(in, factor);
      expect_closed_manifold(out, genus);
      expect_no_self_intersections(out);
      expect_good_angles(out);
    }
  }
}

// --- ReferenceSurface ---------------------------------------------------------------------------

TEST(RemeshReferenceSurface, ClosestPointMatchesBruteForce) {
  const TriangleSurface s = torus(1.0, 0.3, 30, 12);
  const simready::ReferenceSurface ref(s.points, s.triangles);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int q = 0; q < 300; ++q) {
    const Vec3 x(u(rng), u(rng), 0.5 * u(rng));
    const auto hit = ref.closest(x);
    // Independent brute force: the foot on the plane when inside, else the nearest edge point.
    double best = 1e300;
    for (const Triangle& t : s.triangles) {
      const Vec3 &a = s.points[t[0]], &b = s.points[t[1]], &c = s.points[t[2]];
      const Vec3 n = (b - a).cross(c - a).normalized();
      const Vec3 foot = x - n * n.dot(x - a);
      const bool inside = (b - a).cross(foot - a).dot(n) >= 0 && (c - b).cross(foot - b).dot(n) >= 0 &&
                          (a - c).cross(foot - c).dot(n) >= 0;
      double d = inside ? (foot - x).norm() : 1e300;
      d = std::min({d, distance_to_segment(x, a, b), distance_to_segment(x, b, c), distance_to_segment(x, c, a)});
      best = std::min(best, d);
    }
    const double d = (hit.point - x).norm();
    EXPECT_NEAR(d, best, 1e-12);
    const Triangle& t = s.triangles[hit.triangle];
    const Vec3 p = hit.barycentric[0] * s.points[t[0]] + hit.barycentric[1] * s.points[t[1]] + hit.barycentric[2] * s.points[t[2]];
    EXPECT_NEAR((p - hit.point).norm(), 0.0, 1e-12);
    EXPECT_NEAR(hit.barycentric.sum(), 1.0, 1e-12);
    EXPECT_GE(hit.barycentric.minCoeff(), -1e-12);
  }
}

// --- Sizing -------------------------------------------------------------------------------------

TEST(Sizing, SphereCurvatureIsOneOverRadius) {
  const TriangleSurface s = icosphere(12, 2.0);
  const std::vector<double> k = simready::max_principal_curvature(s.points, s.triangles);
  for (double kv : k) EXPECT_NEAR(kv, 0.5, 0.5 * 0.03);
}

TEST(Sizing, TorusCurvatureMatchesTheTube) {
  const double R = 1.0, r = 0.3;
  const TriangleSurface s = torus(R, r, 96, 32);
  const std::vector<double> k = simready::max_principal_curvature(s.points, s.triangles);
  for (double kv : k) EXPECT_NEAR(kv, 1 / r, 0.05 / r);  // kmax is the tube's 1/r everywhere
}

TEST(Sizing, EllipsoidCurvatureMatchesTheClosedForm) {
  const Vec3 axes(1.6, 1.0, 0.6);
  TriangleSurface s = icosphere(24);
  for (Vec3& p : s.points) p = p.cwiseProduct(axes);
  const std::vector<double> k = simready::max_principal_curvature(s.points, s.triangles);
  std::vector<double> rel;
  for (std::size_t v = 0; v < k.size(); ++v) rel.push_back(std::abs(k[v] / ellipsoid_kmax(s.points[v], axes) - 1));
  std::sort(rel.begin(), rel.end());
  EXPECT_LT(rel[rel.size() / 2], 0.03);
  EXPECT_LT(rel[rel.size() * 95 / 100], 0.08);
  EXPECT_LT(rel.back(), 0.2);
}

TEST(Sizing, MarchingTetrahedraCurvatureIsRobust) {
  const TriangleSurface s = marching_tetrahedra_sphere(30, 1.0, 1.27);
  const std::vector<double> k = simready::max_principal_curvature(s.points, s.triangles);
  std::vector<double> rel;
  for (double kv : k) rel.push_back(std::abs(kv - 1.0));
  std::sort(rel.begin(), rel.end());
  std::printf("    MT sphere kmax error: median %.3f, 95%% %.3f, max %.3f\n", rel[rel.size() / 2],
              rel[rel.size() * 95 / 100], rel.back());
  EXPECT_LT(rel[rel.size() / 2], 0.1);
  EXPECT_LT(rel[rel.size() * 95 / 100], 0.3);
  EXPECT_LT(rel.back(), 1.0);
}

TEST(Sizing, EdgeLengthFormulaAndClamping) {
  // Chord of a circle of radius 1/k at sagitta tol: L = sqrt(6 tol / k - 3 tol^2).
  EXPECT_NEAR(simready::curvature_edge_length(1.0, 0.01, 1e-3, 10.0), std::sqrt(0.06 - 3e-4), 1e-15);
  EXPECT_EQ(simready::curvature_edge_length(0.0, 0.01, 0.1, 2.0), 2.0);
  EXPECT_EQ(simready::curvature_edge_length(1e-9, 0.01, 0.1, 2.0), 2.0);
  EXPECT_EQ(simready::curvature_edge_length(1e3, 0.01, 0.1, 2.0), 0.1);
  EXPECT_EQ(simready::curvature_edge_length(250.0, 0.01, 0.1, 2.0), 0.1);  // radius below tol / 2
}

TEST(Sizing, GradationLimitIsTheLargestFieldWithinTheBound) {
  const TriangleSurface s = icosphere(8);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.01, 1.0);
  std::vector<double> field(s.points.size());
  for (double& f : field) f = u(rng);
  const double g = 0.25;
  const std::vector<double> out = simready::limit_gradation(s.points, s.triangles, field, g);
  const auto edges = unique_edges(s.triangles);
  std::vector<std::vector<std::pair<Index, double>>> adj(s.points.size());
  for (const auto& [a, b] : edges) {
    const double d = (s.points[a] - s.points[b]).norm();
    EXPECT_LE(out[a], out[b] + g * d + 1e-12);
    EXPECT_LE(out[b], out[a] + g * d + 1e-12);
    adj[a].push_back({b, d});
    adj[b].push_back({a, d});
  }
  // Maximal: every value is its own input or is held down by a neighbour at exactly the bound.
  for (std::size_t v = 0; v < out.size(); ++v) {
    EXPECT_LE(out[v], field[v]);
    if (out[v] == field[v]) continue;
    bool tight = false;
    for (const auto& [w, d] : adj[v]) tight |= std::abs(out[v] - (out[w] + g * d)) < 1e-12;
    EXPECT_TRUE(tight);
  }
  EXPECT_THROW(simready::limit_gradation(s.points, s.triangles, field, -1.0), std::invalid_argument);
  EXPECT_THROW(simready::limit_gradation(s.points, s.triangles, {1.0}, 0.1), std::invalid_argument);
  const simready::ReferenceSurface ref(s.points, s.triangles);
  EXPECT_THROW(ref.interpolate({1.0, 2.0}, Vec3::Zero()), std::invalid_argument);
}

TEST(Sizing, CurvatureSizingOnATorusIsBoundedAndGraded) {
  const TriangleSurface s = torus(1.0, 0.3, 96, 32);
  const double tol = 1e-3;
  const std::vector<double> L = simready::curvature_sizing(s.points, s.triangles, tol, 0.01, 0.5, 0.2);
  const double expected = std::sqrt(6 * tol * 0.3 - 3 * tol * tol);  // kmax = 1/r everywhere
  for (double l : L) EXPECT_NEAR(l, expected, 0.05 * expected);
  EXPECT_THROW(simready::curvature_sizing(s.points, s.triangles, 0.0, 0.01, 0.5, 0.2), std::invalid_argument);
  EXPECT_THROW(simready::curvature_sizing(s.points, s.triangles, tol, 0.5, 0.01, 0.2), std::invalid_argument);
}
