#include "simready/mesh/orientation.hpp"

#include "simready/sdf/winding_number.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <queue>

namespace simready {
namespace {

struct EdgeUse {
  Index lo, hi, triangle;
  bool forward;  // the triangle runs lo -> hi
};

}  // namespace

OrientationRepair orient_consistently(const std::vector<Vec3>& points, std::vector<Triangle>& triangles) {
  OrientationRepair repair;
  const std::size_t n = triangles.size();
  std::vector<EdgeUse> uses;
  uses.reserve(3 * n);
  for (Index t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = triangles[t][k], b = triangles[t][(k + 1) % 3];
      if (a != b) uses.push_back({std::min(a, b), std::max(a, b), t, a < b});
    }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) { return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi; });
  // Neighbours through manifold edges, with "same direction" meaning one of them is flipped.
  std::vector<std::vector<std::pair<Index, bool>>> neighbours(n);
  for (std::size_t i = 0; i + 1 < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].lo == uses[i].lo && uses[j].hi == uses[i].hi) ++j;
    if (j - i == 2) {
      const bool disagree = uses[i].forward == uses[i + 1].forward;
      neighbours[uses[i].triangle].emplace_back(uses[i + 1].triangle, disagree);
      neighbours[uses[i + 1].triangle].emplace_back(uses[i].triangle, disagree);
    }
    i = j;
  }
  // Breadth-first over each patch: flip relative to the seed, then keep the majority.
  std::vector<signed char> relative(n, -1);
  std::vector<Index> patch;
  for (Index seed = 0; seed < n; ++seed) {
    if (relative[seed] != -1) continue;
    patch.clear();
    relative[seed] = 0;
    std::queue<Index> queue;
    queue.push(seed);
    while (!queue.empty()) {
      const Index t = queue.front();
      queue.pop();
      patch.push_back(t);
      for (const auto& [u, disagree] : neighbours[t])
        if (relative[u] == -1) {
          relative[u] = static_cast<signed char>(relative[t] ^ static_cast<int>(disagree));
          queue.push(u);
        }
    }
    const auto against = static_cast<std::size_t>(std::count_if(patch.begin(), patch.end(), [&](Index t) { return relative[t] == 1; }));
    const bool flip_ones = against * 2 <= patch.size();
    for (Index t : patch)
      if ((relative[t] == 1) == flip_ones) {
        std::swap(triangles[t][1], triangles[t][2]);
        ++repair.flipped_in_patches;
      }
  }

  // Whole components: outward unless enclosed by the others (then they bound a cavity).
  std::size_t count = 0;
  const std::vector<Index> component = triangle_components(triangles, points.size(), &count);
  if (count == 0) return repair;
  std::vector<double> volume(count, 0.0);
  for (Index t = 0; t < n; ++t) {
    const Triangle& tri = triangles[t];
    volume[component[t]] += points[tri[0]].dot(points[tri[1]].cross(points[tri[2]]));
  }
  std::vector<Triangle> outward;
  for (Index t = 0; t < n; ++t)
    if (volume[component[t]] > 0) outward.push_back(triangles[t]);
  std::unique_ptr<FastWindingNumber> enclosing;
  if (!outward.empty()) enclosing = std::make_unique<FastWindingNumber>(points, outward);
  std::vector<char> flip(count, 0);
  for (std::size_t c = 0; c < count; ++c) {
    if (volume[c] >= 0) continue;
    // One point of the component decides whether the outward shells enclose it.
    Index probe = kNone;
    for (Index t = 0; t < n && probe == kNone; ++t)
      if (component[t] == c) probe = triangles[t][0];
    const bool enclosed = enclosing && (*enclosing)(points[probe]) > 0.5;
    if (enclosed) {
      ++repair.cavities_kept;
    } else {
      flip[c] = 1;
      ++repair.inverted_components;
    }
  }
  for (Index t = 0; t < n; ++t)
    if (flip[component[t]]) std::swap(triangles[t][1], triangles[t][2]);
  return repair;
}

}  // namespace simready
