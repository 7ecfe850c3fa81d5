#include "simready/sdf/winding_number.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace simready {
namespace {

constexpr double kFourPi = 4.0 * 3.14159265358979323846;
constexpr int kStackSize = TriangleBVH::kMaxDepth;

/// Position of (i, j) in the upper-triangle storage xx, xy, xz, yy, yz, zz.
constexpr int kSymmetric[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};

void add_outer(std::array<double, 18>& second, int k, const Vec3& u, const Vec3& v, double scale) {
  // Adds scale * (u v^T + v u^T) / 2, i.e. scale * u u^T when u == v, to the symmetric block k.
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) second[6 * k + kSymmetric[i][j]] += scale * 0.5 * (u[i] * v[j] + v[i] * u[j]);
}

/// The Taylor series of the dipole field sum_t n_t . (x - q) / |x - q|^3 about the centre, at the
/// query, with d = centre - query. Term by term: the field itself, its Jacobian contracted with
/// the first moments, half its Hessian contracted with the second moments.
template <class Moments>
double evaluate_expansion(const Moments& moments, const Vec3& d, double r2) {
  // Scalar code on purpose: assembling products like T_k d into vectors through the stack stalls
  // on store forwarding, which cost more than the arithmetic.
  const double dx = d.x(), dy = d.y(), dz = d.z();
  const double inv_r2 = 1.0 / r2;
  const double inv_r3 = inv_r2 * std::sqrt(inv_r2);
  const double inv_r5 = inv_r3 * inv_r2;
  const double inv_r7 = inv_r5 * inv_r2;

  const auto& n = moments.dipole;
  const double order0 = (dx * n.x() + dy * n.y() + dz * n.z()) * inv_r3;

  // Jacobian of (x - q)/|x - q|^3: delta_ik / r^3 - 3 d_i d_k / r^5, contracted with M_ik.
  const auto& m = moments.first;
  double quadratic = 0;  // d^T M d
  for (int k = 0; k < 3; ++k) quadratic += d[k] * (dx * m(0, k) + dy * m(1, k) + dz * m(2, k));
  const double order1 = (double(m(0, 0)) + m(1, 1) + m(2, 2)) * inv_r3 - 3.0 * quadratic * inv_r5;

  // Jacobian-of-Jacobian of (x - q)/|x - q|^3: -3 (delta_ik d_j + delta_ij d_k + delta_jk d_i) / r^5
  // + 15 d_i d_j d_k / r^7, contracted with T_ijk = integral of y_i y_j n_k.
  double along_normal_index = 0;  // sum_k (T_k d)_k
  double traces = 0;              // sum_k d_k trace(T_k)
  double cubic = 0;               // sum_k d_k d^T T_k d
  for (int k = 0; k < 3; ++k) {
    const double t0 = moments.second[6 * k], t1 = moments.second[6 * k + 1], t2 = moments.second[6 * k + 2];
    const double t3 = moments.second[6 * k + 3], t4 = moments.second[6 * k + 4], t5 = moments.second[6 * k + 5];
    const double tdx = t0 * dx + t1 * dy + t2 * dz;
    const double tdy = t1 * dx + t3 * dy + t4 * dz;
    const double tdz = t2 * dx + t4 * dy + t5 * dz;
    along_normal_index += k == 0 ? tdx : k == 1 ? tdy : tdz;
    traces += d[k] * (t0 + t3 + t5);
    cubic += d[k] * (dx * tdx + dy * tdy + dz * tdz);
  }
  const double order2 = 0.5 * (-3.0 * (2.0 * along_normal_index + traces) * inv_r5 + 15.0 * cubic * inv_r7);
  return order0 + order1 + order2;
}

}  // namespace

double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& query) {
  const Vec3 qa = a - query, qb = b - query, qc = c - query;
  const double la = qa.norm(), lb = qb.norm(), lc = qc.norm();
  const double numerator = qa.dot(qb.cross(qc));
  const double denominator = la * lb * lc + qa.dot(qb) * lc + qa.dot(qc) * lb + qb.dot(qc) * la;
  // atan2 keeps the quadrant the plain arctangent of the ratio loses (solid angles above pi).
  return 2.0 * std::atan2(numerator, denominator);
}

double exact_winding_number(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                            const Vec3& query) {
  double sum = 0;
  for (const Triangle& t : triangles) sum += solid_angle(points.at(t[0]), points.at(t[1]), points.at(t[2]), query);
  return sum / kFourPi;
}

FastWindingNumber::FastWindingNumber(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                     double beta)
    : bvh_(points, triangles), beta_(beta) {
  if (!(beta > 1.0)) throw std::invalid_argument("FastWindingNumber: beta must be > 1, got " + std::to_string(beta));
  build_expansions();
}

void FastWindingNumber::build_expansions() {
  const TriangleBVH::NodeArray& nodes = bvh_.nodes();
  cells_.resize(nodes.size());
  std::vector<MomentsOf<double>> moments(nodes.size());
  std::vector<Vec3> centers(nodes.size(), Vec3::Zero());
  std::vector<double> radii(nodes.size(), 0.0), areas(nodes.size(), 0.0);
  // The expansion centre, rounded to the float the traversal will read, before any moment uses it.
  auto representable = [](const Vec3& c) { return Vec3(c.cast<float>().cast<double>()); };

  // Children sit at higher indices than their parents, so one reverse sweep is bottom-up.
  for (std::size_t i = nodes.size(); i-- > 0;) {
    const TriangleBVH::Node& node = nodes[i];
    if (!node.is_leaf() && !node.is_inner()) continue;  // padding
    MomentsOf<double>& e = moments[i];
    Vec3 box_min, box_max;
    for (int k = 0; k < 3; ++k) box_min[k] = node.box_min[k], box_max[k] = node.box_max[k];
    Vec3& center = centers[i];
    double& radius = radii[i];

    if (node.is_leaf()) {
      double area = 0;
      Vec3 weighted = Vec3::Zero();
      for (Index k = node.first; k < node.first + node.count; ++k) {
        const auto& c = bvh_.ordered_corners(k);
        const double a = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]).norm();
        area += a;
        weighted += a * (c[0] + c[1] + c[2]) / 3.0;
      }
      // Zero-area leaves contribute nothing; any centre inside the box will do.
      center = representable(area > 0 ? Vec3(weighted / area) : Vec3(0.5 * (box_min + box_max)));
      areas[i] = area;
      for (Index k = node.first; k < node.first + node.count; ++k) {
        const auto& c = bvh_.ordered_corners(k);
        const Vec3 area_normal = 0.5 * (c[1] - c[0]).cross(c[2] - c[0]);
        const Vec3 y0 = c[0] - center, y1 = c[1] - center, y2 = c[2] - center, sum = y0 + y1 + y2;
        e.dipole += area_normal;
        e.first += (sum / 3.0) * area_normal.transpose();
        // Second moment of a triangle about the centre: area/12 (sum_i y_i y_i^T + s s^T), s = sum_i y_i.
        for (int n = 0; n < 3; ++n) {
          const double scale = area_normal[n] / 12.0;
          add_outer(e.second, n, y0, y0, scale);
          add_outer(e.second, n, y1, y1, scale);
          add_outer(e.second, n, y2, y2, scale);
          add_outer(e.second, n, sum, sum, scale);
        }
        radius = std::max({radius, y0.norm(), y1.norm(), y2.norm()});
      }
      continue;
    }

    const Index children[2] = {node.first, node.first + 1};
    const double area = areas[children[0]] + areas[children[1]];
    areas[i] = area;
    center = representable(area > 0 ? Vec3((areas[children[0]] * centers[children[0]] +
                                            areas[children[1]] * centers[children[1]]) /
                                           area)
                                    : Vec3(0.5 * (box_min + box_max)));
    double radius_from_children = 0;
    for (Index child : children) {
      const MomentsOf<double>& c = moments[child];
      // Moments about the child's centre, moved to ours: y = y_child + delta.
      const Vec3 delta = centers[child] - center;
      e.dipole += c.dipole;
      e.first += c.first + delta * c.dipole.transpose();
      for (int n = 0; n < 3; ++n) {
        for (int s = 0; s < 6; ++s) e.second[6 * n + s] += c.second[6 * n + s];
        const Vec3 first_moment = c.first.col(n);  // integral of y_child n_n
        add_outer(e.second, n, delta, first_moment, 2.0);
        add_outer(e.second, n, delta, delta, c.dipole[n]);
      }
      radius_from_children = std::max(radius_from_children, delta.norm() + radii[child]);
    }
    // The farthest box corner bounds the radius too, and is the tighter bound for lopsided children.
    const Vec3 farthest = (box_max - center).cwiseMax(center - box_min);
    radius = std::min(radius_from_children, farthest.norm());
  }

  moments_.resize(nodes.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    Cell& cell = cells_[i];
    for (int k = 0; k < 3; ++k) cell.center[k] = static_cast<float>(centers[i][k]);  // exact, see above
    // Rounded up: a larger radius only makes the traversal more careful.
    cell.radius = static_cast<float>(radii[i]);
    if (cell.radius < radii[i]) cell.radius = std::nextafter(cell.radius, std::numeric_limits<float>::infinity());
    cell.first = nodes[i].first;
    cell.count = nodes[i].count;
    moments_[i].dipole = moments[i].dipole.cast<float>();
    moments_[i].first = moments[i].first.cast<float>();
    for (int s = 0; s < 18; ++s) moments_[i].second[s] = static_cast<float>(moments[i].second[s]);
  }
}

double FastWindingNumber::evaluate_with(const Vec3& query, double beta) const {
  const Cell* cells = cells_.data();
  const double beta2 = beta * beta;
  double sum = 0;
  Index stack[kStackSize];
  int top = 0;
  stack[top++] = TriangleBVH::kRoot;
  while (top > 0) {
    const Index i = stack[--top];
    const Cell& cell = cells[i];
    const Vec3 d(cell.center[0] - query.x(), cell.center[1] - query.y(), cell.center[2] - query.z());
    const double r2 = d.squaredNorm();
    const double radius = cell.radius;
    if (r2 > beta2 * radius * radius) {
      sum += evaluate_expansion(moments_[i], d, r2);
      continue;
    }
    if (cell.count != 0) {
      for (Index k = cell.first; k < cell.first + cell.count; ++k) {
        const auto& c = bvh_.ordered_corners(k);
        sum += solid_angle(c[0], c[1], c[2], query);
      }
      continue;
    }
    stack[top++] = cell.first;
    stack[top++] = cell.first + 1;
  }
  return sum / kFourPi;
}

void FastWindingNumber::evaluate(const std::vector<Vec3>& queries, std::vector<double>& out) const {
  out.resize(queries.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries.size(), 64),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i < range.end(); ++i) out[i] = (*this)(queries[i]);
                    });
}

}  // namespace simready
