#include "simready/report/visual_report.hpp"

#include "simready/error.hpp"
#include "simready/io/textures.hpp"
#include "simready/io/write_mesh.hpp"
#include "simready/io/xml_escape.hpp"
#include "simready/mesh/triangulate.hpp"
#include "simready/report/image.hpp"
#include "simready/report/render.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <unistd.h>

namespace simready::report {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const Rgb kBackground{255, 255, 255};
const Rgb kNoUv{190, 190, 190};
const Rgb kCreated{240, 150, 200};
const Rgb kSeam{220, 30, 30};

/// The triangles of one part (or all parts) of a triangle mesh, with their corner UVs.
struct PartView {
  const std::vector<Vec3>* points = nullptr;
  std::vector<Triangle> triangles;
  std::vector<std::array<Vec2, 3>> uv;      ///< NaN without UVs
  std::vector<Index> material, face;        ///< per triangle: material, face in the mesh
  std::vector<std::array<bool, 3>> seam;    ///< edge k (corners k, k+1) is a UV seam or open
};

PartView extract(const Mesh& mesh, Index part) {
  PartView v;
  v.points = &mesh.points;
  for (std::size_t f = 0; f < mesh.num_faces(); ++f) {
    if (mesh.face_size(f) != 3 || (part != kNone && mesh.face_part[f] != part)) continue;
    const Index c = mesh.face_begin(f);
    Triangle t{mesh.corner_point[c], mesh.corner_point[c + 1], mesh.corner_point[c + 2]};
    std::array<Vec2, 3> uv;
    for (int k = 0; k < 3; ++k) {
      uv[k] = mesh.face_has_uv(f) ? mesh.uvs[mesh.corner_uv[c + k]] : Vec2(kNaN, kNaN);
    }
    v.triangles.push_back(t);
    v.uv.push_back(uv);
    v.material.push_back(mesh.face_material[f]);
    v.face.push_back(static_cast<Index>(f));
  }
  // Seams: an edge whose two triangles disagree on the UV of an endpoint, or an open edge.
  std::map<std::pair<Index, Index>, std::vector<std::pair<std::size_t, int>>> edges;
  for (std::size_t t = 0; t < v.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index a = v.triangles[t][k], b = v.triangles[t][(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back({t, k});
    }
  v.seam.assign(v.triangles.size(), {false, false, false});
  const auto uv_at = [&](std::size_t t, Index point) -> Vec2 {
    for (int k = 0; k < 3; ++k)
      if (v.triangles[t][k] == point) return v.uv[t][k];
    return Vec2(kNaN, kNaN);
  };
  const auto same = [](const Vec2& a, const Vec2& b) { return (std::isnan(a.x()) && std::isnan(b.x())) || a == b; };
  for (const auto& [key, uses] : edges) {
    bool seam = uses.size() != 2;
    if (!seam)
      for (Index p : {key.first, key.second})
        seam = seam || !same(uv_at(uses[0].first, p), uv_at(uses[1].first, p));
    if (seam)
      for (const auto& [t, k] : uses) v.seam[t][k] = true;
  }
  return v;
}

/// The texture of every material: the model's own where its image decodes, else the checker.
class Textures {
 public:
  /// \p fallback: an image for every material without a readable texture of its own (a model
  /// shipped with its texture but no material library); empty: the checker.
  Textures(const Mesh& source, const std::string& fallback) : checker_(checker_texture()), has_fallback_(!fallback.empty()) {
    if (!fallback.empty()) {
      checker_ = read_image(fallback);
      notes_.push_back(fmt::format("--texture {} ({}x{}) for every material without a texture of its own", fallback,
                                   checker_.width, checker_.height));
    }
    std::map<std::string, std::shared_ptr<Image>> loaded;
    const std::map<std::string, std::string> paths = diffuse_textures(source);
    for (const std::string& name : source.material_names) {
      std::shared_ptr<Image> image;
      const auto it = paths.find(name);
      if (it != paths.end()) {
        auto& slot = loaded[it->second];
        if (!slot) {
          try {
            slot = std::make_shared<Image>(read_image(it->second));
            notes_.push_back(fmt::format("material '{}': texture {} ({}x{})", name, it->second, slot->width, slot->height));
          } catch (const InputError& e) {
            notes_.push_back(fmt::format("material '{}': {}; {} is shown instead", name, e.what(), fallback_name()));
          }
        }
        image = slot;
      }
      if (!image && it == paths.end()) notes_.push_back(fmt::format("material '{}': no texture, {} is shown", name, fallback_name()));
      by_material_.push_back(image);
    }
    if (source.material_names.empty()) notes_.push_back("no materials: " + fallback_name() + " is shown");
  }
  std::string fallback_name() const { return has_fallback_ ? "the --texture image" : "the checker texture"; }
  const Image& of(Index material) const {
    if (material != kNone && material < by_material_.size() && by_material_[material]) return *by_material_[material];
    return checker_;
  }
  /// The texture most triangles of \p view use, for the UV layout's background.
  const Image& dominant(const PartView& view) const {
    std::map<Index, std::size_t> count;
    for (Index m : view.material) ++count[m];
    Index best = kNone;
    std::size_t most = 0;
    for (const auto& [m, n] : count)
      if (n > most) best = m, most = n;
    return of(best);
  }
  const std::vector<std::string>& notes() const { return notes_; }

 private:
  Image checker_;  ///< or the --texture image
  bool has_fallback_ = false;
  std::vector<std::shared_ptr<Image>> by_material_;
  std::vector<std::string> notes_;
};

Rgb error_colour(double texels) { return viridis(std::log2(1 + std::max(0.0, texels)) / std::log2(17.0)); }
Rgb density_colour(double ratio) { return diverging(std::log2(ratio)); }

struct Renderer {
  int size, ss;
  /// Fitted to the points of \p v's triangles.
  Camera camera(const PartView& v, double azimuth) const {
    std::vector<char> used(v.points->size(), 0);
    std::vector<Vec3> points;
    for (const Triangle& t : v.triangles)
      for (Index p : t)
        if (!used[p]) used[p] = 1, points.push_back((*v.points)[p]);
    return look_at_points(points, azimuth, 18, size * ss, size * ss);
  }

  /// \p colour(triangle, barycentric) -> unlit colour; lit by the interpolated point normal.
  Image surface(const PartView& v, const Camera& cam, const std::function<Rgb(std::size_t, const Vec3&)>& colour,
                bool draw_seams) const {
    const std::vector<Vec3> normals = point_normals(*v.points, v.triangles);
    const Fragments frags = rasterize(*v.points, v.triangles, cam);
    const double seam_pixels = 0.5 * ss;
    Image image = shade(
        frags,
        [&](std::size_t i, Index t, const Vec3& w) {
          if (draw_seams)
            for (int k = 0; k < 3; ++k)
              if (v.seam[t][k] && frags.edge_distance(i, k) < seam_pixels) return kSeam;
          const Triangle& tri = v.triangles[t];
          const Vec3 n = w[0] * normals[tri[0]] + w[1] * normals[tri[1]] + w[2] * normals[tri[2]];
          return scaled(colour(t, w), lighting(n, cam));
        },
        kBackground);
    return downsample(image, ss);
  }

  Image textured(const PartView& v, const Camera& cam, const Textures& textures) const {
    return surface(v, cam, [&](std::size_t t, const Vec3& w) {
      const auto& u = v.uv[t];
      if (std::isnan(u[0].x())) return kNoUv;
      const Vec2 uv = w[0] * u[0] + w[1] * u[1] + w[2] * u[2];
      return sample_bilinear(textures.of(v.material[t]), uv.x(), uv.y());
    }, false);
  }
};

/// The UV square shown: [0, 1]^2, grown to a square around all UVs when some lie outside it.
struct UvFrame {
  Vec2 origin = Vec2::Zero();
  double span = 1;
  int pixels = 0;
  Vec3 to_screen(const Vec2& uv) const {
    return {(uv.x() - origin.x()) / span * pixels, (1 - (uv.y() - origin.y()) / span) * pixels, 0};
  }
  Vec2 to_uv(double x, double y) const { return {origin.x() + x / pixels * span, origin.y() + (1 - y / pixels) * span}; }
};

UvFrame uv_frame(const PartView& v, int pixels) {
  Vec2 lo(0, 0), hi(1, 1);
  for (const auto& u : v.uv)
    for (const Vec2& x : u)
      if (std::isfinite(x.x()) && std::isfinite(x.y())) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
  UvFrame f;
  f.pixels = pixels;
  f.span = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  f.origin = lo;
  return f;
}

/// The UV layout: the texture faded behind, each triangle filled with colour(triangle), the
/// seams drawn dark. Triangles without UVs are left out.
Image uv_layout(const PartView& v, const Image& texture, int size, int ss, const std::function<Rgb(std::size_t)>& colour) {
  const UvFrame frame = uv_frame(v, size * ss);
  std::vector<std::array<Vec3, 3>> screen(v.triangles.size());
  for (std::size_t t = 0; t < v.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) screen[t][k] = frame.to_screen(v.uv[t][k]);  // NaN corners are skipped
  const Fragments frags = rasterize(screen, frame.pixels, frame.pixels);
  Image image = shade(frags, [&](std::size_t, Index t, const Vec3&) { return colour(t); }, kBackground);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      if (frags.face[static_cast<std::size_t>(y) * image.width + x] == kNone) {
        const Vec2 uv = frame.to_uv(x + 0.5, y + 0.5);
        image.set(x, y, sample_bilinear(texture, uv.x(), uv.y()));
        image.blend(x, y, kBackground, 0.7);
      }
  for (std::size_t t = 0; t < v.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (v.seam[t][k]) draw_line(image, frags.screen[t][k].head<2>(), frags.screen[t][(k + 1) % 3].head<2>(), {40, 40, 40}, 0.9);
  // The unit square's outline.
  const Vec3 c00 = frame.to_screen({0, 0}), c11 = frame.to_screen({1, 1});
  const Vec2 a(c00.x(), c00.y()), b(c11.x(), c00.y()), c(c11.x(), c11.y()), d(c00.x(), c11.y());
  for (auto [p, q] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, d}, std::pair{d, a}}) draw_line(image, p, q, {0, 0, 0}, 0.5);
  return downsample(image, ss);
}

/// j at a path of keys, or nullopt when a key is missing or the value is not a number.
std::optional<double> number(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return std::nullopt;
    at = &(*at)[key];
  }
  if (at->is_number()) return at->get<double>();
  if (at->is_boolean()) return at->get<bool>() ? 1.0 : 0.0;
  return std::nullopt;
}

std::string cell(std::optional<double> x, const char* format = "{:.3g}", double scale = 1) {
  return x ? fmt::format(fmt::runtime(format), *x * scale) : std::string("&ndash;");
}

std::string gradient(const std::function<Rgb(double)>& map, double from, double to) {
  std::string css = "linear-gradient(to right";
  for (int i = 0; i <= 8; ++i) {
    const Rgb c = map(from + (to - from) * i / 8.0);
    css += fmt::format(", rgb({},{},{})", c.r, c.g, c.b);
  }
  return css + ")";
}

std::string legend(const std::string& css, const std::string& left, const std::string& middle, const std::string& right) {
  return fmt::format("<div class=\"legend\"><div class=\"bar\" style=\"background:{}\"></div><div class=\"ticks\"><span>{}</span>"
                     "<span>{}</span><span>{}</span></div></div>",
                     css, left, middle, right);
}

std::string swatch(Rgb c, const std::string& what) {
  return fmt::format("<span class=\"swatch\" style=\"background:rgb({},{},{})\"></span>{}", c.r, c.g, c.b, what);
}

/// The part of the report JSON whose name is \p name.
const nlohmann::json* part_report(const nlohmann::json& report, const std::string& name) {
  if (!report.contains("parts")) return nullptr;
  for (const nlohmann::json& p : report["parts"])
    if (p.contains("name") && p["name"] == name) return &p;
  return nullptr;
}

std::string status(const nlohmann::json* j) {
  const std::optional<double> ready = j ? number(*j, {"verification", "simulation_ready"}) : std::nullopt;
  if (!ready) return "<span class=\"bad\">unknown</span>";
  return *ready ? "<span class=\"ok\">simulation ready</span>" : "<span class=\"bad\">NOT ready</span>";
}

std::string figures_row(const std::string& name, const nlohmann::json& j, std::optional<double> ready) {
  const std::optional<double> triangles = number(j, {"verification", "triangles"});
  const nlohmann::json fid = j.contains("uv") && j["uv"].contains("fidelity") ? j["uv"]["fidelity"]
                             : j.contains("uv_fidelity")                     ? j["uv_fidelity"]
                                                                             : nlohmann::json::object();
  const nlohmann::json& d = j.contains("distance_to_source") ? j["distance_to_source"] : nlohmann::json::object();
  std::string mode = j.contains("uv") && j["uv"].contains("mode") ? j["uv"]["mode"].get<std::string>() : "";
  if (j.contains("uv") && j["uv"].contains("fallback")) mode += " (fell back to " + j["uv"]["fallback"].get<std::string>() + ")";
  return fmt::format(
      "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
      "<td>{}</td><td>{}</td><td>{}</td></tr>\n",
      io::xml_escape(name),
      ready ? (*ready ? "<span class=\"ok\">yes</span>" : "<span class=\"bad\">NO</span>") : "&ndash;",
      cell(triangles ? triangles : number(j, {"triangles"}), "{:.0f}"),
      cell(number(j, {"quality", "min_angle_degrees"}), "{:.1f}"),
      cell(number(j, {"quality", "fraction_angles_at_least_25_degrees"}), "{:.2f}", 100),
      cell(number(d, {"result_to_source", "max_fraction_of_bbox_diagonal"}), "{:.3f}", 100),
      cell(number(d, {"result_to_source", "rsd_max"}), "{:.3f}"), io::xml_escape(mode),
      cell(number(fid, {"transferred", "texels", "p99"}), "{:.2f}"), cell(number(fid, {"transferred", "texels", "max"}), "{:.1f}"),
      cell(number(fid, {"transferred", "broken_faces_percent"}), "{:.2f}"),
      cell(number(fid, {"transferred", "density_ratio", "inside_percent"}), "{:.2f}"),
      cell(number(fid, {"created_surface", "faces"}), "{:.0f}"));
}

const char* kStyle = R"(body{font-family:sans-serif;margin:24px;color:#222;max-width:1900px}
h1{font-size:1.5em}h2{margin-top:2em;border-bottom:1px solid #ccc}table{border-collapse:collapse;margin:8px 0}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right;font-size:.9em}td:first-child,th:first-child{text-align:left}
th{background:#f0f0f0}.ok{color:#11772d;font-weight:bold}.bad{color:#b00020;font-weight:bold}
.grid{display:flex;flex-wrap:wrap;gap:14px}figure{margin:0}figcaption{font-size:.85em;color:#444;max-width:560px}
img{border:1px solid #ddd;display:block}.legend{width:300px;margin-top:4px}.bar{height:12px;border:1px solid #999}
.ticks{display:flex;justify-content:space-between;font-size:.8em}.swatch{display:inline-block;width:12px;height:12px;
border:1px solid #999;margin:0 4px 0 8px;vertical-align:middle}ul{font-size:.9em}
)";

// Counts the images that loaded and the errors (scripts, and resources failing to load), so a
// headless browser can check the page; the page itself needs no script.
const char* kScript = R"(<script>
var simreadyErrors = 0;
window.addEventListener('error', function () { simreadyErrors++; document.body.dataset.errors = simreadyErrors; }, true);
window.addEventListener('load', function () {
  var images = Array.prototype.slice.call(document.images);
  document.body.dataset.images = images.length;
  document.body.dataset.imagesLoaded = images.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.body.dataset.errors = simreadyErrors;
});
</script>
)";

}  // namespace

void prepare_report_dir(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "images", ec);
  if (ec) throw InputError(dir, "cannot create the report folder: " + ec.message());
  const fs::path probe = fs::path(dir) / fmt::format(".simready-probe-{}", ::getpid());
  {
    std::ofstream out(probe);
    if (!out || !(out << "x") || !(out.flush())) {
      fs::remove(probe, ec);
      throw InputError(dir, "the report folder is not writable");
    }
  }
  fs::remove(probe, ec);
}

int write_visual_report(const std::string& dir, const Mesh& source, const pipeline::ConvertResult& result,
                        const VisualReportOptions& options) {
  prepare_report_dir(dir);
  const Mesh& out = result.output;
  const pipeline::OutputFigures& fig = result.figures;
  const Mesh tri_source = triangulate(source);
  const Textures textures(source, options.texture);
  const Renderer renderer{options.view_size, std::max(1, options.supersampling)};
  const nlohmann::json& report = result.report;
  const double diagonal = bounding_box(source).diagonal().norm();
  const double distance_scale = 0.0025 * diagonal;  // the colour map's top: 0.25% of the diagonal
  int images = 0;
  const auto save = [&](const Image& image, const std::string& name) {
    write_png(image, (fs::path(dir) / "images" / name).string());
    ++images;
    return "images/" + name;
  };
  const auto figure = [](const std::string& src, const std::string& caption, int width, const std::string& legend_html = "") {
    return fmt::format("<figure style=\"width:{2}px\"><a href=\"{0}\"><img src=\"{0}\" width=\"{2}\" height=\"{2}\" alt=\"{1}\"></a>"
                       "<figcaption>{1}{3}</figcaption></figure>\n",
                       src, caption, width, legend_html);
  };
  const double views[2] = {30, 210};
  const char* view_names[2] = {"front", "back"};

  std::ostringstream html;
  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const std::optional<double> total_ready = number(report, {"total", "simulation_ready"});
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>simready report: " << io::xml_escape(options.input)
       << "</title>\n<style>" << kStyle << "</style></head>\n<body>\n";
  html << "<h1>simready report: " << io::xml_escape(options.input) << "</h1>\n";
  html << fmt::format("<p>Output <code>{}</code>, made {} by simready {}. Result: {}.</p>\n", io::xml_escape(options.output), date,
                      SIMREADY_VERSION,
                      total_ready && *total_ready ? "<span class=\"ok\">every part simulation ready</span>"
                                                  : "<span class=\"bad\">NOT simulation ready</span>");
  html << "<table><tr><th>part</th><th>ready</th><th>triangles</th><th>min angle &deg;</th><th>angles &ge; 25&deg; %</th>"
          "<th>distance max % diag</th><th>RSD max</th><th>UV transfer</th><th>UV p99 texels</th><th>UV max texels</th>"
          "<th>broken faces %</th><th>density in [0.5, 2] %</th><th>created faces</th></tr>\n";
  if (report.contains("parts"))
    for (const nlohmann::json& p : report["parts"])
      html << figures_row(p.value("name", std::string("?")), p, number(p, {"verification", "simulation_ready"}));
  if (report.contains("total")) html << figures_row("total", report["total"], total_ready);
  html << "</table>\n<p>UV errors: how far, in texels, the output's UV is from the source's at the same surface point; a face "
          "is broken when any of its samples is more than 4 texels off. Created faces: surface stage 1 made where the source "
          "had none (hole caps, contact faces), figures reported apart.</p>\n";
  for (const char* key : {"failures", "warnings"})
    if (report.contains(key) && !report[key].empty()) {
      html << "<h3>" << key << "</h3><ul>\n";
      for (const nlohmann::json& w : report[key]) html << "<li>" << io::xml_escape(w.get<std::string>()) << "</li>\n";
      html << "</ul>\n";
    }
  html << "<h3>textures</h3><ul>\n";
  for (const std::string& n : textures.notes()) html << "<li>" << io::xml_escape(n) << "</li>\n";
  html << "</ul>\n";

  const std::string error_legend =
      legend(gradient([](double t) { return error_colour(t); }, 0, 16), "0", "4 (broken)", "&ge; 16 texels") + "<div>" +
      swatch(kNoUv, "no UVs") + swatch(kCreated, "created surface") + swatch(kSeam, "UV seam") + "</div>";
  const std::string density_legend =
      legend(gradient([](double t) { return density_colour(std::exp2(t)); }, -1, 1), "&le; 0.5", "1", "&ge; 2");
  const std::string distance_legend = legend(gradient([](double t) { return viridis(t); }, 0, 1), "0",
                                             fmt::format("{:.3g}", distance_scale / 2),
                                             fmt::format("&ge; {:.3g} (0.25% of the diagonal)", distance_scale));

  for (Index p = 0; p < out.part_names.size(); ++p) {
    const std::string& name = out.part_names[p];
    const PartView after = extract(out, p);
    if (after.triangles.empty()) continue;
    // The source part of the same name; the whole source when the part is a union of several.
    Index source_part = kNone;
    for (Index s = 0; s < tri_source.part_names.size(); ++s)
      if (tri_source.part_names[s] == name) source_part = s;
    const PartView before = extract(tri_source, source_part);
    const nlohmann::json* pj = part_report(report, name);
    html << fmt::format("<h2>part {}: {}</h2>\n", io::xml_escape(name), status(pj));
    const std::string tag = fmt::format("p{}", p);
    html << "<div class=\"grid\">\n";
    for (int k = 0; k < 2; ++k) {
      const Camera cam = renderer.camera(after, views[k]);
      html << figure(save(renderer.textured(before, cam, textures), fmt::format("{}_source_{}.png", tag, view_names[k])),
                     fmt::format("source, {} view, textured through its UVs", view_names[k]), options.view_size);
      html << figure(save(renderer.textured(after, cam, textures), fmt::format("{}_output_{}.png", tag, view_names[k])),
                     fmt::format("output ({}), {} view, textured through the transferred UVs",
                                 pj && pj->contains("uv") && (*pj)["uv"].contains("mode") ? (*pj)["uv"]["mode"].get<std::string>() : "no UVs",
                                 view_names[k]),
                     options.view_size);
    }
    html << "</div>\n<div class=\"grid\">\n";
    const auto face_error_colour = [&](std::size_t t, const Vec3&) {
      const Index f = after.face[t];
      if (fig.face_created.size() > f && fig.face_created[f]) return kCreated;
      const double e = f < fig.face_uv_error.size() ? fig.face_uv_error[f] : kNaN;
      return std::isnan(e) ? kNoUv : error_colour(e);
    };
    for (int k = 0; k < 2; ++k) {
      const Camera cam = renderer.camera(after, views[k]);
      html << figure(save(renderer.surface(after, cam, face_error_colour, true), fmt::format("{}_uverror_{}.png", tag, view_names[k])),
                     fmt::format("output faces by UV error, {} view; red lines: its UV seams", view_names[k]),
                     options.view_size, error_legend);
    }
    for (int k = 0; k < 2; ++k) {
      const Camera cam = renderer.camera(after, views[k]);
      html << figure(save(renderer.surface(after, cam, [&](std::size_t t, const Vec3& w) {
                            const Triangle& tri = after.triangles[t];
                            double d = 0;
                            for (int c = 0; c < 3; ++c) d += w[c] * (tri[c] < fig.point_distance.size() ? fig.point_distance[tri[c]] : 0.0f);
                            return viridis(distance_scale > 0 ? d / distance_scale : 0);
                          }, false),
                          fmt::format("{}_distance_{}.png", tag, view_names[k])),
                     fmt::format("distance of the output to the source, {} view", view_names[k]),
                     options.view_size, distance_legend);
    }
    html << "</div>\n";
    const bool has_uv = std::any_of(after.uv.begin(), after.uv.end(), [](const auto& u) { return !std::isnan(u[0].x()); });
    if (has_uv) {
      const Image& texture = textures.dominant(after);
      html << "<div class=\"grid\">\n";
      html << figure(save(uv_layout(after, texture, options.uv_size, renderer.ss,
                                    [&](std::size_t t) { return face_error_colour(t, Vec3::Zero()); }),
                          tag + "_uvlayout_error.png"),
                     "the output's UV layout, faces by UV error (dark lines: seams; the texture faded behind)",
                     options.uv_size, error_legend);
      html << figure(save(uv_layout(after, texture, options.uv_size, renderer.ss,
                                    [&](std::size_t t) {
                                      const Index f = after.face[t];
                                      const double r = f < fig.face_density_ratio.size() ? fig.face_density_ratio[f] : kNaN;
                                      return std::isnan(r) ? kNoUv : density_colour(r);
                                    }),
                          tag + "_uvlayout_density.png"),
                     "the output's UV layout, faces by UV density against the source (UV area / 3D area ratio)",
                     options.uv_size, density_legend);
      html << "</div>\n";
    }
  }
  html << kScript << "</body></html>\n";
  io::write_atomically((fs::path(dir) / "index.html").string(), [&](std::ostream& o) { o << html.str(); });
  return images;
}

}  // namespace simready::report
