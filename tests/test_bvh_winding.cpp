// TriangleBVH against brute force, and the fast winding number against the exact one, on meshes
// built here whose answers are known by construction (spheres: 1 inside, 0 outside).
#include "simready/io/read_mesh.hpp"
#include "simready/mesh/topology.hpp"
#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/sdf/winding_number.hpp"
#include "shapes.hpp"
#include "test_support.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <memory>
#include <random>

using simready::FastWindingNumber;
using simready::Index;
using simready::Triangle;
using simready::TriangleBVH;
using simready::Vec3;

namespace {

using Soup = simready::test::Shape;
using simready::test::icosphere;

/// Random triangles of mixed sizes in the unit cube, a few of them degenerate on purpose.
Soup random_soup(std::size_t count, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0, 1), size(0.001, 0.2);
  Soup s;
  for (std::size_t t = 0; t < count; ++t) {
    const Vec3 base(unit(rng), unit(rng), unit(rng));
    const double h = size(rng);
    const Index first = static_cast<Index>(s.points.size());
    s.points.push_back(base);
    s.points.push_back(base + h * Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5));
    switch (t % 17) {
      case 0: s.points.push_back(s.points[first]); break;                                    // two corners coincide
      case 1: s.points.push_back(s.points[first] + 0.7 * (s.points[first + 1] - base)); break;  // collinear
      default: s.points.push_back(base + h * Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5));
    }
    s.triangles.push_back({first, first + 1, first + 2});
  }
  return s;
}

Vec3 random_point(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  return Vec3(u(rng), u(rng), u(rng));
}

/// A random point at distance in [r0, r1] from the origin.
Vec3 random_point_in_shell(std::mt19937& rng, double r0, double r1) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> u(r0, r1);
  return u(rng) * Vec3(normal(rng), normal(rng), normal(rng)).normalized();
}

double brute_force_squared_distance(const Soup& s, const Vec3& q, Index* argmin = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t t = 0; t < s.triangles.size(); ++t) {
    const auto& tri = s.triangles[t];
    const Vec3 p = simready::closest_point_on_triangle(q, s.points[tri[0]], s.points[tri[1]], s.points[tri[2]]);
    const double d2 = (p - q).squaredNorm();
    if (d2 < best) {
      best = d2;
      if (argmin) *argmin = static_cast<Index>(t);
    }
  }
  return best;
}

/// The hit is self-consistent: its point is its barycentric combination and at its distance.
void expect_consistent_hit(const Soup& s, const Vec3& q, const TriangleBVH::Hit& hit) {
  ASSERT_LT(hit.triangle, s.triangles.size());
  const auto& t = s.triangles[hit.triangle];
  const Vec3 from_bary = hit.barycentric[0] * s.points[t[0]] + hit.barycentric[1] * s.points[t[1]] +
                         hit.barycentric[2] * s.points[t[2]];
  EXPECT_LT((from_bary - hit.point).norm(), 1e-12 * (1 + s.points[t[0]].norm()));
  EXPECT_GE(hit.barycentric.minCoeff(), 0.0);
  EXPECT_NEAR(hit.barycentric.sum(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ((hit.point - q).squaredNorm(), hit.squared_distance);
}

void expect_matches_brute_force(const Soup& s, const std::vector<Vec3>& queries) {
  const TriangleBVH bvh(s.points, s.triangles);
  for (const Vec3& q : queries) {
    const TriangleBVH::Hit hit = bvh.closest_point(q);
    const double expected = brute_force_squared_distance(s, q);
    ASSERT_NEAR(hit.squared_distance, expected, 1e-12 * expected + 1e-300) << "query " << q.transpose();
    expect_consistent_hit(s, q, hit);
  }
}

/// What the second-order expansion at the default beta = 2 guarantees on these spheres (measured
/// ~2e-3: the truncation errors of the nodes around a query inside a sphere all share a sign).
constexpr double kFastTolerance = 5e-3;

Soup flipped(Soup s) {
  for (Triangle& t : s.triangles) std::swap(t[1], t[2]);
  return s;
}

Soup combined(const Soup& a, const Soup& b) {
  Soup s = a;
  const Index offset = static_cast<Index>(s.points.size());
  s.points.insert(s.points.end(), b.points.begin(), b.points.end());
  for (Triangle t : b.triangles) s.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  return s;
}

// ---------------------------------------------------------------------------------------------
// Closest point on one triangle

TEST(TriangleBvh, ClosestPointOnTriangleBeatsDenseSampling) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 a = random_point(rng, -1, 1), b = random_point(rng, -1, 1), c = random_point(rng, -1, 1);
    const Vec3 q = random_point(rng, -2, 2);
    Vec3 bary;
    const Vec3 p = simready::closest_point_on_triangle(q, a, b, c, &bary);
    EXPECT_LT((bary[0] * a + bary[1] * b + bary[2] * c - p).norm(), 1e-12);
    EXPECT_GE(bary.minCoeff(), 0.0);
    const double d = (p - q).norm();
    // No sample of the triangle may be closer than the answer; the best sample is near it.
    double sampled = std::numeric_limits<double>::infinity();
    const int n = 60;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const double u = double(i) / n, v = double(j) / n;
        sampled = std::min(sampled, ((1 - u - v) * a + u * b + v * c - q).norm());
      }
    EXPECT_LE(d, sampled + 1e-12);
    EXPECT_LT(sampled - d, 0.05);
  }
}

TEST(TriangleBvh, ClosestPointOnDegenerateTriangleIsOnItsSegment) {
  const Vec3 a(0, 0, 0), b(2, 0, 0), q(1, 1, 0), beyond(3, 1, 0);
  Vec3 bary;
  // Collinear: c between a and b, then beyond b.
  EXPECT_NEAR((simready::closest_point_on_triangle(q, a, b, Vec3(1, 0, 0), &bary) - Vec3(1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((simready::closest_point_on_triangle(beyond, a, b, Vec3(4, 0, 0), &bary) - Vec3(3, 0, 0)).norm(), 0,
              1e-15);
  EXPECT_TRUE(bary.allFinite());
  // Two corners coincide: the segment a-b.
  EXPECT_NEAR((simready::closest_point_on_triangle(q, a, b, b, &bary) - Vec3(1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR(bary.sum(), 1.0, 1e-15);
  // All three coincide: the point.
  EXPECT_EQ(simready::closest_point_on_triangle(q, a, a, a, &bary), a);
  EXPECT_TRUE(bary.allFinite());
  // A sliver seen from above its interior: the answer is in the face, not on an edge.
  const Vec3 s0(0, 0, 0), s1(1, 0, 0), s2(0.5, 1e-7, 0), above(0.5, 0.5e-7, 1);
  // (An edge would answer (0.5, 0, 0), 5e-8 away; the region tests on a sliver lose some digits.)
  EXPECT_LT((simready::closest_point_on_triangle(above, s0, s1, s2) - Vec3(0.5, 0.5e-7, 0)).norm(), 1e-9);
}

// ---------------------------------------------------------------------------------------------
// TriangleBVH

TEST(TriangleBvh, ClosestPointMatchesBruteForceOnIcosphere) {
  const Soup sphere = icosphere(4);  // 5120 triangles
  std::mt19937 rng(2);
  std::vector<Vec3> queries;
  for (int i = 0; i < 500; ++i) queries.push_back(random_point(rng, -3, 3));
  for (int i = 0; i < 500; ++i) queries.push_back(random_point_in_shell(rng, 0.95, 1.05));
  queries.push_back(Vec3::Zero());  // equidistant from everything: a worst case for pruning
  queries.push_back(sphere.points[7]);  // on a vertex
  expect_matches_brute_force(sphere, queries);
}

TEST(TriangleBvh, ClosestPointMatchesBruteForceOnRandomSoup) {
  std::mt19937 rng(3);
  const Soup soup = random_soup(3000, rng);
  std::vector<Vec3> queries;
  for (int i = 0; i < 1000; ++i) queries.push_back(random_point(rng, -0.5, 1.5));
  expect_matches_brute_force(soup, queries);
}

TEST(TriangleBvh, ClosestPointWithMaxDistance) {
  const Soup sphere = icosphere(3);
  const TriangleBVH bvh(sphere.points, sphere.triangles);
  std::mt19937 rng(4);
  for (int i = 0; i < 300; ++i) {
    const Vec3 q = random_point(rng, -2, 2);
    const double d = std::sqrt(brute_force_squared_distance(sphere, q));
    const TriangleBVH::Hit within = bvh.closest_point(q, d * 1.01 + 1e-9);
    ASSERT_NE(within.triangle, simready::kNone);
    EXPECT_NEAR(within.squared_distance, d * d, 1e-12 * d * d + 1e-300);
    const TriangleBVH::Hit outside = bvh.closest_point(q, d * 0.99);
    EXPECT_EQ(outside.triangle, simready::kNone);
    EXPECT_TRUE(std::isinf(outside.squared_distance));
  }
  EXPECT_EQ(bvh.closest_point(Vec3(5, 0, 0), -1.0).triangle, simready::kNone);
  // Zero bound at a point of the surface: found (distance 0 <= 0).
  EXPECT_NE(bvh.closest_point(sphere.points[0], 0.0).triangle, simready::kNone);
}

TEST(TriangleBvh, TrianglesWithinMatchesBruteForce) {
  std::mt19937 rng(5);
  for (const Soup& s : {icosphere(3), random_soup(2000, rng)}) {
    const TriangleBVH bvh(s.points, s.triangles);
    for (int i = 0; i < 200; ++i) {
      const Vec3 q = random_point(rng, -1.2, 1.2);
      const double radius = std::uniform_real_distribution<double>(0, 0.4)(rng);
      std::vector<Index> found;
      bvh.triangles_within(q, radius, found);
      std::sort(found.begin(), found.end());
      std::vector<Index> expected;
      for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        const auto& tri = s.triangles[t];
        const Vec3 p = simready::closest_point_on_triangle(q, s.points[tri[0]], s.points[tri[1]], s.points[tri[2]]);
        if ((p - q).norm() <= radius) expected.push_back(static_cast<Index>(t));
      }
      ASSERT_EQ(found, expected) << "query " << q.transpose() << " radius " << radius;
    }
  }
}

TEST(TriangleBvh, TrianglesOverlappingABoxMatchBruteForce) {
  std::mt19937 rng(6);
  for (const Soup& s : {icosphere(3), random_soup(2000, rng)}) {
    const TriangleBVH bvh(s.points, s.triangles);
    for (int i = 0; i < 200; ++i) {
      const Vec3 lo = random_point(rng, -1.2, 1.2);
      const Vec3 hi = lo + random_point(rng, 0, 0.4);
      std::vector<Index> found;
      bvh.triangles_overlapping(lo, hi, found);
      for (Index& k : found) k = bvh.ordered_triangle(k);  // leaf order -> input order
      std::sort(found.begin(), found.end());
      std::vector<Index> expected;
      for (std::size_t t = 0; t < s.triangles.size(); ++t) {
        const auto& tri = s.triangles[t];
        const Vec3 a = s.points[tri[0]], b = s.points[tri[1]], c = s.points[tri[2]];
        const Vec3 t_lo = a.cwiseMin(b).cwiseMin(c), t_hi = a.cwiseMax(b).cwiseMax(c);
        if ((t_hi.array() >= lo.array()).all() && (t_lo.array() <= hi.array()).all()) expected.push_back(static_cast<Index>(t));
      }
      ASSERT_EQ(found, expected) << "box " << lo.transpose() << " .. " << hi.transpose();
    }
  }
}

TEST(TriangleBvh, DegenerateTrianglesDoNotBreakQueries) {
  // Only degenerate triangles, many sharing one centroid: coincident centroids force median splits.
  Soup s;
  s.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0), Vec3(0, 1, 0)};
  for (int i = 0; i < 100; ++i) s.triangles.push_back({0, 1, 2});  // collinear
  for (int i = 0; i < 50; ++i) s.triangles.push_back({3, 3, 3});   // a point
  for (int i = 0; i < 50; ++i) s.triangles.push_back({0, 3, 3});   // a segment
  const TriangleBVH bvh(s.points, s.triangles);
  std::mt19937 rng(6);
  std::vector<Vec3> queries;
  for (int i = 0; i < 200; ++i) queries.push_back(random_point(rng, -1, 3));
  expect_matches_brute_force(s, queries);
  const TriangleBVH::Hit hit = bvh.closest_point(Vec3(1, -1, 0));
  EXPECT_NEAR(hit.squared_distance, 1.0, 1e-15);
  std::vector<Index> within;
  bvh.triangles_within(Vec3(0, 1.5, 0), 0.6, within);
  EXPECT_EQ(within.size(), 100u);  // the point triangles and the segments, not the collinear ones
}

TEST(TriangleBvh, SingleTriangleAndBadInput) {
  const TriangleBVH one({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, {Triangle{0, 1, 2}});
  ASSERT_EQ(one.nodes().size(), 1u);
  const TriangleBVH::Hit hit = one.closest_point(Vec3(0.25, 0.25, 2));
  EXPECT_EQ(hit.triangle, 0u);
  EXPECT_NEAR(hit.squared_distance, 4.0, 1e-15);
  EXPECT_NEAR((hit.barycentric - Vec3(0.5, 0.25, 0.25)).norm(), 0, 1e-15);
  EXPECT_THROW(TriangleBVH({Vec3::Zero()}, {}), std::invalid_argument);
  EXPECT_THROW(TriangleBVH({Vec3::Zero()}, {Triangle{0, 0, 1}}), std::invalid_argument);
}

TEST(TriangleBvh, HierarchyIsWellFormed) {
  const Soup sphere = icosphere(5);
  const TriangleBVH bvh(sphere.points, sphere.triangles);
  const auto& nodes = bvh.nodes();
  ASSERT_EQ(reinterpret_cast<std::uintptr_t>(nodes.data()) % 64, 0u);
  std::vector<int> seen(sphere.triangles.size(), 0);
  // Top-down: every node's box holds its children's boxes; each leaf's box holds its corners.
  std::vector<Index> pending{TriangleBVH::kRoot};
  std::size_t visited = 0;
  while (!pending.empty()) {
    const auto& node = nodes[pending.back()];
    pending.pop_back();
    ++visited;
    auto contains = [&](const Vec3& c) {
      for (int k = 0; k < 3; ++k)
        if (!(node.box_min[k] <= c[k] && c[k] <= node.box_max[k])) return false;
      return true;
    };
    if (node.is_leaf()) {
      EXPECT_LE(node.count, TriangleBVH::kMaxLeafSize);
      for (Index k = node.first; k < node.first + node.count; ++k) {
        ++seen[bvh.ordered_triangle(k)];
        for (const Vec3& c : bvh.ordered_corners(k)) EXPECT_TRUE(contains(c));
      }
      continue;
    }
    ASSERT_TRUE(node.is_inner());
    ASSERT_EQ(node.first % 2, 0u);  // sibling pairs share a cache line
    for (Index child = node.first; child < node.first + 2; ++child) {
      ASSERT_GT(child, static_cast<Index>(&node - nodes.data()));
      for (int k = 0; k < 3; ++k) {
        EXPECT_LE(node.box_min[k], nodes[child].box_min[k]);
        EXPECT_GE(node.box_max[k], nodes[child].box_max[k]);
      }
      pending.push_back(child);
    }
  }
  EXPECT_EQ(visited + 1, nodes.size());  // all but the padding
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int n) { return n == 1; }));
}

// ---------------------------------------------------------------------------------------------
// Winding numbers

TEST(WindingNumber, ClosedSphereIsOneInsideZeroOutside) {
  const Soup sphere = icosphere(4);
  const FastWindingNumber fast(sphere.points, sphere.triangles);        // default beta = 2
  const FastWindingNumber accurate(sphere.points, sphere.triangles, 3);  // ~2.5x the cost
  std::mt19937 rng(7);
  for (int i = 0; i < 200; ++i) {
    const Vec3 inside = random_point_in_shell(rng, 0, 0.9);
    const Vec3 outside = random_point_in_shell(rng, 1.1, 10);
    EXPECT_NEAR(simready::exact_winding_number(sphere.points, sphere.triangles, inside), 1.0, 1e-9);
    EXPECT_NEAR(simready::exact_winding_number(sphere.points, sphere.triangles, outside), 0.0, 1e-9);
    EXPECT_NEAR(fast(inside), 1.0, kFastTolerance) << inside.transpose();
    EXPECT_NEAR(fast(outside), 0.0, kFastTolerance) << outside.transpose();
    EXPECT_NEAR(accurate(inside), 1.0, 1e-3) << inside.transpose();
    EXPECT_NEAR(accurate(outside), 0.0, 1e-3) << outside.transpose();
  }
  // Far away the root's expansion alone answers, and it is nearly exact.
  EXPECT_NEAR(fast(Vec3(30, -20, 10)), 0.0, 1e-6);
}

TEST(WindingNumber, FastMatchesExactNearAndFar) {
  const Soup sphere = icosphere(4);
  const FastWindingNumber fast(sphere.points, sphere.triangles, 2.0);
  std::mt19937 rng(8);
  std::vector<Vec3> queries;
  for (int i = 0; i < 500; ++i) queries.push_back(random_point_in_shell(rng, 0.8, 1.2));  // near the surface
  for (int i = 0; i < 500; ++i) queries.push_back(random_point_in_shell(rng, 0, 5));      // anywhere
  std::vector<double> batch;
  fast.evaluate(queries, batch);
  double max_error = 0;
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const double exact = simready::exact_winding_number(sphere.points, sphere.triangles, queries[i]);
    max_error = std::max(max_error, std::abs(fast(queries[i]) - exact));
    EXPECT_EQ(batch[i], fast(queries[i]));
  }
  std::printf("[ info     ] icosphere 5120 triangles, beta 2: max |fast - exact| = %.3g over 1000 points\n", max_error);
  EXPECT_LT(max_error, 0.01);
}

TEST(WindingNumber, FastMatchesExactOnRandomSoup) {
  std::mt19937 rng(9);
  const Soup soup = random_soup(4000, rng);
  const FastWindingNumber fast(soup.points, soup.triangles);
  double max_error = 0;
  for (int i = 0; i < 500; ++i) {
    const Vec3 q = random_point(rng, -0.5, 1.5);
    max_error = std::max(max_error, std::abs(fast(q) - simready::exact_winding_number(soup.points, soup.triangles, q)));
  }
  std::printf("[ info     ] random soup 4000 triangles, beta 2: max |fast - exact| = %.3g over 500 points\n", max_error);
  EXPECT_LT(max_error, 0.01);
}

TEST(WindingNumber, SphereWithHoleIsAboveHalfAtCentreAndHalfAtHole) {
  Soup sphere = icosphere(4);
  // Remove the cap of triangles whose centroid is above z = 0.9 (the hole is the circle z ~ 0.9).
  std::vector<Triangle> kept;
  for (const Triangle& t : sphere.triangles)
    if ((sphere.points[t[0]] + sphere.points[t[1]] + sphere.points[t[2]]).z() / 3 < 0.9) kept.push_back(t);
  ASSERT_LT(kept.size(), sphere.triangles.size());
  sphere.triangles = kept;
  const FastWindingNumber fast(sphere.points, sphere.triangles);
  EXPECT_GT(fast(Vec3::Zero()), 0.9);
  EXPECT_NEAR(fast(Vec3::Zero()), simready::exact_winding_number(sphere.points, sphere.triangles, Vec3::Zero()),
              kFastTolerance);
  // In the middle of the hole the field passes through 1/2 ...
  EXPECT_NEAR(fast(Vec3(0, 0, 0.92)), 0.5, 0.15);
  // ... but away from the hole the field is still decided.
  EXPECT_GT(fast(Vec3(0, 0, -0.5)), 0.95);
  EXPECT_LT(fast(Vec3(0, 0, -1.5)), 0.05);
  EXPECT_LT(fast(Vec3(3, 0, 0)), 0.05);
}

TEST(WindingNumber, InvertedOrientationGivesMinusOne) {
  const Soup sphere = flipped(icosphere(3));
  const FastWindingNumber fast(sphere.points, sphere.triangles);
  EXPECT_NEAR(fast(Vec3(0.1, -0.2, 0.3)), -1.0, kFastTolerance);
  EXPECT_NEAR(fast(Vec3(0, 0, 4)), 0.0, kFastTolerance);
  EXPECT_NEAR(simready::exact_winding_number(sphere.points, sphere.triangles, Vec3(0.1, -0.2, 0.3)), -1.0, 1e-9);
}

TEST(WindingNumber, OverlappingSpheresGiveTwoInTheOverlap) {
  const Soup both = combined(icosphere(3), icosphere(3, 1.0, Vec3(0.8, 0, 0)));
  const FastWindingNumber fast(both.points, both.triangles);
  EXPECT_NEAR(fast(Vec3(0.4, 0, 0)), 2.0, kFastTolerance);
  EXPECT_NEAR(fast(Vec3(-0.5, 0, 0)), 1.0, kFastTolerance);
  EXPECT_NEAR(fast(Vec3(1.3, 0, 0)), 1.0, kFastTolerance);
  EXPECT_NEAR(fast(Vec3(0.4, 0, 2)), 0.0, kFastTolerance);
}

TEST(WindingNumber, SoupWithFlippedFacesStillClassifiesAwayFromSurface) {
  // A soup (no shared corners) with 5% of its faces flipped at random.
  const Soup sphere = icosphere(4);
  Soup soup;
  std::mt19937 rng(10);
  std::bernoulli_distribution flip(0.05);
  int flipped_count = 0;
  for (const Triangle& t : sphere.triangles) {
    const Index first = static_cast<Index>(soup.points.size());
    for (Index v : t) soup.points.push_back(sphere.points[v]);
    if (flip(rng)) {
      soup.triangles.push_back({first, first + 2, first + 1});
      ++flipped_count;
    } else {
      soup.triangles.push_back({first, first + 1, first + 2});
    }
  }
  ASSERT_GT(flipped_count, 100);
  const FastWindingNumber fast(soup.points, soup.triangles);
  int wrong = 0;
  double worst_margin = 1;
  for (int i = 0; i < 2000; ++i) {
    const bool inside = i % 2 == 0;
    const Vec3 q = inside ? random_point_in_shell(rng, 0, 0.9) : random_point_in_shell(rng, 1.1, 3);
    const double w = fast(q);
    if ((w > 0.5) != inside) ++wrong;
    worst_margin = std::min(worst_margin, std::abs(w - 0.5));
  }
  std::printf("[ info     ] %d of %zu faces flipped: %d of 2000 points misclassified, worst |w - 0.5| = %.3f\n",
              flipped_count, soup.triangles.size(), wrong, worst_margin);
  EXPECT_EQ(wrong, 0);
}

TEST(WindingNumber, DegenerateTrianglesContributeNothing) {
  Soup sphere = icosphere(3);
  const Index p = 0, q = 1;
  for (int i = 0; i < 20; ++i) sphere.triangles.push_back({p, p, q});
  for (int i = 0; i < 20; ++i) sphere.triangles.push_back({q, q, q});
  const FastWindingNumber fast(sphere.points, sphere.triangles);
  EXPECT_NEAR(fast(Vec3(0.2, 0.1, 0)), 1.0, kFastTolerance);
  EXPECT_NEAR(fast(Vec3(2, 0.1, 0)), 0.0, kFastTolerance);
  EXPECT_TRUE(std::isfinite(fast(sphere.points[p])));
  EXPECT_THROW(FastWindingNumber(sphere.points, sphere.triangles, 1.0), std::invalid_argument);
}

/// Spot's triangles and their fast winding number (the test is skipped without the data).
class WindingNumberOnSpot : public ::testing::Test {
 protected:
  void SetUp() override {
    SIMREADY_REQUIRE_MODEL(path, "classic_uv/spot_triangulated.obj");
    mesh = simready::triangulate(simready::io::read_obj(path));
    triangles = simready::mesh_triangles(mesh);
    winding = std::make_unique<FastWindingNumber>(mesh.points, triangles);
    box = simready::bounding_box(mesh);
  }
  simready::Mesh mesh;
  std::vector<Triangle> triangles;
  std::unique_ptr<FastWindingNumber> winding;
  simready::BoundingBox box;
};

TEST_F(WindingNumberOnSpot, FastMatchesExact) {
  const FastWindingNumber& fast = *winding;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  double max_error = 0;
  int inside = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 q = box.min + box.diagonal().cwiseProduct(Vec3(u(rng), u(rng), u(rng)));
    const double exact = simready::exact_winding_number(mesh.points, triangles, q);
    max_error = std::max(max_error, std::abs(fast(q) - exact));
    inside += exact > 0.5;
  }
  std::printf("[ info     ] spot %zu triangles, beta 2: max |fast - exact| = %.3g over 200 points (%d inside)\n",
              triangles.size(), max_error, inside);
  EXPECT_LT(max_error, 0.01);
  EXPECT_GT(inside, 0);
}

TEST_F(WindingNumberOnSpot, CoarseBetaNextToTheSurfaceStaysWithinItsDocumentedError) {
  // The sign of a level set asks for w only at voxels next to the surface, and only for its side
  // of 0.5: evaluate_with(q, 1.25) is documented to err by at most 0.135 there.
  const FastWindingNumber& fast = *winding;
  const double voxel = box.diagonal().maxCoeff() / 256.0;
  std::mt19937 rng(12);
  std::uniform_int_distribution<std::size_t> pick(0, triangles.size() - 1);
  std::uniform_real_distribution<double> offset(-0.5 * voxel, 0.5 * voxel);
  double coarse_error = 0, full_error = 0;
  for (int i = 0; i < 400; ++i) {
    const Triangle& t = triangles[pick(rng)];
    const Vec3 q = (mesh.points[t[0]] + mesh.points[t[1]] + mesh.points[t[2]]) / 3.0 + Vec3(offset(rng), offset(rng), offset(rng));
    const double exact = simready::exact_winding_number(mesh.points, triangles, q);
    EXPECT_EQ(fast.evaluate_with(q, fast.beta()), fast(q));
    coarse_error = std::max(coarse_error, std::abs(fast.evaluate_with(q, 1.25) - exact));
    full_error = std::max(full_error, std::abs(fast(q) - exact));
  }
  std::printf("[ info     ] spot, 400 points within half a voxel of the surface: max error %.3g at beta 1.25, %.3g at beta 2\n",
              coarse_error, full_error);
  EXPECT_LT(coarse_error, 0.135);
  EXPECT_LT(full_error, coarse_error);  // the coarse one does approximate more
}

}  // namespace
