#include "simready/mesh/intersections.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <mutex>

namespace simready {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Segment = Kernel::Segment_3;
using CgalTriangle = Kernel::Triangle_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, Index>;

Point to_point(const Vec3& p) { return Point(p.x(), p.y(), p.z()); }

bool shared_edge_overlap(const Point& a, const Point& b, const Point& p, const Point& q) {
  // Two triangles (a, b, p) and (a, b, q) meet beyond edge ab only when flat and folded onto each other.
  return CGAL::coplanar(a, b, p, q) && CGAL::coplanar_orientation(a, b, p, q) == CGAL::POSITIVE;
}

bool triangles_intersect(const std::vector<Point>& pts, const Triangle& s, const Triangle& t) {
  int shared = 0;
  int si[3] = {-1, -1, -1};  // for each corner of s, the matching corner of t
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s[i] == t[j]) {
        si[i] = j;
        ++shared;
      }
  if (shared == 0)
    return CGAL::do_intersect(CgalTriangle(pts[s[0]], pts[s[1]], pts[s[2]]), CgalTriangle(pts[t[0]], pts[t[1]], pts[t[2]]));
  if (shared == 3) return false;  // duplicate face: counted elsewhere
  if (shared == 2) {
    int ps = 0, pt = 0;  // the corner not on the shared edge, in s and in t
    while (si[ps] != -1) ++ps;
    bool on_edge[3] = {false, false, false};
    for (int i = 0; i < 3; ++i)
      if (si[i] != -1) on_edge[si[i]] = true;
    while (on_edge[pt]) ++pt;
    const Point& a = pts[s[(ps + 1) % 3]];
    const Point& b = pts[s[(ps + 2) % 3]];
    return shared_edge_overlap(a, b, pts[s[ps]], pts[t[pt]]);
  }
  // One shared point v: the triangles meet elsewhere iff the edge opposite v in one meets the other.
  int vs = 0;
  while (si[vs] == -1) ++vs;
  const int vt = si[vs];
  const Segment opposite_s(pts[s[(vs + 1) % 3]], pts[s[(vs + 2) % 3]]);
  const Segment opposite_t(pts[t[(vt + 1) % 3]], pts[t[(vt + 2) % 3]]);
  return CGAL::do_intersect(opposite_s, CgalTriangle(pts[t[0]], pts[t[1]], pts[t[2]])) ||
         CGAL::do_intersect(opposite_t, CgalTriangle(pts[s[0]], pts[s[1]], pts[s[2]]));
}

}  // namespace

std::vector<char> degenerate_triangles(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  std::vector<char> out(triangles.size(), 0);
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    out[i] = t[0] == t[1] || t[1] == t[2] || t[0] == t[2] ||
             CGAL::collinear(to_point(points[t[0]]), to_point(points[t[1]]), to_point(points[t[2]]));
  }
  return out;
}

std::vector<std::pair<Index, Index>> intersecting_triangle_pairs(const std::vector<Vec3>& points,
                                                                 const std::vector<Triangle>& triangles) {
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const Vec3& p : points) pts.push_back(to_point(p));
  const std::vector<char> degenerate = degenerate_triangles(points, triangles);

  std::vector<Box> boxes;
  boxes.reserve(triangles.size());
  for (Index i = 0; i < triangles.size(); ++i) {
    if (degenerate[i]) continue;
    const Triangle& t = triangles[i];
    const auto bbox = pts[t[0]].bbox() + pts[t[1]].bbox() + pts[t[2]].bbox();
    boxes.emplace_back(bbox, i);
  }
  std::vector<std::pair<Index, Index>> pairs;
  auto report = [&](const Box& a, const Box& b) {
    const Index i = a.info(), j = b.info();
    if (triangles_intersect(pts, triangles[i], triangles[j])) pairs.emplace_back(std::min(i, j), std::max(i, j));
  };
  // Closed boxes: triangles touching at a box face must still be tested.
  CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), report, std::ptrdiff_t(2000),
                                CGAL::Box_intersection_d::CLOSED);
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

}  // namespace simready
