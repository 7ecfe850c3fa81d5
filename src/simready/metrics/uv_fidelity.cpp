#include "simready/metrics/uv_fidelity.hpp"

#include "simready/mesh/triangle_bvh.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace simready::metrics {
namespace {

struct FaceResult {
  std::vector<float> errors;
  float max_error = 0;
  bool over_no_uv_source = false;  ///< the face's centroid lies on the source's no-UV region
  int density = -1;                ///< -1 undefined, 0 inside, 1 outside, 2 finer than the texture shows
  double density_ratio = std::numeric_limits<double>::quiet_NaN();
  bool flipped = false;
  bool over_fold = false;  ///< differs from a host that is itself folded
  bool over_back = false;  ///< faces away from its host (the back of a sheet), its UVs mirrored as they must be
  bool flipped_sub_texel = false;  ///< flipped, but finer than the texture shows (not in flipped)
  Index judged_against = kNone;    ///< the source face the orientation was judged against
  std::size_t samples_without_source_uv = 0;
};

/// Texels between two UVs; modulo whole UV units when the texture repeats.
double texel_error(const Vec2& a, const Vec2& b, const Vec2& scale, bool repeats) {
  Vec2 d = a - b;
  if (repeats) d -= d.array().round().matrix();
  return d.cwiseProduct(scale).norm();
}

/// The error of a sample (see sample_error) whose host is \p h; infinite without source UVs.
/// \p matched takes the source face matched, \p facing_match the best matched of those facing \p n.
double best_match(const uv::SourceAtlas& atlas, const Vec3& p, const Vec3& n, const Vec2& uv_out, const uv::Host& h,
                  const UVFidelityOptions& o, std::vector<Index>& near, Index* matched, Index* facing_match = nullptr) {
  const Vec2 scale(o.texture_width, o.texture_height);
  near.clear();
  atlas.hosts_within(p, h.distance + o.match_tolerance, near);
  // Source faces facing the other way (the far side of a thin sheet) match only when no face
  // that faces the same way does: a sliver's normal says little.
  double best = std::numeric_limits<double>::infinity(), best_any = best, best_facing = best;
  Index best_face = kNone, best_any_face = kNone, best_facing_face = kNone;
  for (Index g : near) {
    if (!atlas.has_uv(g)) continue;
    const Triangle& gt = atlas.triangles()[g];
    uv::Host on;
    on.triangle = g;
    closest_point_on_triangle(p, atlas.points()[gt[0]], atlas.points()[gt[1]], atlas.points()[gt[2]], &on.barycentric);
    const double e = texel_error(uv_out, atlas.uv_at(on), scale, o.texture_repeats);
    if (e < best_any) best_any = e, best_any_face = g;
    const double facing = atlas.normal(g).dot(n);
    if (facing >= -0.5 && e < best) best = e, best_face = g;
    if (facing > 0 && e < best_facing) best_facing = e, best_facing_face = g;
  }
  if (!std::isfinite(best)) best = best_any, best_face = best_any_face;
  if (matched) *matched = best_face;
  if (facing_match) *facing_match = best_facing_face;
  if (!std::isfinite(best) && atlas.has_uv(h.triangle)) best = texel_error(uv_out, atlas.uv_at(h), scale, o.texture_repeats);
  return best;
}

double percentile(std::vector<float>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * (sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double f = pos - i;
  return i + 1 < sorted.size() ? sorted[i] * (1 - f) + sorted[i + 1] * f : sorted[i];
}

/// Counts and percentiles from the raw values (broken faces are counted where they are measured).
void summarize(UVErrorSummary& s) {
  std::sort(s.worst.begin(), s.worst.end(), [](const auto& a, const auto& b) { return a.texels > b.texels; });
  if (s.worst.size() > 10) s.worst.resize(10);
  std::sort(s.worst_density.begin(), s.worst_density.end(),
            [](const auto& a, const auto& b) { return std::abs(std::log(a.ratio)) > std::abs(std::log(b.ratio)); });
  if (s.worst_density.size() > 10) s.worst_density.resize(10);
  s.samples = s.sample_errors.size();
  s.faces = s.face_max_errors.size();
  std::vector<float> e = s.sample_errors;
  std::sort(e.begin(), e.end());
  double sum = 0;
  for (float x : e) sum += x;
  s.mean = e.empty() ? 0.0 : sum / e.size();
  s.p50 = percentile(e, 0.50);
  s.p95 = percentile(e, 0.95);
  s.p99 = percentile(e, 0.99);
  s.max = e.empty() ? 0.0 : e.back();
}

nlohmann::json summary_json(const UVErrorSummary& s) {
  return {{"faces", s.faces},
          {"samples", s.samples},
          {"texels", {{"mean", s.mean}, {"p50", s.p50}, {"p95", s.p95}, {"p99", s.p99}, {"max", s.max}}},
          {"broken_faces", s.broken_faces},
          {"broken_faces_percent", s.broken_percent()},
          {"density_ratio", {{"faces", s.density_faces},
                             {"outside", s.density_outside},
                             {"outside_below", s.density_below},
                             {"outside_above", s.density_outside - s.density_below},
                             {"sub_texel_faces", s.density_sub_texel},
                             {"inside_percent", s.density_inside_percent()},
                             {"worst_faces", [&] {
                                nlohmann::json w = nlohmann::json::array();
                                for (const auto& x : s.worst_density)
                                  w.push_back({{"face", x.face},
                                               {"centroid", {x.centroid.x(), x.centroid.y(), x.centroid.z()}},
                                               {"ratio", x.ratio},
                                               {"uv_texels2", x.uv_texels2}});
                                return w;
                              }()}}},
          {"flipped_faces", s.flipped_faces},
          {"flipped_sub_texel_faces", s.flipped_sub_texel_faces},
          {"faces_over_source_folds", s.faces_over_source_folds},
          {"faces_over_host_backs", s.faces_over_host_backs},
          {"worst_faces", [&] {
             nlohmann::json w = nlohmann::json::array();
             for (const auto& x : s.worst)
               w.push_back({{"face", x.face}, {"centroid", {x.centroid.x(), x.centroid.y(), x.centroid.z()}}, {"texels", x.texels}});
             return w;
           }()}};
}

/// A seed from the face's corners (their bits, in order) and \p seed: the same face gets the
/// same samples in any surface.
std::uint64_t face_seed(std::uint64_t seed, const Vec3& a, const Vec3& b, const Vec3& c) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull;
  for (const Vec3* p : {&a, &b, &c})
    for (int i = 0; i < 3; ++i) {
      std::uint64_t bits;
      const double x = (*p)[i] == 0 ? 0.0 : (*p)[i];  // -0 as 0
      std::memcpy(&bits, &x, sizeof bits);
      h ^= bits + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    }
  return h;
}

}  // namespace

double sample_error(const uv::SourceAtlas& atlas, const Vec3& p, const Vec3& n, const Vec2& uv, const UVFidelityOptions& o) {
  thread_local std::vector<Index> near;
  const double e = best_match(atlas, p, n, uv, atlas.locate(p, n), o, near, nullptr);
  return std::isfinite(e) ? e : std::numeric_limits<double>::quiet_NaN();
}

UVFidelity measure_uv_fidelity(const uv::SourceAtlas& atlas, const uv::UVSurface& s, const UVFidelityOptions& o) {
  const std::size_t nt = s.triangles.size();
  // Random samples per face in proportion to its area, the fraction rounded at random. Each
  // face's samples depend on the face alone (its corners seed them), not on its index or the
  // faces before it: a change elsewhere leaves its figures as they were, so the steps that keep
  // or give back a change compare the faces it changed, not a reshuffle of every later face's
  // samples (which made an unchanged face of blub read 0 or 7.8 texels as they fell).
  std::vector<double> area(nt);
  double total = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    const Triangle& f = s.triangles[t];
    area[t] = 0.5 * (s.points[f[1]] - s.points[f[0]]).cross(s.points[f[2]] - s.points[f[0]]).norm();
    total += area[t];
  }
  const double samples_per_area = total > 0 ? o.random_samples_per_face * nt / total : 0.0;
  std::vector<FaceResult> results(nt);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nt, 64), [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<Index> near;
    for (std::size_t t = range.begin(); t != range.end(); ++t) {
      if (!s.has_uv(t)) continue;
      FaceResult& r = results[t];
      const Triangle& f = s.triangles[t];
      const Vec3 &a = s.points[f[0]], &b = s.points[f[1]], &c = s.points[f[2]];
      const Vec3 n = (b - a).cross(c - a).normalized();
      const auto& u = s.uvs[t];
      std::vector<Vec3> bary = {{1 / 3.0, 1 / 3.0, 1 / 3.0}, {2 / 3.0, 1 / 6.0, 1 / 6.0}, {1 / 6.0, 2 / 3.0, 1 / 6.0},
                                {1 / 6.0, 1 / 6.0, 2 / 3.0}};
      std::mt19937_64 rng(face_seed(o.seed, a, b, c));
      std::uniform_real_distribution<double> uniform(0.0, 1.0);
      const double want = samples_per_area * area[t];
      int random_count = static_cast<int>(std::floor(want));
      random_count += uniform(rng) < want - random_count;
      for (int i = 0; i < random_count; ++i) {
        double x = uniform(rng), y = uniform(rng);
        if (x + y > 1) {
          x = 1 - x;
          y = 1 - y;
        }
        bary.emplace_back(1 - x - y, x, y);
      }
      double host_density_sum = 0;  // |UV area| / area of the host under each sample
      int host_density_count = 0;
      Index centroid_match = kNone;   // the source face whose UVs the centroid's sample matched
      Index centroid_facing = kNone;  // the best matched there of those facing the face's way
      int matches = 0, facing_matches = 0;  // samples that matched a source face, one facing the face's way
      for (const Vec3& w : bary) {
        const Vec3 p = w[0] * a + w[1] * b + w[2] * c;
        const Vec2 uv_out = w[0] * u[0] + w[1] * u[1] + w[2] * u[2];
        const uv::Host h = atlas.locate(p, n);
        if (atlas.has_uv(h.triangle)) {
          const Triangle& ht = atlas.triangles()[h.triangle];
          const double host_area2 =
              (atlas.points()[ht[1]] - atlas.points()[ht[0]]).cross(atlas.points()[ht[2]] - atlas.points()[ht[0]]).norm();
          if (host_area2 > 0) {
            host_density_sum += std::abs(atlas.uv_area2(h.triangle)) / host_area2;
            ++host_density_count;
          }
        }
        Index best_face = kNone;
        const bool centroid = &w == &bary[0];
        double best = best_match(atlas, p, n, uv_out, h, o, near, &best_face, centroid ? &centroid_facing : nullptr);
        if (centroid) centroid_match = best_face;
        if (best_face != kNone) ++matches, facing_matches += atlas.normal(best_face).dot(n) > 0;
        if (!std::isfinite(best)) {
          ++r.samples_without_source_uv;
          continue;
        }
        r.errors.push_back(static_cast<float>(best));
        r.max_error = std::max(r.max_error, static_cast<float>(best));
      }
      // Density against the hosts under the samples: a face covering several source triangles
      // whose UV densities differ (a compressed sliver of the source beside a normal one) should
      // carry their mean, which the one host under its centroid does not tell. Orientation
      // against the source face whose UVs the centroid matched (where two sheets of the source
      // overlap, the one the face took its UVs from), else the host of the centroid.
      const uv::Host hc = atlas.locate((a + b + c) / 3.0, n);
      if (!atlas.has_uv(hc.triangle)) {
        r.over_no_uv_source = true;
        continue;
      }
      Index oriented_by = centroid_match != kNone ? centroid_match : hc.triangle;
      // The middle layer of a pleat (a fold of the source whose UVs run on) turns away while its
      // UVs near the fold line equal its neighbours', and may match the centroid a hair better
      // than the layer the face lies over: where most of the face's samples matched source faces
      // facing its way, the best of those at the centroid is the one it is judged against.
      if (centroid_facing != kNone && 2 * facing_matches > matches && n.dot(atlas.normal(oriented_by)) < 0)
        oriented_by = centroid_facing;
      const double host_uv = atlas.uv_area2(oriented_by), out_uv = signed_area2(u[0], u[1], u[2]), out_area = 2 * area[t];
      const double host_density = host_density_count ? host_density_sum / host_density_count : 0.0;
      const double tiny = 1e-12;
      if (out_area > 0 && host_density > tiny && std::abs(host_uv) > 0 && std::abs(out_uv) > tiny * out_area) {
        const double ratio = (std::abs(out_uv) / out_area) / host_density;
        r.density_ratio = ratio;
        const double texels2 = 0.5 * o.texture_width * o.texture_height;  // per unit of uv_area2
        const bool sub_texel = std::abs(out_uv) * texels2 < o.density_min_texels2 &&
                               host_density * out_area * texels2 < o.density_min_texels2;
        r.density = sub_texel ? 2 : (ratio < 1 / o.density_limit || ratio > o.density_limit) ? 1 : 0;
        // A face turned more than 90 degrees from its host (the back of a sheet stage 1 thickened,
        // a surface turned back over a fold) maps onto it reversed, so its UVs are mirrored as
        // the source's texture is seen from behind: flipped when they are not.
        r.judged_against = oriented_by;
        r.over_back = n.dot(atlas.normal(oriented_by)) < 0;
        const bool differs = ((out_uv > 0) != (host_uv > 0)) != r.over_back;
        r.over_fold = differs && atlas.folded(oriented_by);
        // A UV triangle under a texel, where it should be one too, shows a texel or two whichever
        // way it turns (its corners' errors are judged by the samples): counted apart.
        r.flipped = differs && !r.over_fold && !sub_texel;
        r.flipped_sub_texel = differs && !r.over_fold && sub_texel;
      }
    }
  });
  UVFidelity out;
  out.texture_width = o.texture_width;
  out.texture_height = o.texture_height;
  out.match_tolerance = o.match_tolerance;
  out.random_samples_per_face = o.random_samples_per_face;
  out.texture_repeats = o.texture_repeats;
  out.faces.resize(nt);
  const auto centroid = [&](std::size_t t) {
    const Triangle& f = s.triangles[t];
    return Vec3((s.points[f[0]] + s.points[f[1]] + s.points[f[2]]) / 3.0);
  };
  for (std::size_t t = 0; t < nt; ++t) {
    const FaceResult& r = results[t];
    if (!r.errors.empty()) out.faces[t].max_error = r.max_error;
    out.faces[t].density_ratio = static_cast<float>(r.density_ratio);
    out.faces[t].flipped = r.flipped;
    out.faces[t].judged_against = r.judged_against;
    if (!s.has_uv(t)) {
      ++out.faces_without_uv;
      if (atlas.has_uv(atlas.locate(centroid(t)).triangle)) ++out.faces_missing_uv;
      continue;
    }
    out.samples_without_source_uv += r.samples_without_source_uv;
    if (r.errors.empty()) continue;  // entirely over the source's no-UV region
    UVErrorSummary& into = s.created[t] ? out.created : out.transferred;
    into.sample_errors.insert(into.sample_errors.end(), r.errors.begin(), r.errors.end());
    into.face_max_errors.push_back(r.max_error);
    if (r.max_error > o.broken_texels) {
      ++into.broken_faces;
      into.worst.push_back({static_cast<Index>(t), centroid(t), r.max_error});
    }
    if (r.density >= 0) {
      into.density_faces += r.density != 2;
      into.density_sub_texel += r.density == 2;
      into.density_outside += r.density == 1;
      if (r.density == 1) {
        into.density_below += r.density_ratio < 1;
        const double texels2 = 0.5 * std::abs(signed_area2(s.uvs[t][0], s.uvs[t][1], s.uvs[t][2])) * o.texture_width * o.texture_height;
        into.worst_density.push_back({static_cast<Index>(t), centroid(t), static_cast<float>(r.density_ratio), static_cast<float>(texels2)});
      }
      into.flipped_faces += r.flipped;
      into.flipped_sub_texel_faces += r.flipped_sub_texel;
      into.faces_over_source_folds += r.over_fold;
      into.faces_over_host_backs += r.over_back;
    }
  }
  summarize(out.transferred);
  summarize(out.created);
  return out;
}

UVFidelity merge(const std::vector<UVFidelity>& parts) {
  UVFidelity out;
  for (const UVFidelity& p : parts) {
    out.faces_without_uv += p.faces_without_uv;
    out.faces_missing_uv += p.faces_missing_uv;
    out.samples_without_source_uv += p.samples_without_source_uv;
    out.texture_width = std::max(out.texture_width, p.texture_width);
    out.texture_height = std::max(out.texture_height, p.texture_height);
    out.match_tolerance = std::max(out.match_tolerance, p.match_tolerance);
    out.random_samples_per_face = std::max(out.random_samples_per_face, p.random_samples_per_face);
    out.texture_repeats = p.texture_repeats;
    for (auto [from, into] : {std::pair{&p.transferred, &out.transferred}, std::pair{&p.created, &out.created}}) {
      into->sample_errors.insert(into->sample_errors.end(), from->sample_errors.begin(), from->sample_errors.end());
      into->face_max_errors.insert(into->face_max_errors.end(), from->face_max_errors.begin(), from->face_max_errors.end());
      into->density_faces += from->density_faces;
      into->density_outside += from->density_outside;
      into->density_below += from->density_below;
      into->worst_density.insert(into->worst_density.end(), from->worst_density.begin(), from->worst_density.end());
      into->density_sub_texel += from->density_sub_texel;
      into->flipped_faces += from->flipped_faces;
      into->flipped_sub_texel_faces += from->flipped_sub_texel_faces;
      into->faces_over_source_folds += from->faces_over_source_folds;
      into->faces_over_host_backs += from->faces_over_host_backs;
      into->broken_faces += from->broken_faces;
      into->worst.insert(into->worst.end(), from->worst.begin(), from->worst.end());
    }
  }
  summarize(out.transferred);
  summarize(out.created);
  return out;
}

nlohmann::json to_json(const UVFidelity& f) {
  return {{"texture_size", {f.texture_width, f.texture_height}},
          {"match_tolerance", f.match_tolerance},
          {"random_samples_per_face", f.random_samples_per_face},
          {"texture_repeats", f.texture_repeats},
          {"transferred", summary_json(f.transferred)},
          {"created_surface", summary_json(f.created)},
          {"faces_without_uv", f.faces_without_uv},
          {"faces_missing_uv", f.faces_missing_uv},
          {"samples_over_source_without_uv", f.samples_without_source_uv}};
}

}  // namespace simready::metrics
