#include "simready/remesh/remesh.hpp"

#include "simready/mesh/triangle_bvh.hpp"

#include "simready/mesh/intersections.hpp"
#include "simready/remesh/halfedge_mesh.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace simready {
namespace {

constexpr double kPi = 3.14159265358979323846;
/// An operation is refused when it turns a triangle's normal by more than this (60 degrees):
/// beyond it a triangle has folded over or the surface shape changed, not just its sampling.
const double kMaxTurnCos = std::cos(60.0 * kPi / 180.0);
/// Quality flips may only bend the surface a little: they change no vertex, so any normal change
/// is a change of the shape that projection cannot undo.
const double kQualityFlipTurnCos = std::cos(20.0 * kPi / 180.0);
/// Twice the area over the squared longest edge below this counts as degenerate (a needle of
/// about 0.6 degrees, or a cap of 179 degrees): no operation may create such a triangle. It has no
/// reliable normal, and closest-point projection onto a crease of a piecewise-flat reference
/// would otherwise happily line vertices up along the crease.
constexpr double kDegenerateRatio = 1e-2;
/// The repair (see Remesher::repair) turns triangles by up to this (90 degrees) when the usual
/// limit leaves no way to fix a bad one.
const double kRepairTurnCos = std::cos(90.0 * kPi / 180.0);
/// Smallest gain in the smallest angle (radians) for a repair operation.
constexpr double kRepairGain = 1e-6;
/// The same for a vertex move (which could otherwise creep by tiny steps).
constexpr double kRepairMoveGain = 1e-3;
/// Longest edge a repair collapse may create, relative to L.
constexpr double kRepairMaxFactor = 1.6;
/// A star whose triangles deviate from their mean normal by more than this (45 degrees) is
/// crumpled (noise, tiny features below L): per-triangle normal tests say nothing about folds
/// there, so operations in such places are also checked for local self-intersections, exactly.
const double kSuspiciousCos = std::cos(45.0 * kPi / 180.0);

/// Twice the area, as a vector along the normal.
inline Vec3 area_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

inline bool degenerate(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& n) {
  const double l2 = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
  return n.squaredNorm() <= kDegenerateRatio * kDegenerateRatio * l2 * l2;
}

/// True when the angle between the (unnormalized) normals is below acos(cos_limit).
inline bool turn_ok(const Vec3& n_new, const Vec3& n_ref, double cos_limit) {
  const double d = n_new.dot(n_ref);
  const double bound = cos_limit * cos_limit * n_new.squaredNorm() * n_ref.squaredNorm();
  if (cos_limit >= 0) return d > 0 && d * d >= bound;
  return d > 0 || d * d < bound;  // a limit beyond 90 degrees
}

/// Cosine of the angle between two unnormalized vectors (1 when either is zero).
inline double cos_between(const Vec3& a, const Vec3& b) {
  const double d = a.norm() * b.norm();
  return d > 0 ? a.dot(b) / d : 1.0;
}

/// Smallest interior angle, radians.
inline double min_angle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  const double cr = ab.cross(ac).norm();
  const double A = std::atan2(cr, ab.dot(ac));
  const double B = std::atan2(cr, -ab.dot(bc));
  return std::min({A, B, kPi - A - B});
}

/// What a repair operation (Remesher::repair) improves: the number of degenerate triangles
/// among those it changes, then their smallest angle.
struct RepairScore {
  int degenerate_count = 0;
  double smallest = kPi;         ///< angle of all the triangles
  double smallest_proper = kPi;  ///< angle of the non-degenerate ones

  void add(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double angle = min_angle(a, b, c);
    smallest = std::min(smallest, angle);
    if (degenerate(a, b, c, area_normal(a, b, c))) ++degenerate_count;
    else smallest_proper = std::min(smallest_proper, angle);
  }
  /// Whether this (the triangles after an operation) beats \p old (before it): fewer degenerate
  /// triangles without new proper ones below min(old's, \p threshold), or as many and a larger
  /// smallest angle by \p gain. Either way every accepted operation improves the mesh's sorted
  /// angle list, so repairing terminates.
  bool beats(const RepairScore& old, double threshold, double gain) const {
    if (degenerate_count != old.degenerate_count)
      return degenerate_count < old.degenerate_count && smallest_proper >= std::min(old.smallest_proper, threshold);
    return smallest > old.smallest + gain;
  }
  /// Order of two candidates for the same repair.
  bool preferable_to(const RepairScore& other) const {
    return degenerate_count != other.degenerate_count ? degenerate_count < other.degenerate_count : smallest > other.smallest;
  }
};

/// The triangles around an operation, as it would leave them, for an exact self-intersection
/// test (intersecting_triangle_pairs): the new star and the ring of triangles around it. Only
/// used at crumpled places (see kSuspiciousCos), so its allocations stay out of the common path.
class LocalPatch {
 public:
  void begin(const HalfedgeMesh& m) {
    if (vertex_stamp_.size() < m.num_vertices()) {
      vertex_stamp_.resize(m.num_vertices(), 0);
      local_.resize(m.num_vertices());
    }
    if (face_stamp_.size() < m.num_faces()) face_stamp_.resize(m.num_faces(), 0);
    ++stamp_;
    points_.clear();
    triangles_.clear();
    is_new_.clear();
    centre_.clear();
  }

  /// Vertices a and b (b may be kNone) become one vertex at q: a collapse, or a move of a.
  void merge(const HalfedgeMesh& m, Index a, Index b, const Vec3& q) {
    const Index c = static_cast<Index>(points_.size());
    points_.push_back(q);
    for (Index v : {a, b}) {
      if (v == kNone) continue;
      vertex_stamp_[v] = stamp_;
      local_[v] = c;
      centre_.push_back(v);
    }
    // The changed triangles (those at a or b, except the ones that vanish with edge a-b).
    for (Index v : centre_)
      m.for_each_outgoing(v, [&](Index x) {
        const Index f = m.face(x);
        if (f == kNone || face_stamp_[f] == stamp_) return;
        face_stamp_[f] = stamp_;
        const Triangle t = m.face_vertices(f);
        if (b != kNone && std::count(t.begin(), t.end(), a) && std::count(t.begin(), t.end(), b)) return;
        add(m, t, true);
      });
    add_surroundings(m);
  }

  /// Edge e flipped.
  void flip(const HalfedgeMesh& m, Index e) {
    const Index h = 2 * e, o = h + 1;
    const Index a = m.to_vertex(o), b = m.to_vertex(h), c = m.to_vertex(m.next(h)), d = m.to_vertex(m.next(o));
    face_stamp_[m.face(h)] = face_stamp_[m.face(o)] = stamp_;
    add(m, {a, d, c}, true);
    add(m, {d, b, c}, true);
    centre_ = {a, b, c, d};
    add_surroundings(m);
  }

  /// True when no new triangle intersects another triangle of the patch. A floating-point
  /// separating-plane filter settles almost every pair; only when one is in doubt does the
  /// exact test run on the whole patch.
  bool intersection_free() const {
    bool doubt = false;
    for (std::size_t i = 0; i < triangles_.size() && !doubt; ++i) {
      if (!is_new_[i]) continue;
      for (std::size_t j = 0; j < triangles_.size() && !doubt; ++j)
        if (j != i && !(is_new_[j] && j < i)) doubt = may_intersect(triangles_[i], triangles_[j]);
    }
    if (!doubt) return true;
    for (const auto& [i, j] : intersecting_triangle_pairs(points_, triangles_))
      if (is_new_[i] || is_new_[j]) return false;
    return true;
  }

 private:
  /// Whether the vertices of q not shared with t lie strictly on one side of t's plane, with a
  /// margin far above rounding. Then q meets t's plane at most in the shared vertices or edge,
  /// which is where the two may touch.
  bool one_side(const Triangle& t, const Triangle& q) const {
    const Vec3& t0 = points_[t[0]];
    const Vec3 n = (points_[t[1]] - t0).cross(points_[t[2]] - t0);
    const double nn = n.norm();
    if (!(nn > 0)) return false;
    const double diameter = std::max((points_[t[1]] - t0).norm(), (points_[t[2]] - t0).norm());
    int sign = 0;
    for (Index v : q) {
      if (v == t[0] || v == t[1] || v == t[2]) continue;
      const Vec3 d = points_[v] - t0;
      const double side = n.dot(d);
      if (std::abs(side) <= 1e-9 * nn * (d.norm() + diameter)) return false;
      const int s = side > 0 ? 1 : -1;
      if (sign != 0 && s != sign) return false;
      sign = s;
    }
    return sign != 0;
  }

  /// Conservative: false only when a and b certainly meet in nothing but shared vertices/edge.
  bool may_intersect(const Triangle& a, const Triangle& b) const {
    int shared = 0;
    for (Index u : a)
      for (Index v : b) shared += u == v;
    if (shared == 3) return false;  // the same triangle twice is not a crossing (and cannot arise)
    if (shared == 0) {
      for (int axis = 0; axis < 3; ++axis) {
        const double alo = std::min({points_[a[0]][axis], points_[a[1]][axis], points_[a[2]][axis]});
        const double ahi = std::max({points_[a[0]][axis], points_[a[1]][axis], points_[a[2]][axis]});
        const double blo = std::min({points_[b[0]][axis], points_[b[1]][axis], points_[b[2]][axis]});
        const double bhi = std::max({points_[b[0]][axis], points_[b[1]][axis], points_[b[2]][axis]});
        if (ahi < blo || bhi < alo) return false;
      }
    }
    return !one_side(a, b) && !one_side(b, a);
  }

  Index local(const HalfedgeMesh& m, Index v) {
    if (vertex_stamp_[v] != stamp_) {
      vertex_stamp_[v] = stamp_;
      local_[v] = static_cast<Index>(points_.size());
      points_.push_back(m.point(v));
    }
    return local_[v];
  }
  void add(const HalfedgeMesh& m, const Triangle& t, bool is_new) {
    triangles_.push_back({local(m, t[0]), local(m, t[1]), local(m, t[2])});
    is_new_.push_back(is_new ? 1 : 0);
  }
  /// Every not yet included triangle at a vertex of the changed triangles.
  void add_surroundings(const HalfedgeMesh& m) {
    mesh_ring_.clear();
    for (Index v : centre_) m.for_each_outgoing(v, [&](Index x) { mesh_ring_.push_back(m.to_vertex(x)); });
    for (Index v : centre_) mesh_ring_.push_back(v);
    std::sort(mesh_ring_.begin(), mesh_ring_.end());
    mesh_ring_.erase(std::unique(mesh_ring_.begin(), mesh_ring_.end()), mesh_ring_.end());
    for (Index w : mesh_ring_)
      m.for_each_outgoing(w, [&](Index x) {
        const Index f = m.face(x);
        if (f == kNone || face_stamp_[f] == stamp_) return;
        face_stamp_[f] = stamp_;
        add(m, m.face_vertices(f), false);
      });
  }

  std::vector<Vec3> points_;
  std::vector<Triangle> triangles_;
  std::vector<char> is_new_;
  std::vector<Index> centre_, mesh_ring_, local_;
  std::vector<std::uint32_t> vertex_stamp_, face_stamp_;
  std::uint32_t stamp_ = 0;
};

class Remesher {
 public:
  Remesher(HalfedgeMesh& mesh, const RemeshOptions& options, RemeshStats& stats)
      : m_(mesh), opt_(options), st_(stats) {
    locked_.assign(m_.num_vertices(), 0);
    for (Index e = 0; e < m_.num_edges(); ++e)
      if (m_.is_hard(e)) locked_[m_.from_vertex(2 * e)] = locked_[m_.to_vertex(2 * e)] = 1;
    size_.assign(m_.num_vertices(), 0.0);
  }

  void run() {
    for (int it = 0; it < opt_.iterations; ++it) {
      update_sizes();
      split_long_edges();
      collapse_short_edges();
      equalize_valences();
      if (opt_.relax) relax_all();
      project_all();
      collect_garbage();
      ++st_.iterations;
    }
    update_sizes();
    cleanup();
    project_all();
    repair();
    collect_garbage();
  }

 private:
  double evaluate_size(const Vec3& p) const {
    const double l = opt_.target_edge_length(p);
    if (!(l > 0) || !std::isfinite(l))
      throw std::invalid_argument("remesh: target_edge_length returned " + std::to_string(l) + " (must be positive and finite)");
    return l;
  }

  void update_sizes() {
    size_.resize(m_.num_vertices());
    for (Index v = 0; v < m_.num_vertices(); ++v)
      if (!m_.is_removed_vertex(v) && !m_.is_isolated(v)) size_[v] = evaluate_size(m_.point(v));
  }

  double edge_size(Index a, Index b) const { return 0.5 * (size_[a] + size_[b]); }

  // --- Splits (Botsch & Kobbelt: every edge longer than 4/3 L, at its midpoint).
  /// Length of edge e relative to its split threshold, squared: > 1 means too long.
  double split_ratio(Index e) const {
    const Index a = m_.from_vertex(2 * e), b = m_.to_vertex(2 * e);
    const double hi = 4.0 / 3.0 * edge_size(a, b);
    return (m_.point(a) - m_.point(b)).squaredNorm() / (hi * hi);
  }

  /// Longest (relative) edge first, i.e. longest-edge bisection: where L is several times
  /// shorter than the input edges, splitting in index order would fan needles from the opposite
  /// corners of each long edge, while bisecting the longest edge first keeps the angles bounded
  /// (Rivara 1984).
  void split_long_edges() {
    heap_.clear();
    for (Index e = 0; e < m_.num_edges(); ++e)
      if (!m_.is_removed_edge(e)) {
        const double r = split_ratio(e);
        if (r > 1) heap_.emplace_back(r, e);
      }
    std::make_heap(heap_.begin(), heap_.end());
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end());
      const auto [ratio, e] = heap_.back();
      heap_.pop_back();
      if (split_ratio(e) != ratio) continue;  // stale: e was split since
      const Index a = m_.from_vertex(2 * e), b = m_.to_vertex(2 * e);
      const Vec3 mid = 0.5 * (m_.point(a) + m_.point(b));
      const Index first_new_edge = m_.num_edges();
      m_.split_edge(e, mid);
      size_.push_back(evaluate_size(mid));
      locked_.push_back(m_.is_hard(e) ? 1 : 0);
      ++st_.splits;
      // The halves of e and the new edges towards the opposite corners.
      auto push = [&](Index x) {
        const double r = split_ratio(x);
        if (r > 1) {
          heap_.emplace_back(r, x);
          std::push_heap(heap_.begin(), heap_.end());
        }
      };
      push(e);
      for (Index x = first_new_edge; x < m_.num_edges(); ++x) push(x);
    }
  }

  /// Geometric admissibility of collapsing h (from_vertex removed) with the kept vertex placed at
  /// q: no new edge longer than max_factor * L, no triangle turning by more than 60 degrees or
  /// degenerating. Returns the smallest angle of the changed triangles through *min_new_angle.
  bool collapse_geometry_ok(Index h, const Vec3& q, double q_size, double max_factor, double* min_new_angle,
                            RepairScore* score = nullptr) {
    const Index v0 = m_.from_vertex(h), v1 = m_.to_vertex(h);
    const bool v1_moves = q != m_.point(v1);
    // Reference normal for triangles too degenerate to have one of their own.
    Vec3 region = Vec3::Zero();
    auto add_region = [&](Index v) {
      m_.for_each_outgoing(v, [&](Index x) {
        if (m_.face(x) == kNone) return;
        region += area_normal(m_.point(v), m_.point(m_.to_vertex(x)), m_.point(m_.to_vertex(m_.next(x))));
      });
    };
    add_region(v0);
    add_region(v1);

    double worst = kPi;
    bool suspicious = false;
    if (!v1_moves)  // v1's triangles stay, but the new ones will be their neighbours
      m_.for_each_outgoing(v1, [&](Index x) {
        if (m_.face(x) == kNone) return;
        const Vec3 n = area_normal(m_.point(v1), m_.point(m_.to_vertex(x)), m_.point(m_.to_vertex(m_.next(x))));
        suspicious |= cos_between(n, region) < kSuspiciousCos;
      });
    auto check_ring = [&](Index v, Index other) {
      const Index start = m_.vertex_halfedge(v);
      Index x = start;
      do {
        const Index w = m_.to_vertex(x);
        if (w != other) {
          const double hi = max_factor * 0.5 * (q_size + size_[w]);
          if ((q - m_.point(w)).squaredNorm() > hi * hi) return false;
        }
        if (m_.face(x) != kNone) {
          const Index c = m_.to_vertex(m_.next(x));
          const Vec3& pb = m_.point(w);
          const Vec3& pc = m_.point(c);
          const Vec3 n_old = area_normal(m_.point(v), pb, pc);
          suspicious |= cos_between(n_old, region) < kSuspiciousCos;
          if (w != other && c != other) {
            const Vec3 n_new = area_normal(q, pb, pc);
            const bool old_degenerate = degenerate(m_.point(v), pb, pc, n_old);
            if (degenerate(q, pb, pc, n_new)) {
              // Only a repair may leave a degenerate triangle degenerate (its angle counts in
              // the repair's score, so the operation still has to improve on it).
              if (!(repairing_ && old_degenerate)) return false;
            } else if (!turn_ok(n_new, old_degenerate ? region : n_old, turn_cos_)) return false;
            suspicious |= cos_between(n_new, region) < kSuspiciousCos;
            if (min_new_angle) worst = std::min(worst, min_angle(q, pb, pc));
            if (score) score->add(q, pb, pc);
          }
        }
        x = m_.next(HalfedgeMesh::opposite(x));
      } while (x != start);
      return true;
    };
    if (!check_ring(v0, v1)) return false;
    if (v1_moves && !check_ring(v1, v0)) return false;
    if (min_new_angle) *min_new_angle = worst;
    if (suspicious || repairing_) {
      local_.begin(m_);
      local_.merge(m_, v0, v1, q);
      if (!local_.intersection_free()) return false;
    }
    return true;
  }

  /// Candidate collapses of edge e: which vertex goes and where the survivor ends up. A locked
  /// vertex never goes and never moves; two free ones meet at the midpoint, or else at either end.
  struct Candidate {
    Index h;
    Vec3 q;
    double q_size;
  };
  int collapse_candidates(Index e, Candidate out[3]) const {
    const Index h = 2 * e, a = m_.from_vertex(h), b = m_.to_vertex(h);
    const bool la = locked_[a] != 0, lb = locked_[b] != 0;
    int n = 0;
    if (!la && !lb) out[n++] = {h, 0.5 * (m_.point(a) + m_.point(b)), edge_size(a, b)};
    if (!la) out[n++] = {h, m_.point(b), size_[b]};
    if (!lb) out[n++] = {h ^ 1u, m_.point(a), size_[a]};
    return n;
  }

  /// Collapses of hard edge e along its polyline (see RemeshOptions::hard_edge_tolerance): the
  /// removed end has exactly two hard edges, e and one to a third vertex c, lies within the
  /// tolerance of the chord from the kept end to c, and no other edge of e's triangles is hard
  /// (the collapse would merge it away).
  int hard_collapse_candidates(Index e, Candidate out[2]) const {
    if (!(opt_.hard_edge_tolerance > 0)) return 0;
    int n = 0;
    for (Index h : {2 * e, 2 * e + 1}) {
      const Index a = m_.from_vertex(h), b = m_.to_vertex(h);
      Index other = kNone;
      int hard = 0;
      m_.for_each_outgoing(a, [&](Index x) {
        if (!m_.is_hard(HalfedgeMesh::edge(x))) return;
        ++hard;
        if (m_.to_vertex(x) != b) other = m_.to_vertex(x);
      });
      if (hard != 2 || other == kNone) continue;
      bool side_hard = false;
      for (Index x : {h, h ^ 1u})
        if (m_.face(x) != kNone)
          side_hard = side_hard || m_.is_hard(HalfedgeMesh::edge(m_.next(x))) || m_.is_hard(HalfedgeMesh::edge(m_.prev(x)));
      if (side_hard) continue;
      const Vec3 &pa = m_.point(a), &pb = m_.point(b), &pc = m_.point(other);
      const Vec3 chord = pc - pb;
      const double len2 = chord.squaredNorm();
      const double t = len2 > 0 ? std::clamp((pa - pb).dot(chord) / len2, 0.0, 1.0) : 0.0;
      if ((pa - (pb + t * chord)).norm() > opt_.hard_edge_tolerance) continue;
      out[n++] = {h, pb, size_[b]};
    }
    return n;
  }

  void apply_collapse(const Candidate& c) {
    const Index v1 = m_.to_vertex(c.h);
    m_.point(v1) = c.q;
    size_[v1] = c.q_size;
    m_.collapse_edge(c.h);
    ++st_.collapses;
  }

  // --- Collapses (every edge shorter than 4/5 L, never creating one longer than 4/3 L).
  void collapse_short_edges() {
    const Index ne = m_.num_edges();
    Candidate cand[3];
    for (Index e = 0; e < ne; ++e) {
      if (m_.is_removed_edge(e) || (m_.is_hard(e) && !(opt_.hard_edge_tolerance > 0))) continue;
      const Index a = m_.from_vertex(2 * e), b = m_.to_vertex(2 * e);
      const double lo = 0.8 * edge_size(a, b);
      if ((m_.point(a) - m_.point(b)).squaredNorm() >= lo * lo) continue;
      const int n = m_.is_hard(e) ? hard_collapse_candidates(e, cand) : collapse_candidates(e, cand);
      for (int i = 0; i < n; ++i) {
        if (!m_.is_collapse_ok(cand[i].h)) continue;
        if (!collapse_geometry_ok(cand[i].h, cand[i].q, cand[i].q_size, 4.0 / 3.0, nullptr)) continue;
        apply_collapse(cand[i]);
        break;
      }
    }
  }

  /// Admissibility of flipping e (triangles a-b-c, b-a-d into a-d-c, d-b-c) for the geometry:
  /// neither new triangle degenerate or turned beyond acos(cos_limit) from the old ones.
  bool flip_geometry_ok(Index e, double cos_limit) {
    const Index h = 2 * e, o = h + 1;
    const Vec3& pa = m_.point(m_.to_vertex(o));
    const Vec3& pb = m_.point(m_.to_vertex(h));
    const Vec3& pc = m_.point(m_.to_vertex(m_.next(h)));
    const Vec3& pd = m_.point(m_.to_vertex(m_.next(o)));
    const Vec3 n1 = area_normal(pa, pb, pc), n2 = area_normal(pb, pa, pd);
    const Vec3 m1 = area_normal(pa, pd, pc), m2 = area_normal(pd, pb, pc);
    if (degenerate(pa, pd, pc, m1) || degenerate(pd, pb, pc, m2)) return false;
    const Vec3 region = n1 + n2;
    const bool d1 = degenerate(pa, pb, pc, n1), d2 = degenerate(pb, pa, pd, n2);
    for (const Vec3* m : {&m1, &m2}) {
      if (!turn_ok(*m, region, cos_limit)) return false;
      if (!d1 && !turn_ok(*m, n1, cos_limit)) return false;
      if (!d2 && !turn_ok(*m, n2, cos_limit)) return false;
    }
    if (repairing_) {
      local_.begin(m_);
      local_.flip(m_, e);
      if (!local_.intersection_free()) return false;
      return true;
    }
    bool suspicious = cos_between(n1, n2) < kSuspiciousCos || cos_between(m1, m2) < kSuspiciousCos;
    // The triangles across the four sides of the quad become neighbours of the new ones.
    for (Index side : {m_.next(h), m_.prev(h), m_.next(o), m_.prev(o)}) {
      const Index x = HalfedgeMesh::opposite(side);
      if (suspicious || m_.face(x) == kNone) continue;
      const Vec3 n = area_normal(m_.point(m_.from_vertex(x)), m_.point(m_.to_vertex(x)), m_.point(m_.to_vertex(m_.next(x))));
      suspicious = cos_between(n, region) < kSuspiciousCos;
    }
    if (suspicious) {
      local_.begin(m_);
      local_.flip(m_, e);
      if (!local_.intersection_free()) return false;
    }
    return true;
  }

  // --- Flips towards valence 6 inside, 4 on the boundary.
  void equalize_valences() {
    // Valences change only at the four corners of a flip: keep them in an array.
    valence_.assign(m_.num_vertices(), 0);
    for (Index v = 0; v < m_.num_vertices(); ++v)
      if (!m_.is_removed_vertex(v) && !m_.is_isolated(v))
        valence_[v] = static_cast<int>(m_.valence(v)) - (m_.is_boundary_vertex(v) ? 4 : 6);  // deviation
    for (Index e = 0; e < m_.num_edges(); ++e) {
      if (m_.is_removed_edge(e) || m_.is_hard(e) || m_.is_boundary_edge(e)) continue;
      const Index h = 2 * e, o = h + 1;
      const Index a = m_.to_vertex(o), b = m_.to_vertex(h);
      const Index c = m_.to_vertex(m_.next(h)), d = m_.to_vertex(m_.next(o));
      const int da = valence_[a], db = valence_[b], dc = valence_[c], dd = valence_[d];
      const int before = std::abs(da) + std::abs(db) + std::abs(dc) + std::abs(dd);
      const int after = std::abs(da - 1) + std::abs(db - 1) + std::abs(dc + 1) + std::abs(dd + 1);
      if (after >= before) continue;
      if (!m_.is_flip_ok(e)) continue;
      if (!flip_geometry_ok(e, kMaxTurnCos)) continue;
      m_.flip_edge(e);
      --valence_[a];
      --valence_[b];
      ++valence_[c];
      ++valence_[d];
      ++st_.flips;
    }
  }

  /// Whether moving v to q keeps every triangle at v valid (no fold, no degeneracy).
  bool move_ok(Index v, const Vec3& q) {
    const Vec3& p = m_.point(v);
    // One pass over the star, keeping both normals of every triangle for the tests below.
    star_.clear();
    Vec3 region = Vec3::Zero();
    bool degenerate_new = false;
    m_.for_each_outgoing(v, [&](Index x) {
      if (m_.face(x) == kNone) return;
      const Vec3& pb = m_.point(m_.to_vertex(x));
      const Vec3& pc = m_.point(m_.to_vertex(m_.next(x)));
      StarTriangle t{area_normal(p, pb, pc), area_normal(q, pb, pc), false, false};
      t.old_degenerate = degenerate(p, pb, pc, t.n_old);
      t.new_degenerate = degenerate(q, pb, pc, t.n_new);
      degenerate_new |= t.new_degenerate && !(repairing_ && t.old_degenerate);
      region += t.n_old;
      star_.push_back(t);
    });
    if (degenerate_new) return false;
    bool suspicious = false;
    for (const StarTriangle& t : star_) {
      if (!t.new_degenerate && !turn_ok(t.n_new, t.old_degenerate ? region : t.n_old, turn_cos_)) return false;
      suspicious |= cos_between(t.n_old, region) < kSuspiciousCos || cos_between(t.n_new, region) < kSuspiciousCos;
    }
    if (suspicious || repairing_) {
      local_.begin(m_);
      local_.merge(m_, v, kNone, q);
      return local_.intersection_free();
    }
    return true;
  }

  /// Tangential relaxation of one free vertex: towards the centroid of its triangles' centroids,
  /// weighted by area measured in the sizing metric (area / L^2), within the tangent plane.
  /// With a constant L this is the area-weighted centroid of Botsch & Kobbelt; with a varying L
  /// the metric weight pulls vertices towards the finely sampled side, so relaxation keeps the
  /// gradation instead of evening it out.
  bool relax_vertex(Index v) {
    const Vec3 p = m_.point(v);
    Vec3 centroid = Vec3::Zero(), normal = Vec3::Zero();
    double weight = 0;
    m_.for_each_outgoing(v, [&](Index x) {
      const Index b = m_.to_vertex(x), c = m_.to_vertex(m_.next(x));
      const Vec3& pb = m_.point(b);
      const Vec3& pc = m_.point(c);
      const Vec3 n = area_normal(p, pb, pc);
      const double l = (size_[v] + size_[b] + size_[c]) / 3.0;
      const double w = n.norm() / (l * l);
      centroid += w * (p + pb + pc);
      weight += w;
      normal += n;
    });
    const double nn = normal.norm();
    if (!(weight > 0) || !(nn > 0)) return false;
    normal /= nn;
    Vec3 d = centroid / (3.0 * weight) - p;
    d -= normal * normal.dot(d);
    for (double s = 1.0; s > 0.2; s *= 0.5) {
      const Vec3 q = p + s * d;
      if (move_ok(v, q)) {
        m_.point(v) = q;
        return true;
      }
    }
    return false;
  }

  void relax_all() {
    for (Index v = 0; v < m_.num_vertices(); ++v)
      if (!m_.is_removed_vertex(v) && !m_.is_isolated(v) && !locked_[v]) relax_vertex(v);
  }

  /// Projection onto the reference surface. A projection that would fold a triangle (possible
  /// only where the mesh is much coarser than the surface's features) is skipped for this round.
  void project_all() {
    if (!opt_.project) return;
    for (Index v = 0; v < m_.num_vertices(); ++v) {
      if (m_.is_removed_vertex(v) || m_.is_isolated(v) || locked_[v]) continue;
      const Vec3 p = opt_.project(m_.point(v));
      if (p != m_.point(v) && move_ok(v, p)) m_.point(v) = p;
    }
  }

  void collect_garbage() {
    const std::vector<Index> map = m_.garbage_collection();
    std::vector<double> size(m_.num_vertices());
    std::vector<std::uint8_t> locked(m_.num_vertices());
    for (std::size_t v = 0; v < map.size(); ++v)
      if (map[v] != kNone) {
        size[map[v]] = size_[v];
        locked[map[v]] = locked_[v];
      }
    size_ = std::move(size);
    locked_ = std::move(locked);
  }

  double face_min_angle(Index f) const {
    const Triangle t = m_.face_vertices(f);
    return min_angle(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]));
  }

  // --- Quality pass.

  /// The smaller minimum angle of the two triangles at interior edge e, before and after flipping it.
  std::pair<double, double> flip_min_angles(Index e) const {
    const Index h = 2 * e, o = h + 1;
    const Vec3& pa = m_.point(m_.to_vertex(o));
    const Vec3& pb = m_.point(m_.to_vertex(h));
    const Vec3& pc = m_.point(m_.to_vertex(m_.next(h)));
    const Vec3& pd = m_.point(m_.to_vertex(m_.next(o)));
    return {std::min(min_angle(pa, pb, pc), min_angle(pb, pa, pd)), std::min(min_angle(pa, pd, pc), min_angle(pd, pb, pc))};
  }

  /// Flips that raise the smaller of the two triangles' minimum angles (the local Delaunay
  /// criterion expressed directly in what we optimise), with the surface bent by at most 20
  /// degrees.
  std::size_t quality_flips() {
    std::size_t flips = 0;
    for (Index e = 0; e < m_.num_edges(); ++e) {
      if (m_.is_removed_edge(e) || m_.is_hard(e) || m_.is_boundary_edge(e)) continue;
      const auto [before, after] = flip_min_angles(e);
      if (after <= before + 1e-3) continue;  // strict gain, so flipping terminates
      if (!m_.is_flip_ok(e)) continue;
      if (!flip_geometry_ok(e, kQualityFlipTurnCos)) continue;
      m_.flip_edge(e);
      ++flips;
    }
    st_.flips += flips;
    return flips;
  }

  /// Collapses of the shortest edge of every triangle below the angle threshold, choosing the
  /// placement that leaves the best smallest angle, when that beats the triangle's own.
  std::size_t needle_collapses(double threshold) {
    std::size_t collapses = 0;
    Candidate cand[3];
    for (Index f = 0; f < m_.num_faces(); ++f) {
      if (m_.is_removed_face(f)) continue;
      const double own = face_min_angle(f);
      if (own >= threshold) continue;
      // Shortest edge of f.
      Index h = m_.face_halfedge(f), best_h = kNone;
      double best_len = std::numeric_limits<double>::infinity();
      for (int i = 0; i < 3; ++i, h = m_.next(h)) {
        const double l = (m_.point(m_.to_vertex(h)) - m_.point(m_.from_vertex(h))).squaredNorm();
        if (l < best_len) {
          best_len = l;
          best_h = h;
        }
      }
      const Index e = HalfedgeMesh::edge(best_h);
      const int n = m_.is_hard(e) ? hard_collapse_candidates(e, cand) : collapse_candidates(e, cand);
      int chosen = -1;
      double chosen_angle = own;
      for (int i = 0; i < n; ++i) {
        if (!m_.is_collapse_ok(cand[i].h)) continue;
        double angle = 0;
        if (!collapse_geometry_ok(cand[i].h, cand[i].q, cand[i].q_size, 1.6, &angle)) continue;
        if (angle > chosen_angle) {
          chosen = i;
          chosen_angle = angle;
        }
      }
      if (chosen < 0) continue;
      apply_collapse(cand[chosen]);
      ++collapses;
    }
    return collapses;
  }

  /// Relaxes (and projects) the free corners of the triangles still below the threshold.
  std::size_t relax_bad(double threshold) {
    std::size_t moved = 0;
    std::vector<Index>& todo = scratch_;
    todo.clear();
    for (Index f = 0; f < m_.num_faces(); ++f) {
      if (m_.is_removed_face(f) || face_min_angle(f) >= threshold) continue;
      for (Index v : m_.face_vertices(f))
        if (!locked_[v]) todo.push_back(v);
    }
    std::sort(todo.begin(), todo.end());
    todo.erase(std::unique(todo.begin(), todo.end()), todo.end());
    for (Index v : todo) {
      if (!relax_vertex(v)) continue;
      if (opt_.project) {
        const Vec3 p = opt_.project(m_.point(v));
        if (move_ok(v, p)) m_.point(v) = p;
      }
      ++moved;
    }
    return moved;
  }

  void cleanup() {
    const double threshold = opt_.min_angle_cleanup_degrees * kPi / 180.0;
    if (!(threshold > 0)) return;
    for (int round = 0; round < 8; ++round) {
      std::size_t changes = 0;
      for (int pass = 0; pass < 3; ++pass) {
        const std::size_t f = quality_flips();
        changes += f;
        if (f == 0) break;
      }
      changes += needle_collapses(threshold);
      if (opt_.relax) changes += relax_bad(threshold);
      if (changes == 0) break;
    }
  }

  // --- Repair: the last pass, on the projected mesh.

  /// Score of the triangles at v and, when given, at w (the shared ones once).
  RepairScore star_score(Index v, Index w = kNone) const {
    RepairScore score;
    for (Index u : {v, w}) {
      if (u == kNone) continue;
      m_.for_each_outgoing(u, [&](Index x) {
        const Index f = m_.face(x);
        if (f == kNone) return;
        const Triangle t = m_.face_vertices(f);
        if (u == w && std::count(t.begin(), t.end(), v)) return;
        score.add(m_.point(t[0]), m_.point(t[1]), m_.point(t[2]));
      });
    }
    return score;
  }

  /// Score of the triangles at v were v at q.
  RepairScore moved_star_score(Index v, const Vec3& q) const {
    RepairScore score;
    m_.for_each_outgoing(v, [&](Index x) {
      if (m_.face(x) != kNone) score.add(q, m_.point(m_.to_vertex(x)), m_.point(m_.to_vertex(m_.next(x))));
    });
    return score;
  }

  /// The first operation on face f, in this order, that improves the triangles it changes (see
  /// RepairScore; flips: their smallest angle): a flip of one of f's edges (longest first), a collapse of one of
  /// them (shortest first; to either end or to the projected midpoint, whichever is best), a
  /// move of one of f's corners towards the projected average of its neighbours.
  bool repair_face(Index f, double threshold) {
    Index hs[3];
    double len[3];
    Index h = m_.face_halfedge(f);
    for (int i = 0; i < 3; ++i, h = m_.next(h)) {
      hs[i] = h;
      len[i] = (m_.point(m_.to_vertex(h)) - m_.point(m_.from_vertex(h))).squaredNorm();
    }
    // Sort by length, descending.
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j)
        if (len[j] > len[i]) {
          std::swap(len[i], len[j]);
          std::swap(hs[i], hs[j]);
        }
    for (Index hh : hs) {
      const Index e = HalfedgeMesh::edge(hh);
      if (m_.is_hard(e) || m_.is_boundary_edge(e) || !m_.is_flip_ok(e)) continue;
      const auto [before, after] = flip_min_angles(e);
      if (!(after > before + kRepairGain)) continue;
      if (!flip_geometry_ok(e, turn_cos_)) continue;
      m_.flip_edge(e);
      ++st_.flips;
      return true;
    }
    Candidate cand[3];
    for (int i = 2; i >= 0; --i) {
      const Index e = HalfedgeMesh::edge(hs[i]);
      const int n = m_.is_hard(e) ? hard_collapse_candidates(e, cand) : collapse_candidates(e, cand);
      int chosen = -1;
      RepairScore chosen_score;
      for (int k = 0; k < n; ++k) {
        Candidate& c = cand[k];
        if (!m_.is_collapse_ok(c.h)) continue;
        const Index v0 = m_.from_vertex(c.h), v1 = m_.to_vertex(c.h);
        const bool v1_moves = c.q != m_.point(v1);
        if (v1_moves && opt_.project) c.q = opt_.project(c.q);
        // Before: every triangle at v0 (all change or vanish), and at v1 when it moves.
        const RepairScore old = v1_moves ? star_score(v0, v1) : star_score(v0);
        RepairScore score;
        if (!collapse_geometry_ok(c.h, c.q, c.q_size, kRepairMaxFactor, nullptr, &score)) continue;
        if (score.beats(old, threshold, kRepairGain) && (chosen < 0 || score.preferable_to(chosen_score))) {
          chosen = k;
          chosen_score = score;
        }
      }
      if (chosen >= 0) {
        apply_collapse(cand[chosen]);
        return true;
      }
    }
    for (Index v : m_.face_vertices(f)) {
      if (locked_[v]) continue;
      Vec3 mean = Vec3::Zero();
      int count = 0;
      m_.for_each_outgoing(v, [&](Index x) {
        mean += m_.point(m_.to_vertex(x));
        ++count;
      });
      if (count == 0) continue;
      const Vec3 p = m_.point(v);
      const RepairScore old = star_score(v);
      const Vec3 d = mean / count - p;
      for (double s = 1.0; s > 0.2; s *= 0.5) {
        Vec3 q = p + s * d;
        if (opt_.project) q = opt_.project(q);
        if (!moved_star_score(v, q).beats(old, threshold, kRepairMoveGain)) continue;
        if (!move_ok(v, q)) continue;
        m_.point(v) = q;
        return true;
      }
    }
    return false;
  }

  /// Repairs the triangles still below the cleanup threshold after the final projection: those
  /// the cleanup could not fix and those that projection made. Two cases seen on real
  /// isosurfaces: clusters of nearly coincident vertices (a vertex blown up into a tiny polygon
  /// fringed by needles), where every operation of the cleanup was refused because it left one
  /// of the other needles degenerate; and crumpled folds (neighbouring normals 150 degrees
  /// apart), where tangential relaxation has no meaningful tangent plane and the flips and
  /// collapses turn triangles too far. Each operation must improve the triangles it changes
  /// (RepairScore: fewer degenerate ones, or a strictly larger smallest angle) and is checked
  /// exactly for local self-intersections; a degenerate triangle may stay degenerate, none may be
  /// created. First with the usual normal-turn limit, then with a relaxed one (an already bad
  /// triangle is allowed a larger change of shape). Collapse and move positions are projected,
  /// so the result stays on the reference surface.
  void repair() {
    const double threshold = opt_.min_angle_cleanup_degrees * kPi / 180.0;
    if (!(threshold > 0)) return;
    repairing_ = true;
    for (double turn_cos : {kMaxTurnCos, kRepairTurnCos}) {
      turn_cos_ = turn_cos;
      for (int round = 0; round < 10; ++round) {
        std::size_t changes = 0;
        for (Index f = 0; f < m_.num_faces(); ++f)
          if (!m_.is_removed_face(f) && face_min_angle(f) < threshold) changes += repair_face(f, threshold);
        if (changes == 0) break;
      }
    }
    repairing_ = false;
    turn_cos_ = kMaxTurnCos;
  }

  HalfedgeMesh& m_;
  const RemeshOptions& opt_;
  RemeshStats& st_;
  std::vector<double> size_;
  std::vector<std::uint8_t> locked_;
  std::vector<Index> scratch_;
  struct StarTriangle {
    Vec3 n_old, n_new;
    bool old_degenerate, new_degenerate;
  };
  std::vector<StarTriangle> star_;  // scratch of move_ok, capacity kept across calls
  std::vector<int> valence_;        // scratch of equalize_valences
  std::vector<std::pair<double, Index>> heap_;  // scratch of split_long_edges
  LocalPatch local_;
  /// Set during repair(): see there.
  bool repairing_ = false;
  /// Largest normal turn (cosine) of a collapse or a vertex move.
  double turn_cos_ = kMaxTurnCos;
};

}  // namespace

TriangleSurface remesh(const TriangleSurface& input, const RemeshOptions& options, RemeshStats* stats) {
  const auto start = std::chrono::steady_clock::now();
  if (!options.target_edge_length) throw std::invalid_argument("remesh: target_edge_length is required");
  HalfedgeMesh mesh(input.points, input.triangles);
  for (const auto& [a, b] : input.hard_edges) {
    const Index h = a < mesh.num_vertices() && b < mesh.num_vertices() ? mesh.find_halfedge(a, b) : kNone;
    if (h == kNone)
      throw std::invalid_argument("remesh: hard edge (" + std::to_string(a) + ", " + std::to_string(b) + ") is not an edge of the mesh");
    mesh.set_hard(HalfedgeMesh::edge(h), true);
  }
  for (Index e = 0; e < mesh.num_edges(); ++e)
    if (mesh.is_boundary_edge(e)) mesh.set_hard(e, true);

  RemeshStats local;
  Remesher(mesh, options, local).run();

  TriangleSurface out;
  std::vector<Index> map;
  mesh.export_triangles(out.points, out.triangles, &map);
  for (const auto& [a, b] : mesh.hard_edges()) out.hard_edges.emplace_back(map[a], map[b]);
  local.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stats) *stats = local;
  return out;
}

// --- ReferenceSurface -------------------------------------------------------------------------

ReferenceSurface::ReferenceSurface(std::vector<Vec3> points, std::vector<Triangle> triangles)
    : tree_(std::make_unique<TriangleBVH>(std::move(points), std::move(triangles))) {}
ReferenceSurface::~ReferenceSurface() = default;
ReferenceSurface::ReferenceSurface(ReferenceSurface&&) noexcept = default;
ReferenceSurface& ReferenceSurface::operator=(ReferenceSurface&&) noexcept = default;

ReferenceSurface::Hit ReferenceSurface::closest(const Vec3& x) const {
  const TriangleBVH::Hit h = tree_->closest_point(x);
  return {h.point, h.triangle, h.barycentric};
}

double ReferenceSurface::interpolate(const std::vector<double>& values, const Vec3& x) const {
  if (values.size() != tree_->points().size())
    throw std::invalid_argument("ReferenceSurface::interpolate: " + std::to_string(values.size()) + " values for " +
                                std::to_string(tree_->points().size()) + " points");
  const Hit hit = closest(x);
  const Triangle& t = tree_->triangles()[hit.triangle];
  return hit.barycentric[0] * values[t[0]] + hit.barycentric[1] * values[t[1]] + hit.barycentric[2] * values[t[2]];
}

}  // namespace simready
