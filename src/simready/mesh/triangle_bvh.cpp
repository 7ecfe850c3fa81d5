#include "simready/mesh/triangle_bvh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace simready {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Below this ratio of squared doubled area to (longest edge)^4 the region tests of Ericson's
/// method work on cancelled differences (their error grows like 1/area^2), so the triangle is
/// treated as its edges, with the in-face candidate kept only when it is a valid point.
constexpr double kSliverRatio = 1e-10;

/// Depth past which splits fall back to the object median, which halves the range and so bounds
/// the depth even for adversarial centroid distributions: kMaxSahDepth + log2(2^32) + 1 levels.
constexpr int kMaxSahDepth = 48;
static_assert(kMaxSahDepth + 32 + 1 < TriangleBVH::kMaxDepth, "traversal stacks could overflow");
constexpr int kStackSize = TriangleBVH::kMaxDepth;

constexpr int kBins = 16;

Vec3 closest_point_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, double* t_out) {
  const Vec3 ab = b - a;
  const double length2 = ab.squaredNorm();
  double t = length2 > 0 ? (p - a).dot(ab) / length2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  *t_out = t;
  return a + t * ab;
}

/// Ericson's region tests: the vertex regions, then the edge regions, then the face.
Vec3 closest_point_by_regions(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    bary = Vec3(1, 0, 0);
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    bary = Vec3(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    bary = Vec3(1 - v, v, 0);
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    bary = Vec3(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    bary = Vec3(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    bary = Vec3(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  bary = Vec3(va * denom, v, w);  // not 1 - v - w, which can round below zero
  return a + v * ab + w * ac;
}

/// Degenerate and sliver triangles: the best of the three edges and, when it is a valid point of
/// the triangle, the region-test answer (which is the right one for slivers seen from above).
Vec3 closest_point_on_thin_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3& bary) {
  double t;
  Vec3 best = closest_point_on_segment(p, a, b, &t);
  double best_d2 = (p - best).squaredNorm();
  bary = Vec3(1 - t, t, 0);
  Vec3 q = closest_point_on_segment(p, b, c, &t);
  if (double d2 = (p - q).squaredNorm(); d2 < best_d2) {
    best = q, best_d2 = d2, bary = Vec3(0, 1 - t, t);
  }
  q = closest_point_on_segment(p, c, a, &t);
  if (double d2 = (p - q).squaredNorm(); d2 < best_d2) {
    best = q, best_d2 = d2, bary = Vec3(t, 0, 1 - t);
  }
  Vec3 face_bary;
  closest_point_by_regions(p, a, b, c, face_bary);
  if (face_bary.allFinite() && face_bary.minCoeff() >= 0) {
    face_bary /= face_bary.sum();
    q = face_bary.x() * a + face_bary.y() * b + face_bary.z() * c;
    if ((p - q).squaredNorm() < best_d2) {
      best = q;
      bary = face_bary;
    }
  }
  return best;
}

bool is_thin(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  const double longest2 = std::max({ab.squaredNorm(), bc.squaredNorm(), ca.squaredNorm()});
  return !(ab.cross(ca).squaredNorm() > kSliverRatio * longest2 * longest2);
}

inline double squared_box_distance(const TriangleBVH::Node& node, const Vec3& q) {
  const Eigen::Array3d lo(node.box_min[0], node.box_min[1], node.box_min[2]);
  const Eigen::Array3d hi(node.box_max[0], node.box_max[1], node.box_max[2]);
  const Eigen::Array3d gap = (lo - q.array()).max(q.array() - hi).max(0.0);
  return gap.matrix().squaredNorm();
}

/// The nearest float at or below (above) x: boxes stored in float must still bound the geometry.
float round_down(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float round_up(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

struct Box {
  Vec3 min = Vec3::Constant(kInfinity);
  Vec3 max = Vec3::Constant(-kInfinity);
  void extend(const Vec3& p) { min = min.cwiseMin(p), max = max.cwiseMax(p); }
  void extend(const Box& b) { min = min.cwiseMin(b.min), max = max.cwiseMax(b.max); }
  /// Half the surface area: the SAH only compares areas, so the factor 2 is irrelevant.
  double half_area() const {
    if (!(min.x() <= max.x())) return 0;
    const Vec3 d = max - min;
    return d.x() * d.y() + d.y() * d.z() + d.z() * d.x();
  }
};

struct Split {
  int axis = -1;
  int bin = 0;  ///< triangles in bins < bin go left
};

/// The SAH-cheapest split of [begin, end) among kBins - 1 planes on each axis of the centroid bounds.
Split best_sah_split(const std::vector<Index>& order, Index begin, Index end, const std::vector<Vec3>& centroids,
                     const std::vector<Box>& boxes, const Box& centroid_box) {
  Split best;
  double best_cost = kInfinity;
  for (int axis = 0; axis < 3; ++axis) {
    const double lo = centroid_box.min[axis], extent = centroid_box.max[axis] - lo;
    if (!(extent > 0)) continue;
    const double scale = kBins / extent;
    std::array<Box, kBins> bin_box;
    std::array<Index, kBins> bin_count{};
    for (Index i = begin; i < end; ++i) {
      const Index t = order[i];
      const int bin = std::min(kBins - 1, static_cast<int>((centroids[t][axis] - lo) * scale));
      bin_box[bin].extend(boxes[t]);
      ++bin_count[bin];
    }
    // Right-to-left sweep first, so the left-to-right sweep can price every plane at once.
    std::array<double, kBins> right_area{};
    std::array<Index, kBins> right_count{};
    Box accumulated;
    Index count = 0;
    for (int b = kBins - 1; b > 0; --b) {
      accumulated.extend(bin_box[b]);
      count += bin_count[b];
      right_area[b] = accumulated.half_area();
      right_count[b] = count;
    }
    accumulated = Box();
    count = 0;
    for (int b = 1; b < kBins; ++b) {
      accumulated.extend(bin_box[b - 1]);
      count += bin_count[b - 1];
      if (count == 0 || right_count[b] == 0) continue;
      const double cost = accumulated.half_area() * count + right_area[b] * right_count[b];
      if (cost < best_cost) {
        best_cost = cost;
        best.axis = axis;
        best.bin = b;
      }
    }
  }
  return best;
}

}  // namespace

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* barycentric) {
  Vec3 bary;
  const Vec3 result = is_thin(a, b, c) ? closest_point_on_thin_triangle(p, a, b, c, bary)
                                       : closest_point_by_regions(p, a, b, c, bary);
  if (barycentric) *barycentric = bary;
  return result;
}

TriangleBVH::TriangleBVH(std::vector<Vec3> points, std::vector<Triangle> triangles)
    : points_(std::move(points)), triangles_(std::move(triangles)) {
  if (triangles_.empty()) throw std::invalid_argument("TriangleBVH: no triangles");
  if (triangles_.size() >= kNone) throw std::invalid_argument("TriangleBVH: too many triangles");
  const std::size_t n = triangles_.size();
  for (std::size_t t = 0; t < n; ++t)
    for (Index v : triangles_[t])
      if (v >= points_.size())
        throw std::invalid_argument("TriangleBVH: triangle " + std::to_string(t) + " names point " +
                                    std::to_string(v) + " of " + std::to_string(points_.size()));

  std::vector<Box> boxes(n);
  std::vector<Vec3> centroids(n);
  for (std::size_t t = 0; t < n; ++t) {
    for (Index v : triangles_[t]) boxes[t].extend(points_[v]);
    centroids[t] = (points_[triangles_[t][0]] + points_[triangles_[t][1]] + points_[triangles_[t][2]]) / 3.0;
  }
  order_.resize(n);
  std::iota(order_.begin(), order_.end(), Index{0});

  // Leaves hold about kMaxLeafSize / 1.5 triangles on average, so about n / 1.3 nodes.
  nodes_.reserve(n + 2);
  nodes_.emplace_back();
  struct Task {
    Index node, begin, end;
    int depth;
  };
  std::vector<Task> tasks{{kRoot, 0, static_cast<Index>(n), 0}};
  while (!tasks.empty()) {
    const Task task = tasks.back();
    tasks.pop_back();
    const Index begin = task.begin, end = task.end;
    Box box, centroid_box;
    for (Index i = begin; i < end; ++i) {
      box.extend(boxes[order_[i]]);
      centroid_box.extend(centroids[order_[i]]);
    }
    Node& node = nodes_[task.node];
    for (int k = 0; k < 3; ++k) {
      node.box_min[k] = round_down(box.min[k]);
      node.box_max[k] = round_up(box.max[k]);
    }
    if (end - begin <= kMaxLeafSize) {
      node.first = begin;
      node.count = end - begin;
      continue;
    }

    Index middle = begin + (end - begin) / 2;
    const Split split = task.depth < kMaxSahDepth ? best_sah_split(order_, begin, end, centroids, boxes, centroid_box)
                                                  : Split{};
    if (split.axis >= 0) {
      const int axis = split.axis;
      const double lo = centroid_box.min[axis], scale = kBins / (centroid_box.max[axis] - lo);
      middle = static_cast<Index>(
          std::partition(order_.begin() + begin, order_.begin() + end,
                         [&](Index t) {
                           return std::min(kBins - 1, static_cast<int>((centroids[t][axis] - lo) * scale)) < split.bin;
                         }) -
          order_.begin());
    } else {
      // Coincident centroids (or the depth guard): the object median along the widest axis.
      int axis;
      (centroid_box.max - centroid_box.min).maxCoeff(&axis);
      std::nth_element(order_.begin() + begin, order_.begin() + middle, order_.begin() + end,
                       [&](Index s, Index t) { return centroids[s][axis] < centroids[t][axis]; });
    }

    if (task.node == kRoot) nodes_.emplace_back();  // the padding that aligns sibling pairs
    const Index left = static_cast<Index>(nodes_.size());
    nodes_[task.node].first = left;
    nodes_.emplace_back();
    nodes_.emplace_back();
    tasks.push_back({left, begin, middle, task.depth + 1});
    tasks.push_back({left + 1, middle, end, task.depth + 1});
  }
  nodes_.shrink_to_fit();

  ordered_corners_.resize(n);
  ordered_thin_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Triangle& t = triangles_[order_[k]];
    ordered_corners_[k] = {points_[t[0]], points_[t[1]], points_[t[2]]};
    ordered_thin_[k] = is_thin(points_[t[0]], points_[t[1]], points_[t[2]]);
  }
}

TriangleBVH::Hit TriangleBVH::closest_point(const Vec3& query) const { return nearest(query, kInfinity); }

TriangleBVH::Hit TriangleBVH::closest_point(const Vec3& query, double max_distance) const {
  if (!(max_distance >= 0)) return Hit{query, kNone, Vec3::Zero(), kInfinity};
  return nearest(query, max_distance * max_distance);
}

TriangleBVH::Hit TriangleBVH::nearest(const Vec3& query, double bound_squared) const {
  Hit hit{query, kNone, Vec3::Zero(), kInfinity};
  Index best_k = kNone;
  double best = bound_squared;

  struct Entry {
    Index node;
    double squared_distance;
  };
  Entry stack[kStackSize];
  int top = 0;
  const Node* nodes = nodes_.data();
  const double root_distance = squared_box_distance(nodes[kRoot], query);
  if (root_distance <= best) stack[top++] = {kRoot, root_distance};
  while (top > 0) {
    const Entry entry = stack[--top];
    // The bound may have shrunk since this node was pushed.
    if (entry.squared_distance > best) continue;
    const Node& node = nodes[entry.node];
    if (node.is_leaf()) {
      for (Index k = node.first; k < node.first + node.count; ++k) {
        const std::array<Vec3, 3>& t = ordered_corners_[k];
        Vec3 bary;
        const Vec3 p = ordered_thin_[k] ? closest_point_on_thin_triangle(query, t[0], t[1], t[2], bary)
                                        : closest_point_by_regions(query, t[0], t[1], t[2], bary);
        const double d2 = (p - query).squaredNorm();
        if (d2 <= best) {
          best = d2;
          best_k = k;
          hit.point = p;
          hit.barycentric = bary;
        }
      }
      continue;
    }
    Index near = node.first, far = near + 1;
    double near_distance = squared_box_distance(nodes[near], query);
    double far_distance = squared_box_distance(nodes[far], query);
    if (far_distance < near_distance) {
      std::swap(near, far);
      std::swap(near_distance, far_distance);
    }
    // Far child below the near one, so the near subtree is searched first and tightens the bound.
    if (far_distance <= best) stack[top++] = {far, far_distance};
    if (near_distance <= best) stack[top++] = {near, near_distance};
  }
  if (best_k != kNone) {
    hit.triangle = order_[best_k];
    hit.squared_distance = best;
  }
  return hit;
}

void TriangleBVH::triangles_within(const Vec3& query, double radius, std::vector<Index>& out) const {
  if (!(radius >= 0)) return;
  const double radius2 = radius * radius;
  Index stack[kStackSize];
  int top = 0;
  const Node* nodes = nodes_.data();
  if (squared_box_distance(nodes[kRoot], query) <= radius2) stack[top++] = kRoot;
  while (top > 0) {
    const Node& node = nodes[stack[--top]];
    if (node.is_leaf()) {
      for (Index k = node.first; k < node.first + node.count; ++k) {
        const std::array<Vec3, 3>& t = ordered_corners_[k];
        Vec3 bary;
        const Vec3 p = ordered_thin_[k] ? closest_point_on_thin_triangle(query, t[0], t[1], t[2], bary)
                                        : closest_point_by_regions(query, t[0], t[1], t[2], bary);
        if ((p - query).squaredNorm() <= radius2) out.push_back(order_[k]);
      }
      continue;
    }
    for (Index child = node.first; child < node.first + 2; ++child)
      if (squared_box_distance(nodes[child], query) <= radius2) stack[top++] = child;
  }
}

void TriangleBVH::triangles_overlapping(const Vec3& lo, const Vec3& hi, std::vector<Index>& out) const {
  auto overlaps = [&](const Node& node) {
    for (int k = 0; k < 3; ++k)
      if (node.box_max[k] < lo[k] || node.box_min[k] > hi[k]) return false;
    return true;
  };
  Index stack[kStackSize];
  int top = 0;
  const Node* nodes = nodes_.data();
  if (overlaps(nodes[kRoot])) stack[top++] = kRoot;
  while (top > 0) {
    const Node& node = nodes[stack[--top]];
    if (node.is_leaf()) {
      for (Index k = node.first; k < node.first + node.count; ++k) {
        const std::array<Vec3, 3>& t = ordered_corners_[k];
        const Vec3 t_lo = t[0].cwiseMin(t[1]).cwiseMin(t[2]), t_hi = t[0].cwiseMax(t[1]).cwiseMax(t[2]);
        if ((t_hi.array() >= lo.array()).all() && (t_lo.array() <= hi.array()).all()) out.push_back(k);
      }
      continue;
    }
    for (Index child = node.first; child < node.first + 2; ++child)
      if (overlaps(nodes[child])) stack[top++] = child;
  }
}

}  // namespace simready
