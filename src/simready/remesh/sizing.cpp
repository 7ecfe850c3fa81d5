#include "simready/remesh/sizing.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

namespace simready {
namespace {

/// Compressed rows: the items of row i are items[start[i] .. start[i+1]).
struct Rows {
  std::vector<Index> start, items;
  Index begin(Index i) const { return start[i]; }
  Index end(Index i) const { return start[i + 1]; }
};

void check_indices(const std::vector<Triangle>& triangles, std::size_t n, const char* who) {
  for (const Triangle& t : triangles)
    for (Index v : t)
      if (v >= n) throw std::invalid_argument(std::string(who) + ": point index " + std::to_string(v) + " out of range");
}

/// Distinct neighbours of every point through triangle edges.
Rows point_neighbours(const std::vector<Triangle>& triangles, std::size_t n) {
  std::vector<std::pair<Index, Index>> pairs;
  pairs.reserve(6 * triangles.size());
  for (const Triangle& t : triangles)
    for (int i = 0; i < 3; ++i) {
      const Index a = t[i], b = t[(i + 1) % 3];
      if (a == b) continue;
      pairs.emplace_back(a, b);
      pairs.emplace_back(b, a);
    }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  Rows r;
  r.start.assign(n + 1, 0);
  for (const auto& p : pairs) ++r.start[p.first + 1];
  for (std::size_t i = 0; i < n; ++i) r.start[i + 1] += r.start[i];
  r.items.resize(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) r.items[k] = pairs[k].second;  // sorted by first
  return r;
}

/// Triangles at every point.
Rows point_triangles(const std::vector<Triangle>& triangles, std::size_t n) {
  Rows r;
  r.start.assign(n + 1, 0);
  for (const Triangle& t : triangles)
    for (Index v : t) ++r.start[v + 1];
  for (std::size_t i = 0; i < n; ++i) r.start[i + 1] += r.start[i];
  r.items.resize(r.start[n]);
  std::vector<Index> fill(r.start.begin(), r.start.end() - 1);
  for (std::size_t f = 0; f < triangles.size(); ++f)
    for (Index v : triangles[f]) r.items[fill[v]++] = static_cast<Index>(f);
  return r;
}

}  // namespace

std::vector<double> max_principal_curvature(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles) {
  const std::size_t n = points.size();
  check_indices(triangles, n, "max_principal_curvature");
  const Rows nbr = point_neighbours(triangles, n);
  const Rows tri = point_triangles(triangles, n);

  std::vector<double> kmax(n, 0.0);
  std::vector<std::uint32_t> mark(n, 0);
  std::uint32_t stamp = 0;
  std::vector<Index> ring;
  for (Index v = 0; v < n; ++v) {
    if (tri.begin(v) == tri.end(v)) continue;
    const Vec3& p = points[v];
    // Area-weighted normal: slivers weigh nothing, which is what makes it usable on MC output.
    Vec3 normal = Vec3::Zero();
    for (Index k = tri.begin(v); k < tri.end(v); ++k) {
      const Triangle& t = triangles[tri.items[k]];
      normal += (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]);
    }
    if (!(normal.norm() > 0)) continue;
    normal.normalize();
    const Vec3 t1 = normal.unitOrthogonal(), t2 = normal.cross(t1);

    // Two-ring (v included: the fit has a constant term, so v is a sample like the others).
    ++stamp;
    ring.clear();
    ring.push_back(v);
    mark[v] = stamp;
    for (Index k = nbr.begin(v); k < nbr.end(v); ++k) {
      const Index w = nbr.items[k];
      if (mark[w] != stamp) {
        mark[w] = stamp;
        ring.push_back(w);
      }
    }
    const std::size_t one_ring = ring.size();
    for (std::size_t i = 1; i < one_ring; ++i)
      for (Index k = nbr.begin(ring[i]); k < nbr.end(ring[i]); ++k) {
        const Index w = nbr.items[k];
        if (mark[w] != stamp) {
          mark[w] = stamp;
          ring.push_back(w);
        }
      }
    if (ring.size() < 7) continue;

    double scale = 0;
    for (Index w : ring) {
      const Vec3 d = points[w] - p;
      scale = std::max(scale, std::hypot(d.dot(t1), d.dot(t2)));
    }
    if (!(scale > 0)) continue;
    // Least squares for z = A u^2 + B u w + C w^2 + D u + E w + F in coordinates scaled by the
    // ring radius (so the normal matrix is well conditioned at any mesh scale).
    Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
    for (Index w : ring) {
      const Vec3 d = (points[w] - p) / scale;
      const double x = d.dot(t1), y = d.dot(t2), z = d.dot(normal);
      Eigen::Matrix<double, 6, 1> row;
      row << x * x, x * y, y * y, x, y, 1.0;
      ata.selfadjointView<Eigen::Lower>().rankUpdate(row);
      atb += z * row;
    }
    ata = ata.selfadjointView<Eigen::Lower>();
    // Flat-degenerate neighbourhoods (all samples on a line) have no curvature to speak of.
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(ata);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::Matrix<double, 6, 1> c = ldlt.solve(atb);
    if (!c.allFinite()) continue;
    const double rcond = ldlt.rcond();
    if (!(rcond > 1e-10)) continue;

    const double zx = c[3], zy = c[4];
    const double zxx = 2 * c[0] / scale, zxy = c[1] / scale, zyy = 2 * c[2] / scale;
    const double E = 1 + zx * zx, F = zx * zy, G = 1 + zy * zy;
    const double W = std::sqrt(E + zy * zy);
    const double L = zxx / W, M = zxy / W, N = zyy / W;
    const double det = E * G - F * F;
    const double K = (L * N - M * M) / det;
    const double H = (E * N - 2 * F * M + G * L) / (2 * det);
    kmax[v] = std::abs(H) + std::sqrt(std::max(H * H - K, 0.0));
  }

  // One-ring median: a single wild fit (a cluster of near-coincident MC vertices) is outvoted.
  std::vector<double> filtered(n, 0.0), window;
  for (Index v = 0; v < n; ++v) {
    window.clear();
    window.push_back(kmax[v]);
    for (Index k = nbr.begin(v); k < nbr.end(v); ++k) window.push_back(kmax[nbr.items[k]]);
    const auto mid = window.begin() + window.size() / 2;
    std::nth_element(window.begin(), mid, window.end());
    filtered[v] = *mid;
  }
  return filtered;
}

double curvature_edge_length(double kmax, double tolerance, double min_length, double max_length) {
  if (!(kmax > 0)) return max_length;
  const double s = 6 * tolerance / kmax - 3 * tolerance * tolerance;
  if (!(s > 0)) return min_length;
  return std::clamp(std::sqrt(s), min_length, max_length);
}

std::vector<double> limit_gradation(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                    std::vector<double> field, double gradation) {
  const std::size_t n = points.size();
  if (field.size() != n) throw std::invalid_argument("limit_gradation: field and points differ in size");
  if (!(gradation >= 0)) throw std::invalid_argument("limit_gradation: gradation must be >= 0");
  check_indices(triangles, n, "limit_gradation");
  const Rows nbr = point_neighbours(triangles, n);

  // Dijkstra from all vertices at once, keyed by the field value: when v is settled its value is
  // final, and it can only lower its neighbours.
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (Index v = 0; v < n; ++v) queue.emplace(field[v], v);
  std::vector<char> done(n, 0);
  while (!queue.empty()) {
    const auto [value, v] = queue.top();
    queue.pop();
    if (done[v] || value > field[v]) continue;
    done[v] = 1;
    for (Index k = nbr.begin(v); k < nbr.end(v); ++k) {
      const Index w = nbr.items[k];
      const double bound = value + gradation * (points[v] - points[w]).norm();
      if (bound < field[w]) {
        field[w] = bound;
        queue.emplace(bound, w);
      }
    }
  }
  return field;
}

std::vector<double> curvature_sizing(const std::vector<Vec3>& points, const std::vector<Triangle>& triangles,
                                     double tolerance, double min_length, double max_length, double gradation) {
  if (!(tolerance > 0)) throw std::invalid_argument("curvature_sizing: tolerance must be > 0");
  if (!(min_length > 0) || !(min_length <= max_length))
    throw std::invalid_argument("curvature_sizing: need 0 < min_length <= max_length");
  if (!(gradation >= 0)) throw std::invalid_argument("curvature_sizing: gradation must be >= 0");
  const std::vector<double> k = max_principal_curvature(points, triangles);
  std::vector<double> size(points.size());
  for (std::size_t v = 0; v < points.size(); ++v) size[v] = curvature_edge_length(k[v], tolerance, min_length, max_length);
  return limit_gradation(points, triangles, std::move(size), gradation);
}

}  // namespace simready
