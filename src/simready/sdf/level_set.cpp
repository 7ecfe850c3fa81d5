#include "simready/sdf/level_set.hpp"

#include "simready/mesh/triangle_bvh.hpp"
#include "simready/mesh/weld.hpp"
#include "simready/sdf/winding_number.hpp"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/GridTransformer.h>
#include <openvdb/tools/LevelSetMeasure.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <atomic>
#include <mutex>
#include <optional>

namespace simready::sdf {

/// What volumeToMesh gives at adaptivity 0.
struct RawIsosurface {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
};

struct LevelSet::Impl {
  openvdb::FloatGrid::Ptr grid;
  /// The isosurface of grid at adaptivity 0 when voxelize already meshed it (to check it closed),
  /// so extract_isosurface need not mesh it again; reset by everything that changes grid.
  std::shared_ptr<const RawIsosurface> isosurface;
};

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

LevelSet wrap(openvdb::FloatGrid::Ptr grid) {
  LevelSet ls;
  ls.impl->grid = std::move(grid);
  return ls;
}

/// The OpenVDB narrow band of unsigned distances (world units) around the soup.
openvdb::FloatGrid::Ptr unsigned_band(const TriangleSoup& soup, const openvdb::math::Transform& xform, double band,
                                      bool signed_by_flood_fill) {
  std::vector<openvdb::Vec3s> points;
  points.reserve(soup.points.size());
  for (const Vec3& p : soup.points) {
    const openvdb::Vec3d ijk = xform.worldToIndex(openvdb::Vec3d(p.x(), p.y(), p.z()));
    points.emplace_back(static_cast<float>(ijk.x()), static_cast<float>(ijk.y()), static_cast<float>(ijk.z()));
  }
  std::vector<openvdb::Vec3I> polygons;
  polygons.reserve(soup.triangles.size());
  for (const Triangle& t : soup.triangles) polygons.emplace_back(t[0], t[1], t[2]);
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(points, polygons);
  const int flags = signed_by_flood_fill ? 0 : openvdb::tools::UNSIGNED_DISTANCE_FIELD;
  return openvdb::tools::meshToVolume<openvdb::FloatGrid>(adapter, xform, static_cast<float>(band),
                                                          static_cast<float>(band), flags);
}

/// Leaf origins (8^3 blocks, index space) within \p margin voxels of a loose edge of the soup: an
/// edge whose uses in its two directions do not cancel (an open boundary, a flipped face, an odd
/// non-manifold fan). Away from loose edges the soup is a closed chain, so its winding number is
/// an integer plus a part that varies slowly, and it changes by exactly one across each triangle.
std::vector<openvdb::Coord> leaves_near_loose_edges(const TriangleBVH& bvh, double voxel_size, double margin) {
  std::vector<std::pair<std::uint64_t, int>> uses;
  uses.reserve(3 * bvh.triangles().size());
  for (const Triangle& t : bvh.triangles())
    for (int k = 0; k < 3; ++k) {
      const Index a = t[k], b = t[(k + 1) % 3];
      if (a == b) continue;
      const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
      uses.emplace_back(key, a < b ? 1 : -1);
    }
  std::sort(uses.begin(), uses.end());
  std::vector<openvdb::Coord> leaves;
  const std::vector<Vec3>& points = bvh.points();
  for (std::size_t i = 0; i < uses.size();) {
    int net = 0;
    std::size_t j = i;
    for (; j < uses.size() && uses[j].first == uses[i].first; ++j) net += uses[j].second;
    if (net != 0) {
      const Vec3& a = points[uses[i].first >> 32];
      const Vec3& b = points[uses[i].first & 0xffffffffu];
      const Vec3 lo = a.cwiseMin(b) / voxel_size - Vec3::Constant(margin);
      const Vec3 hi = a.cwiseMax(b) / voxel_size + Vec3::Constant(margin);
      auto leaf_of = [](double x) { return static_cast<int>(std::floor(x)) & ~7; };
      for (int z = leaf_of(lo.z()); z <= leaf_of(hi.z()); z += 8)
        for (int y = leaf_of(lo.y()); y <= leaf_of(hi.y()); y += 8)
          for (int x = leaf_of(lo.x()); x <= leaf_of(hi.x()); x += 8) leaves.emplace_back(x, y, z);
    }
    i = j;
  }
  std::sort(leaves.begin(), leaves.end());
  leaves.erase(std::unique(leaves.begin(), leaves.end()), leaves.end());
  return leaves;
}

/// The winding numbers at the voxel centres of one 8^3 leaf, from one evaluation and the signed
/// crossings of axis-parallel lines through the leaf with the soup: w changes by -1 where a line
/// leaves through a triangle's front side and by +1 where it enters through it (Jacobson et al.
/// 2013: the solid angle of a triangle jumps by 4 pi across it), so w at every centre is w at the
/// anchor plus the crossings on the path anchor -> z -> y -> x. The path is exact for a closed
/// chain; near open boundaries the smooth part of w drifts, which is why the caller keeps this to
/// leaves away from loose edges and checks a second evaluation at the far end of the paths.
class LeafCrossings {
 public:
  /// \p corners: the triangles meeting the leaf, in index space (voxel units).
  LeafCrossings(const openvdb::Coord& origin, std::vector<std::array<Vec3, 3>> corners)
      : origin_(origin), corners_(std::move(corners)) {}

  /// w at the 512 centres (x fastest) given w at local (ax, ay, az); false when a line passes
  /// within rounding of a triangle's edge or a crossing lands on a centre (the count would be a
  /// guess there).
  bool propagate(int ax, int ay, int az, double w_anchor, std::array<double, 512>& w) {
    auto at = [](int x, int y, int z) { return (z * 8 + y) * 8 + x; };
    // z through the anchor's column, then y through every (ax, *, z), then x through every (*, y, z).
    std::array<double, 8> line;
    if (!along(2, origin_.x() + ax, origin_.y() + ay, origin_.z(), az, w_anchor, line)) return false;
    for (int z = 0; z < 8; ++z) w[at(ax, ay, z)] = line[z];
    for (int z = 0; z < 8; ++z) {
      if (!along(1, origin_.z() + z, origin_.x() + ax, origin_.y(), ay, w[at(ax, ay, z)], line)) return false;
      for (int y = 0; y < 8; ++y) w[at(ax, y, z)] = line[y];
    }
    for (int z = 0; z < 8; ++z)
      for (int y = 0; y < 8; ++y) {
        if (!along(0, origin_.y() + y, origin_.z() + z, origin_.x(), ax, w[at(ax, y, z)], line)) return false;
        for (int x = 0; x < 8; ++x) w[at(x, y, z)] = line[x];
      }
    return true;
  }

 private:
  /// w at the 8 centres of the line along \p axis through (u, v) (the other two index
  /// coordinates, in cyclic order after axis), starting at index coordinate first, given w at
  /// local position start.
  bool along(int axis, double u, double v, int first, int start, double w_start, std::array<double, 8>& out) {
    const int ia = axis, iu = (axis + 1) % 3, iv = (axis + 2) % 3;
    crossings_.clear();
    for (const auto& t : corners_) {
      const double u0 = t[0][iu], u1 = t[1][iu], u2 = t[2][iu];
      const double v0 = t[0][iv], v1 = t[1][iv], v2 = t[2][iv];
      if (std::max({u0, u1, u2}) < u || std::min({u0, u1, u2}) > u) continue;
      if (std::max({v0, v1, v2}) < v || std::min({v0, v1, v2}) > v) continue;
      // Edge functions of (u, v) against the projected triangle; their common sign is the side
      // the line passes the triangle's front from.
      const double e0 = (u1 - u0) * (v - v0) - (v1 - v0) * (u - u0);
      const double e1 = (u2 - u1) * (v - v1) - (v2 - v1) * (u - u1);
      const double e2 = (u0 - u2) * (v - v2) - (v0 - v2) * (u - u2);
      const double l0 = std::hypot(u1 - u0, v1 - v0), l1 = std::hypot(u2 - u1, v2 - v1), l2 = std::hypot(u0 - u2, v0 - v2);
      constexpr double kEdge = 1e-7;  // voxels: closer to an edge than this is a tie
      const bool near0 = std::abs(e0) <= kEdge * l0, near1 = std::abs(e1) <= kEdge * l1, near2 = std::abs(e2) <= kEdge * l2;
      const bool positive = (e0 > 0 || near0) && (e1 > 0 || near1) && (e2 > 0 || near2);
      const bool negative = (e0 < 0 || near0) && (e1 < 0 || near1) && (e2 < 0 || near2);
      if (!positive && !negative) continue;  // clearly outside the projection
      if (near0 || near1 || near2) return false;
      // The crossing's coordinate along the axis, from the triangle's plane.
      const Vec3 n = (t[1] - t[0]).cross(t[2] - t[0]);
      if (n[ia] == 0) return false;
      const double at = t[0][ia] - (n[iu] * (u - t[0][iu]) + n[iv] * (v - t[0][iv])) / n[ia];
      if (std::abs(at - std::round(at)) < kEdge) return false;
      // Moving along +axis through a front side facing +axis leaves the inside: w drops by one.
      crossings_.emplace_back(at, n[ia] > 0 ? -1 : 1);
    }
    for (int k = 0; k < 8; ++k) {
      double w = w_start;
      const double from = first + start, to = first + k;
      for (const auto& [at, jump] : crossings_) {
        if (k > start && at > from && at < to) w += jump;
        if (k < start && at > to && at < from) w -= jump;
      }
      out[k] = w;
    }
    return true;
  }

  openvdb::Coord origin_;
  std::vector<std::array<Vec3, 3>> corners_;
  std::vector<std::pair<double, int>> crossings_;
};

/// Most winding numbers here only decide a side of 0.5, and next to a closed surface w is close
/// to 0 or 1. So they are evaluated coarsely first (FastWindingNumber::evaluate_with documents
/// the error of beta 1.25, at most 0.135 on the data) and again at full accuracy only when the
/// coarse value lands within kCoarseMargin (2.6 times that error) of the threshold.
constexpr double kCoarseBeta = 1.25;
constexpr double kCoarseMargin = 0.35;

/// w at \p query: accurate where it lies within kCoarseMargin of 0.5, coarse but on the right
/// side of 0.5 elsewhere. \p refined, when given, counts the second evaluations.
double winding_for_side(const FastWindingNumber& winding, const Vec3& query, std::atomic<std::size_t>* refined = nullptr) {
  const double coarse = winding.evaluate_with(query, kCoarseBeta);
  if (std::abs(coarse - 0.5) >= kCoarseMargin) return coarse;
  if (refined) ++*refined;
  return winding(query);
}

/// Signs the unsigned band by the winding number.
///
/// In a leaf away from loose edges, w at every voxel follows from one evaluation and the signed
/// crossings of lines through the leaf (LeafCrossings), checked by a second evaluation; a voxel
/// whose w comes out within 0.2 of the threshold is evaluated itself.
///
/// Elsewhere the sign is evaluated only where it is needed. Two neighbouring voxel centres whose
/// distances to the mesh add up to at least the voxel size have no mesh between them, so they
/// share a side. Voxels closer than half a voxel to the mesh are evaluated (in parallel); the sign
/// then spreads breadth-first to the others through such surface-free steps, and any voxel the
/// spread cannot reach is evaluated too. (Caps over holes, where the side changes away from the
/// mesh, are recomputed afterwards by activate_caps.)
/// \return the number of winding-number evaluations; \p leaves_by_crossings receives the number of
/// leaves signed by crossings.
std::size_t sign_band(openvdb::FloatGrid& grid, const FastWindingNumber& winding, double voxel_size,
                      std::size_t* leaves_by_crossings) {
  const float tiny = static_cast<float>(1e-6 * voxel_size);  // no voxel exactly on the isovalue
  // Two neighbours can have the mesh between them when their distances add up to at most the
  // spacing; exactly the spacing for a face parallel to the grid between them, which float
  // rounding can put either side: a margin keeps the side of one from leaking to the other.
  const float near = static_cast<float>(1.1 * voxel_size);
  const float evaluate_below = static_cast<float>(0.5 * voxel_size);  // pins the side next to the mesh
  const openvdb::math::Transform& xform = grid.constTransform();
  const TriangleBVH& bvh = winding.hierarchy();
  auto position_of = [&](const openvdb::Coord& ijk) {
    const openvdb::Vec3d p = xform.indexToWorld(ijk);
    return Vec3(p.x(), p.y(), p.z());
  };
  auto winding_at = [&](const openvdb::Coord& ijk) { return winding(position_of(ijk)); };
  std::atomic<std::size_t> refinements{0};
  auto side_at = [&](const openvdb::Coord& ijk) {
    return winding_for_side(winding, position_of(ijk), &refinements) > 0.5 ? -1.0f : 1.0f;
  };
  // Within 3 voxels of a loose edge the smooth part of w turns around the edge within a leaf.
  const std::vector<openvdb::Coord> loose = leaves_near_loose_edges(bvh, voxel_size, 3.0);
  // Unknown voxels are marked in a mask grid with the band's topology.
  openvdb::BoolGrid::Ptr unknown = openvdb::BoolGrid::create(false);
  unknown->setTransform(grid.transform().copy());
  unknown->tree().topologyUnion(grid.tree());
  std::atomic<std::size_t> evaluations{0}, crossed{0};
  std::vector<openvdb::Coord> queue;  // known voxels the spread starts from
  {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(grid.tree());
    std::vector<char> by_crossings(leaves.leafCount(), 0);
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t leaf_index) {
      std::size_t count = 0;
      auto* mask = unknown->tree().probeLeaf(leaf.origin());
      const openvdb::Coord origin = leaf.origin();
      // Signs by crossings, when the leaf needs evaluations at all and is away from loose edges.
      bool needs = false;
      for (auto it = leaf.cbeginValueOn(); it && !needs; ++it) needs = std::abs(*it) < evaluate_below;
      bool done = false;
      if (needs && !std::binary_search(loose.begin(), loose.end(), origin)) {
        const Vec3 lo = Vec3(origin.x(), origin.y(), origin.z()) * voxel_size;
        const Vec3 hi = lo + Vec3::Constant(7 * voxel_size);
        std::vector<Index> hits;
        bvh.triangles_overlapping(lo - Vec3::Constant(1e-9 * voxel_size), hi + Vec3::Constant(1e-9 * voxel_size), hits);
        std::vector<std::array<Vec3, 3>> corners;
        corners.reserve(hits.size());
        for (Index k : hits) {
          const auto& c = bvh.ordered_corners(k);
          corners.push_back({c[0] / voxel_size, c[1] / voxel_size, c[2] / voxel_size});
        }
        // Anchor: the active voxel farthest from the mesh (w best defined); check: the active
        // voxel farthest from the anchor along the paths.
        openvdb::Coord anchor = origin, check = origin;
        float best = -1;
        for (auto it = leaf.cbeginValueOn(); it; ++it)
          if (std::abs(*it) > best) best = std::abs(*it), anchor = it.getCoord();
        int farthest = -1;
        for (auto it = leaf.cbeginValueOn(); it; ++it) {
          const openvdb::Coord d = it.getCoord() - anchor;
          const int steps = std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z());
          if (steps > farthest) farthest = steps, check = it.getCoord();
        }
        LeafCrossings lines(origin, std::move(corners));
        std::array<double, 512> w;
        const openvdb::Coord a = anchor - origin;
        const double w_anchor = winding_at(anchor);
        count += 2;
        if (lines.propagate(a.x(), a.y(), a.z(), w_anchor, w)) {
          const openvdb::Coord c = check - origin;
          if (std::abs(w[(c.z() * 8 + c.y()) * 8 + c.x()] - winding_at(check)) < 0.1) {
            for (auto it = leaf.beginValueOn(); it; ++it) {
              const float distance = std::max(std::abs(*it), tiny);
              const openvdb::Coord l = it.getCoord() - origin;
              double wv = w[(l.z() * 8 + l.y()) * 8 + l.x()];
              if (std::abs(wv - 0.5) < 0.2) wv = winding_at(it.getCoord()), ++count;
              it.setValue(wv > 0.5 ? -distance : distance);
              if (mask) mask->setValueOff(it.pos());
            }
            done = true;
            by_crossings[leaf_index] = 1;
            ++crossed;
          }
        }
      }
      if (!done) {
        for (auto it = leaf.beginValueOn(); it; ++it) {
          const float distance = std::max(std::abs(*it), tiny);
          if (distance < evaluate_below) {
            it.setValue(side_at(it.getCoord()) * distance);
            if (mask) mask->setValueOff(it.pos());
            ++count;
          } else {
            it.setValue(distance);
          }
        }
      }
      evaluations += count;
    });
    // Seeds in leaf order, so the spread (first come, first served) is deterministic: the voxels
    // evaluated, and the faces of leaves signed by crossings (their insides are all known).
    for (std::size_t i = 0; i < leaves.leafCount(); ++i) {
      const auto& leaf = leaves.leaf(i);
      for (auto it = leaf.cbeginValueOn(); it; ++it) {
        if (by_crossings[i]) {
          const openvdb::Coord l = it.getCoord() - leaf.origin();
          if (l.x() == 0 || l.x() == 7 || l.y() == 0 || l.y() == 7 || l.z() == 0 || l.z() == 7) queue.push_back(it.getCoord());
        } else if (std::abs(*it) < evaluate_below) {
          queue.push_back(it.getCoord());
        }
      }
    }
  }
  if (leaves_by_crossings) *leaves_by_crossings = crossed;
  // Breadth-first spread from the known voxels.
  auto value = grid.getAccessor();
  auto mask = unknown->getAccessor();
  const openvdb::Coord steps[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  auto spread = [&](std::size_t head) {
    for (; head < queue.size(); ++head) {
      const openvdb::Coord u = queue[head];
      const float vu = value.getValue(u);
      for (const openvdb::Coord& step : steps) {
        const openvdb::Coord v = u + step;
        if (!mask.isValueOn(v)) continue;
        const float dv = value.getValue(v);
        if (std::abs(vu) + dv < near) continue;  // the mesh may pass between them
        value.setValueOnly(v, vu < 0 ? -dv : dv);
        mask.setValueOff(v);
        queue.push_back(v);
      }
    }
  };
  spread(0);
  // Pockets the spread could not reach: evaluate one voxel and spread again from it.
  std::size_t extra = 0;
  for (auto it = unknown->cbeginValueOn(); it; ++it) {
    const openvdb::Coord ijk = it.getCoord();
    if (!mask.isValueOn(ijk)) continue;
    value.setValueOnly(ijk, side_at(ijk) * value.getValue(ijk));
    mask.setValueOff(ijk);
    ++extra;
    const std::size_t head = queue.size();
    queue.push_back(ijk);
    spread(head);
  }
  return evaluations + extra + refinements;
}

/// Where the surface the winding number implies runs far from the mesh (a cap over a hole), the
/// narrow band around the mesh does not reach it and the isosurface would end at the band's edge.
/// A lattice of 8-voxel blocks finds those places: a lattice edge whose ends lie on different
/// sides (w above / below 0.5) although no mesh passes between them (their distances to the mesh
/// add up to more than the edge). Those blocks and their neighbours are activated, with values
/// signed by the winding number and sized by the smaller of the distance to the mesh and the
/// distance to the w = 0.5 surface, estimated as |w - 0.5| / |grad w|.
/// 
/// \return the number of voxels added to the band.
std::size_t activate_blocks(openvdb::FloatGrid& grid, const std::vector<openvdb::Coord>& blocks,
                            const FastWindingNumber& winding, double voxel_size, double band);

std::size_t activate_caps(openvdb::FloatGrid& grid, const TriangleSoup& soup, const FastWindingNumber& winding,
                          double voxel_size, double band) {
  constexpr int kBlock = 8;
  const TriangleBVH& bvh = winding.hierarchy();
  BoundingBox box;
  for (const Vec3& p : soup.points) box.extend(p);
  const int margin = static_cast<int>(std::ceil(band)) + kBlock;
  const openvdb::Coord lo(static_cast<int>(std::floor(box.min.x() / voxel_size)) - margin,
                          static_cast<int>(std::floor(box.min.y() / voxel_size)) - margin,
                          static_cast<int>(std::floor(box.min.z() / voxel_size)) - margin);
  const int nx = static_cast<int>(std::ceil((box.max.x() - box.min.x()) / voxel_size + 2 * margin) / kBlock) + 2;
  const int ny = static_cast<int>(std::ceil((box.max.y() - box.min.y()) / voxel_size + 2 * margin) / kBlock) + 2;
  const int nz = static_cast<int>(std::ceil((box.max.z() - box.min.z()) / voxel_size + 2 * margin) / kBlock) + 2;
  auto lattice_index = [&](int a, int b, int c) { return (static_cast<std::size_t>(c) * ny + b) * nx + a; };
  auto lattice_point = [&](int a, int b, int c) {
    return Vec3((lo.x() + kBlock * a) * voxel_size, (lo.y() + kBlock * b) * voxel_size, (lo.z() + kBlock * c) * voxel_size);
  };
  const std::size_t count = static_cast<std::size_t>(nx) * ny * nz;
  std::vector<float> w(count), d(count);
  tbb::parallel_for(std::size_t(0), count, [&](std::size_t i) {
    const int a = static_cast<int>(i % nx), b = static_cast<int>((i / nx) % ny), c = static_cast<int>(i / (std::size_t(nx) * ny));
    const Vec3 p = lattice_point(a, b, c);
    w[i] = static_cast<float>(winding_for_side(winding, p));  // only its side is compared
    // Only "farther than a lattice edge or not" matters: a bounded query prunes most of the tree.
    const TriangleBVH::Hit hit = bvh.closest_point(p, kBlock * voxel_size);
    d[i] = static_cast<float>(hit.triangle == kNone ? kBlock * voxel_size : std::sqrt(hit.squared_distance));
  });
  // Blocks (lattice cells) next to an unexplained crossing, dilated by one block.
  std::vector<char> marked(count, 0);
  const double edge = kBlock * voxel_size;
  auto mark_around_edge = [&](int a, int b, int c, int axis) {
    // The four cells sharing the lattice edge from (a,b,c) along axis, each dilated by one.
    for (int u = -2; u <= 1; ++u)
      for (int v = -2; v <= 1; ++v)
        for (int t = -1; t <= 1; ++t) {
          int ca = a, cb = b, cc = c;
          if (axis == 0) { ca += t; cb += u; cc += v; }
          if (axis == 1) { ca += u; cb += t; cc += v; }
          if (axis == 2) { ca += u; cb += v; cc += t; }
          if (ca >= 0 && cb >= 0 && cc >= 0 && ca < nx && cb < ny && cc < nz) marked[lattice_index(ca, cb, cc)] = 1;
        }
  };
  for (int c = 0; c < nz; ++c)
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a) {
        const std::size_t i = lattice_index(a, b, c);
        const int step[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
        for (int axis = 0; axis < 3; ++axis) {
          const int a2 = a + step[axis][0], b2 = b + step[axis][1], c2 = c + step[axis][2];
          if (a2 >= nx || b2 >= ny || c2 >= nz) continue;
          const std::size_t j = lattice_index(a2, b2, c2);
          if ((w[i] > 0.5f) != (w[j] > 0.5f) && d[i] + d[j] > edge) mark_around_edge(a, b, c, axis);
        }
      }
  std::vector<openvdb::Coord> blocks;
  for (int c = 0; c < nz; ++c)
    for (int b = 0; b < ny; ++b)
      for (int a = 0; a < nx; ++a)
        if (marked[lattice_index(a, b, c)]) blocks.emplace_back(lo.x() + kBlock * a, lo.y() + kBlock * b, lo.z() + kBlock * c);
  return activate_blocks(grid, blocks, winding, voxel_size, band);
}

/// Activates every voxel of the given 8^3 blocks (origins in index space) with values signed by
/// the winding number and sized by the smaller of the distance to the mesh and the distance to the
/// w = 0.5 surface, estimated as |w - 0.5| / |grad w|. \return the number of voxels added.
std::size_t activate_blocks(openvdb::FloatGrid& grid, const std::vector<openvdb::Coord>& blocks,
                            const FastWindingNumber& winding, double voxel_size, double band) {
  constexpr int kBlock = 8;
  if (blocks.empty()) return 0;
  const TriangleBVH& bvh = winding.hierarchy();
  const float background = static_cast<float>(band * voxel_size);
  // w at every voxel of the blocks and one voxel around them (for its gradient), each evaluated
  // once although neighbouring blocks share those aprons: a sparse grid holds them.
  openvdb::FloatGrid::Ptr w = openvdb::FloatGrid::create(0.0f);
  for (const openvdb::Coord& origin : blocks)
    w->tree().sparseFill(openvdb::CoordBBox(origin.offsetBy(-1), origin.offsetBy(kBlock)), 0.0f, true);
  w->tree().voxelizeActiveTiles();
  auto position_of = [voxel_size](const openvdb::Coord& c) {
    return Vec3(c.x() * voxel_size, c.y() * voxel_size, c.z() * voxel_size);
  };
  // Coarsely first (a third of the cost; see winding_for_side), then accurately where the value
  // lands near 0.5 and at those voxels' face neighbours: every voxel whose sign, or whose distance
  // to the w = 0.5 surface through its gradient, shapes the isosurface. Farther voxels keep the
  // coarse value, on the right side of 0.5, and take the smaller distance to the mesh.
  openvdb::MaskGrid::Ptr near_half = openvdb::MaskGrid::create();
  {
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(w->tree());
    std::mutex merging;
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
      openvdb::MaskGrid::TreeType local;
      for (auto it = leaf.beginValueOn(); it; ++it) {
        const float coarse = static_cast<float>(winding.evaluate_with(position_of(it.getCoord()), kCoarseBeta));
        it.setValue(coarse);
        if (std::abs(coarse - 0.5) < kCoarseMargin) local.setValueOn(it.getCoord());
      }
      if (local.empty()) return;
      const std::lock_guard<std::mutex> lock(merging);
      near_half->tree().topologyUnion(local);
    });
  }
  openvdb::tools::dilateActiveValues(near_half->tree(), 1, openvdb::tools::NN_FACE, openvdb::tools::IGNORE_TILES);
  near_half->tree().topologyIntersection(w->tree());
  std::vector<openvdb::Coord> refine;
  refine.reserve(near_half->activeVoxelCount());
  for (auto it = near_half->cbeginValueOn(); it; ++it) refine.push_back(it.getCoord());
  std::vector<float> accurate(refine.size());
  tbb::parallel_for(std::size_t(0), refine.size(),
                    [&](std::size_t i) { accurate[i] = static_cast<float>(winding(position_of(refine[i]))); });
  {
    auto accessor = w->getAccessor();
    for (std::size_t i = 0; i < refine.size(); ++i) accessor.setValueOnly(refine[i], accurate[i]);
  }
  // Values of every voxel of the blocks, computed in parallel, written serially. A voxel already
  // in the band keeps its distance to the mesh (exact there, or already the smaller of the two).
  std::vector<std::array<float, kBlock * kBlock * kBlock>> values(blocks.size());
  tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t k) {
    const openvdb::Coord origin = blocks[k];
    auto wn = w->getConstAccessor();
    auto band_value = grid.getConstAccessor();
    for (int z = 0; z < kBlock; ++z)
      for (int y = 0; y < kBlock; ++y)
        for (int x = 0; x < kBlock; ++x) {
          const openvdb::Coord c = origin.offsetBy(x, y, z);
          const double wc = wn.getValue(c);
          const Vec3 gradient(wn.getValue(c.offsetBy(1, 0, 0)) - wn.getValue(c.offsetBy(-1, 0, 0)),
                              wn.getValue(c.offsetBy(0, 1, 0)) - wn.getValue(c.offsetBy(0, -1, 0)),
                              wn.getValue(c.offsetBy(0, 0, 1)) - wn.getValue(c.offsetBy(0, 0, -1)));
          const double slope = gradient.norm() / (2 * voxel_size);
          const double to_cap = slope > 0 ? std::abs(wc - 0.5) / slope : background;
          float known = 0;
          const bool in_band = band_value.probeValue(c, known) && std::abs(known) < background;
          const Vec3 p(c.x() * voxel_size, c.y() * voxel_size, c.z() * voxel_size);
          const double to_mesh = in_band ? std::abs(known) : std::sqrt(bvh.closest_point(p, background).squared_distance);
          const double magnitude = std::max(std::min({to_cap, to_mesh, double(background)}), 1e-6 * voxel_size);
          values[k][(z * kBlock + y) * kBlock + x] = static_cast<float>(wc > 0.5 ? -magnitude : magnitude);
        }
  });
  std::size_t added = 0;
  auto accessor = grid.getAccessor();
  for (std::size_t k = 0; k < blocks.size(); ++k)
    for (int z = 0; z < kBlock; ++z)
      for (int y = 0; y < kBlock; ++y)
        for (int x = 0; x < kBlock; ++x) {
          const openvdb::Coord ijk = blocks[k].offsetBy(x, y, z);
          added += !accessor.isValueOn(ijk);
          accessor.setValueOn(ijk, values[k][(z * kBlock + y) * kBlock + x]);
        }
  return added;
}

std::shared_ptr<const RawIsosurface> mesh_isosurface(const openvdb::FloatGrid& grid) {
  auto mesh = std::make_shared<RawIsosurface>();
  openvdb::tools::volumeToMesh(grid, mesh->points, mesh->triangles, mesh->quads, 0.0, 0.0);
  return mesh;
}

/// Origins of the 8^3 blocks (and their neighbours) holding an open edge of the isosurface.
std::vector<openvdb::Coord> blocks_around_open_edges(const openvdb::FloatGrid& grid, const RawIsosurface& mesh) {
  const auto& points = mesh.points;
  // Edges grouped by their smaller end, by a counting sort: linear, where a comparison sort of
  // the ~2 million edges of a large isosurface took a tenth of a second.
  std::vector<Index> first(points.size() + 1, 0);
  auto for_each_edge = [&](auto&& visit) {
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) visit(t[k], t[(k + 1) % 3]);
    for (const auto& q : mesh.quads)
      for (int k = 0; k < 4; ++k) visit(q[k], q[(k + 1) % 4]);
  };
  for_each_edge([&](Index a, Index b) { ++first[std::min(a, b) + 1]; });
  for (std::size_t i = 1; i < first.size(); ++i) first[i] += first[i - 1];
  std::vector<Index> other(first.back()), cursor(first.begin(), first.end() - 1);
  for_each_edge([&](Index a, Index b) { other[cursor[std::min(a, b)]++] = std::max(a, b); });
  std::vector<openvdb::Coord> blocks;
  const openvdb::math::Transform& xform = grid.constTransform();
  for (std::size_t a = 0; a + 1 < first.size(); ++a) {
    const auto begin = other.begin() + first[a], end = other.begin() + first[a + 1];
    std::sort(begin, end);  // a handful of edges per point
    for (auto i = begin; i != end;) {
      auto j = i + 1;
      while (j != end && *j == *i) ++j;
      if (j - i == 1) {  // used by one face only: the isosurface ends there
        const openvdb::Coord ijk = xform.worldToIndexCellCentered(openvdb::Vec3d(points[a]));
        const openvdb::Coord origin(ijk.x() & ~7, ijk.y() & ~7, ijk.z() & ~7);
        for (int dz = -8; dz <= 8; dz += 8)
          for (int dy = -8; dy <= 8; dy += 8)
            for (int dx = -8; dx <= 8; dx += 8) blocks.push_back(origin.offsetBy(dx, dy, dz));
      }
      i = j;
    }
  }
  std::sort(blocks.begin(), blocks.end());
  blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
  return blocks;
}

}  // namespace

LevelSet::LevelSet() : impl(std::make_unique<Impl>()) {}
LevelSet::~LevelSet() = default;
LevelSet::LevelSet(LevelSet&&) noexcept = default;
LevelSet& LevelSet::operator=(LevelSet&&) noexcept = default;

double LevelSet::voxel_size() const { return impl->grid ? impl->grid->voxelSize().x() : 0.0; }
std::size_t LevelSet::active_voxels() const { return impl->grid ? impl->grid->activeVoxelCount() : 0; }
std::size_t LevelSet::memory_bytes() const { return impl->grid ? impl->grid->memUsage() : 0; }

bool LevelSet::empty() const {
  if (!impl->grid) return true;
  for (auto it = impl->grid->cbeginValueAll(); it; ++it)
    if (*it < 0) return false;
  return true;
}

double LevelSet::enclosed_volume() const {
  if (!impl->grid || empty()) return 0.0;
  return openvdb::tools::levelSetVolume(*impl->grid, true);
}

void LevelSet::for_each_active(const std::function<void(const Vec3& position, double value)>& visit) const {
  if (!impl->grid) return;
  const openvdb::math::Transform& xform = impl->grid->constTransform();
  for (auto it = impl->grid->cbeginValueOn(); it; ++it) {
    if (!it.isVoxelValue()) continue;
    const openvdb::Vec3d w = xform.indexToWorld(it.getCoord());
    visit(Vec3(w.x(), w.y(), w.z()), *it);
  }
}

LevelSet LevelSet::copy() const {
  LevelSet out = wrap(impl->grid ? impl->grid->deepCopy() : nullptr);
  out.impl->isosurface = impl->isosurface;
  return out;
}

LevelSet voxelize(const TriangleSoup& soup, double voxel_size, double band_voxels, VoxelizeStats* stats) {
  initialize_openvdb();
  const auto xform = openvdb::math::Transform::createLinearTransform(voxel_size);
  auto t0 = Clock::now();
  // The winding number's hierarchy is built on one thread while OpenVDB computes the distances on
  // the others: the build is serial, and the sign needs both.
  std::optional<FastWindingNumber> built;
  tbb::task_group building;
  building.run([&] { built.emplace(soup.points, soup.triangles); });
  openvdb::FloatGrid::Ptr grid = unsigned_band(soup, *xform, band_voxels, false);
  const double distance_seconds = seconds_since(t0);

  // Sign from the winding number: by line crossings from one evaluation per leaf away from loose
  // edges, by evaluations next to the mesh and a spread elsewhere (sign_band).
  t0 = Clock::now();
  building.wait();
  const FastWindingNumber& winding = *built;
  std::size_t leaves_by_crossings = 0;
  const std::size_t evaluated = sign_band(*grid, winding, voxel_size, &leaves_by_crossings);
  const auto caps_start = Clock::now();
  const std::size_t cap_voxels = activate_caps(*grid, soup, winding, voxel_size, band_voxels);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  // Inactive tiles and voxels take the sign of the band around them.
  openvdb::tools::signedFloodFill(grid->tree());
  // Where the isosurface still ends (a cap the lattice missed, passing next to inactive voxels),
  // activate the blocks around its open edges and try again.
  const double caps_seconds = seconds_since(caps_start);
  const auto repair_start = Clock::now();
  std::size_t repair_voxels = 0;
  int repair_rounds = 0;
  std::shared_ptr<const RawIsosurface> closed;  // the isosurface, once it has no open edge
  for (int round = 0; round < 6; ++round) {
    auto mesh = mesh_isosurface(*grid);
    const std::vector<openvdb::Coord> blocks = blocks_around_open_edges(*grid, *mesh);
    if (blocks.empty()) {
      closed = std::move(mesh);
      break;
    }
    ++repair_rounds;
    repair_voxels += activate_blocks(*grid, blocks, winding, voxel_size, band_voxels);
    openvdb::tools::signedFloodFill(grid->tree());
  }
  const double sign_seconds = seconds_since(t0);
  if (stats) {
    stats->active_voxels = grid->activeVoxelCount();
    stats->distance_seconds = distance_seconds;
    stats->sign_seconds = sign_seconds;
    stats->caps_seconds = caps_seconds;
    stats->repair_seconds = seconds_since(repair_start);
    stats->repair_rounds = repair_rounds;
    stats->leaves_by_crossings = leaves_by_crossings;
    stats->cap_voxels = cap_voxels + repair_voxels;
    stats->winding_evaluations = evaluated;
  }
  LevelSet level_set = wrap(grid);
  level_set.impl->isosurface = std::move(closed);
  return level_set;
}

LevelSet voxelize_with_flood_fill_sign(const TriangleSoup& soup, double voxel_size, double band_voxels) {
  initialize_openvdb();
  const auto xform = openvdb::math::Transform::createLinearTransform(voxel_size);
  openvdb::FloatGrid::Ptr grid = unsigned_band(soup, *xform, band_voxels, true);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  return wrap(grid);
}

namespace {

/// Active voxels of the band's two sides over the surface, with margin for curvature and corners.
double estimate_band_voxels(double surface_area, double voxel_size, double band_voxels) {
  return 1.5 * (2.0 * band_voxels + 1.0) * surface_area / (voxel_size * voxel_size);
}

}  // namespace

std::size_t estimate_voxelize_bytes(double surface_area, double voxel_size, double band_voxels) {
  // ~4 bytes per value in partly filled 8^3 leaves (x4 fill factor), plus meshToVolume's
  // intermediate index and mask grids, plus a fixed share for the hierarchy and the process.
  return static_cast<std::size_t>(estimate_band_voxels(surface_area, voxel_size, band_voxels) * 40.0) + (std::size_t(64) << 20);
}

std::size_t estimate_level_set_bytes(double surface_area, double voxel_size, double band_voxels) {
  // Float values in partly filled leaves, with their masks.
  return static_cast<std::size_t>(estimate_band_voxels(surface_area, voxel_size, band_voxels) * 10.0);
}

namespace {

/// b in a's voxels: a deep copy when the transforms agree, a level-set rebuild otherwise.
openvdb::FloatGrid::Ptr matched_copy(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
  if (a.constTransform() == b.constTransform()) return b.deepCopy();
  openvdb::FloatGrid::Ptr out = openvdb::FloatGrid::create(a.background());
  out->setTransform(a.constTransform().copy());
  out->setGridClass(openvdb::GRID_LEVEL_SET);
  openvdb::tools::resampleToMatch<openvdb::tools::BoxSampler>(b, *out);
  return out;
}

}  // namespace

void csg_union(LevelSet& a, const LevelSet& b) {
  auto other = matched_copy(*a.impl->grid, *b.impl->grid);
  openvdb::tools::csgUnion(*a.impl->grid, *other);
  a.impl->isosurface.reset();
}

void csg_intersection(LevelSet& a, const LevelSet& b) {
  auto other = matched_copy(*a.impl->grid, *b.impl->grid);
  openvdb::tools::csgIntersection(*a.impl->grid, *other);
  a.impl->isosurface.reset();
}

void csg_difference(LevelSet& a, const LevelSet& b, double clearance) {
  auto other = matched_copy(*a.impl->grid, *b.impl->grid);
  if (clearance > 0) {
    // Grow b by the clearance: inside the narrow band a signed distance shifts exactly.
    const float shift = static_cast<float>(clearance);
    openvdb::tree::LeafManager<openvdb::FloatTree> leaves(other->tree());
    leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, std::size_t) {
      for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(*it - shift);
    });
  }
  openvdb::tools::csgDifference(*a.impl->grid, *other);
  a.impl->isosurface.reset();
}

LevelSet resampled(const LevelSet& level_set, const LevelSet& like) {
  if (!level_set.impl->grid || !like.impl->grid) return LevelSet();
  return wrap(matched_copy(*like.impl->grid, *level_set.impl->grid));
}

void rebuild(LevelSet& level_set, double band_voxels) {
  if (!level_set.impl->grid) return;
  const float band = static_cast<float>(band_voxels);
  openvdb::FloatGrid::Ptr rebuilt = openvdb::tools::levelSetRebuild(*level_set.impl->grid, 0.0f, band, band);
  rebuilt->setGridClass(openvdb::GRID_LEVEL_SET);
  level_set.impl->grid = rebuilt;
  level_set.impl->isosurface.reset();
}

TriangleSoup extract_isosurface(const LevelSet& level_set, double adaptivity) {
  TriangleSoup soup;
  if (!level_set.impl->grid) return soup;
  std::shared_ptr<const RawIsosurface> mesh = level_set.impl->isosurface;
  if (adaptivity != 0.0 || !mesh) {
    auto fresh = std::make_shared<RawIsosurface>();
    openvdb::tools::volumeToMesh(*level_set.impl->grid, fresh->points, fresh->triangles, fresh->quads, 0.0, adaptivity);
    mesh = std::move(fresh);
  }
  const auto& points = mesh->points;
  const auto& triangles = mesh->triangles;
  const auto& quads = mesh->quads;
  soup.points.reserve(points.size());
  for (const auto& p : points) soup.points.emplace_back(p.x(), p.y(), p.z());
  soup.triangles.reserve(triangles.size() + 2 * quads.size());
  for (const auto& t : triangles) soup.triangles.push_back({t[0], t[1], t[2]});
  for (const auto& q : quads) {
    const double d02 = (soup.points[q[0]] - soup.points[q[2]]).squaredNorm();
    const double d13 = (soup.points[q[1]] - soup.points[q[3]]).squaredNorm();
    if (d02 <= d13) {
      soup.triangles.push_back({q[0], q[1], q[2]});
      soup.triangles.push_back({q[0], q[2], q[3]});
    } else {
      soup.triangles.push_back({q[0], q[1], q[3]});
      soup.triangles.push_back({q[1], q[2], q[3]});
    }
  }
  // Marching cubes can emit coincident vertices (crossings at a voxel corner), leaving zero-area
  // triangles: merge them and drop the triangles that collapse to an edge, whose neighbours then
  // meet directly; unless merging joins two sheets at a point (a non-manifold result).
  {
    Mesh m;
    m.points = soup.points;
    m.part_names = {"isosurface"};
    for (const Triangle& t : soup.triangles) m.add_face(t.data(), nullptr, 3, 0, kNone);
    if (weld_points(m) > 0) {
      std::vector<Triangle> kept;
      for (std::size_t f = 0; f < m.num_faces(); ++f) {
        const Triangle t{m.corner_point[3 * f], m.corner_point[3 * f + 1], m.corner_point[3 * f + 2]};
        if (t[0] != t[1] && t[1] != t[2] && t[0] != t[2]) kept.push_back(t);
      }
      const TopologyStats welded = analyze_topology(kept, m.points.size());
      if (welded.non_manifold_edges == 0 && welded.non_manifold_vertices == 0 && welded.boundary_edges == 0) {
        soup.points = std::move(m.points);
        soup.triangles = std::move(kept);
      }
    }
  }
  // Outward orientation: positive enclosed volume.
  double volume6 = 0;
  for (const Triangle& t : soup.triangles)
    volume6 += soup.points[t[0]].dot(soup.points[t[1]].cross(soup.points[t[2]]));
  if (volume6 < 0)
    for (Triangle& t : soup.triangles) std::swap(t[1], t[2]);
  return soup;
}

}  // namespace simready::sdf
