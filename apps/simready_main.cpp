// The simready command-line tool: a thin front end over the library.
// Exit codes: 0 done, 2 bad input or usage (message names the file and the problem), 1 internal failure.
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/textures.hpp"
#include "simready/io/write_mesh.hpp"
#include "simready/mesh/inspect.hpp"
#include "simready/pipeline/check.hpp"
#include "simready/pipeline/convert.hpp"
#include "simready/report/visual_report.hpp"
#include "simready/sim/simulate.hpp"
#include "simready/tet/tet_io.hpp"
#include "simready/tet/tetrahedralize.hpp"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cmath>
#include <exception>
#include <fstream>
#include <iostream>
#include <filesystem>
#include <memory>
#include <new>
#include <limits>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitBadInput = 2;

std::string dump_json(const nlohmann::json& j, int indent) {
  // Names come from the file and need not be valid UTF-8: replace bad bytes rather than fail.
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

simready::Mesh read_input(const std::string& path) {
  simready::io::Warnings warnings;
  simready::Mesh mesh = simready::io::read_mesh(path, &warnings);
  for (const std::string& w : warnings) std::cerr << "simready: warning: " << w << "\n";
  return mesh;
}

int run_inspect(const std::string& input, bool json) {
  const simready::Mesh mesh = read_input(input);
  const simready::InspectReport report = simready::inspect(mesh, input);
  if (json)
    std::cout << dump_json(simready::to_json(report), 2) << "\n";
  else
    std::cout << simready::format_report(report);
  std::cout.flush();
  if (!std::cout) throw std::runtime_error("cannot write to standard output");
  return kExitOk;
}

/// A one-line progress bar on stderr, drawn only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled) : enabled_(enabled) {}
  ~ProgressBar() { finish(); }
  void update(const std::string& stage, const std::string& part, double fraction) {
    if (!enabled_) return;
    const int width = 24, filled = static_cast<int>(std::round(std::clamp(fraction, 0.0, 1.0) * width));
    std::string name = part.size() > 24 ? part.substr(0, 21) + "..." : part;
    std::cerr << fmt::format("\r{:<11} {:<24} [{}{}] {:3.0f}%", stage, name, std::string(filled, '#'),
                             std::string(width - filled, ' '), 100.0 * fraction)
              << std::flush;
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::cerr << "\r" << std::string(70, ' ') << "\r" << std::flush;
    drawn_ = false;
  }

 private:
  bool enabled_;
  bool drawn_ = false;
};

struct ConvertArgs {
  std::string input, output, report, report_dir, tet;
  std::string merge = "none", priority, project = "source", uv_transfer = "cut";
  std::vector<std::string> csg;
  double max_memory_gib = 0;
  bool no_tetgen = false, quiet = false;
  simready::pipeline::ConvertOptions options;
};

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const std::size_t comma = s.find(',', start);
    const std::string item = s.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

void print_tet_summary(const nlohmann::json& total, const std::string& path) {
  std::cout << fmt::format("  tet mesh {}: {} tets, {} points, dihedral angles {:.1f} to {:.1f} degrees, radius-edge p95 "
                           "{:.2f}, tet / surface volume differ by {:.1e}\n",
                           path, total["tetrahedra"].get<std::size_t>(), total["points"].get<std::size_t>(),
                           total["min_dihedral_degrees"].get<double>(), total["max_dihedral_degrees"].get<double>(),
                           total["radius_edge_ratio"]["p95"].get<double>(), total["volume_relative_difference"].get<double>());
}

int run_convert(ConvertArgs& args) {
  using namespace simready;
  const std::string out_ext = io::lowercase_extension(args.output);
  if (out_ext != "obj" && out_ext != "ply")
    throw InputError(args.output, "output must be an .obj or .ply file");
  if (!args.tet.empty() && !tet::is_tet_mesh_extension(args.tet))
    throw InputError(args.tet, "the tet mesh must be a .vtu, .msh, .mesh or .node file");
  args.options.tetrahedralize = !args.tet.empty();
  pipeline::ConvertOptions& o = args.options;
  o.merge = args.merge == "all" ? pipeline::MergeMode::all : pipeline::MergeMode::none;
  o.priority = split_commas(args.priority);
  for (const std::string& step : args.csg) o.csg.push_back(pipeline::parse_csg_step(step));
  o.project_onto_source = args.project == "source";
  o.run_tetgen = !args.no_tetgen;
  o.uv_transfer = args.uv_transfer;
  if (args.max_memory_gib > 0) o.max_memory_bytes = static_cast<std::size_t>(args.max_memory_gib * double(std::size_t(1) << 30));

  if (!args.report_dir.empty()) report::prepare_report_dir(args.report_dir);
  if (!o.texture.empty() && !image_size(o.texture)) throw InputError(o.texture, "not a readable PNG or JPEG image");
  const Mesh source = read_input(args.input);
  ProgressBar bar(!args.quiet && ::isatty(2));
  o.progress = [&](const std::string& stage, const std::string& part, double f) { bar.update(stage, part, f); };
  pipeline::ConvertResult result = pipeline::convert(source, o);
  bar.finish();
  result.report["input"] = args.input;
  result.report["output"] = args.output;
  for (const std::string& w : result.warnings) std::cerr << "simready: warning: " << w << "\n";

  // The report is written even when a part failed: it is the diagnosis.
  if (!args.report.empty())
    io::write_atomically(args.report, [&](std::ostream& out) { out << dump_json(result.report, 2) << "\n"; });
  if (!args.report_dir.empty()) {
    report::VisualReportOptions vo;
    vo.input = args.input;
    vo.output = args.output;
    vo.texture = o.texture;
    const int images = report::write_visual_report(args.report_dir, source, result, vo);
    std::cerr << "simready: visual report " << (std::filesystem::path(args.report_dir) / "index.html").string() << " (" << images
              << " images)\n";
  }
  if (!result.ok()) {
    for (const std::string& f : result.failures) std::cerr << "simready: error: " << f << "\n";
    std::cerr << "simready: error: no output written: the result is not simulation ready\n";
    return kExitInternal;
  }
  // The source's material libraries, referenced from where the output is written, so the
  // original textures apply unchanged.
  for (std::string& lib : result.output.material_libraries) {
    namespace fs = std::filesystem;
    const fs::path from = fs::path(source.source_dir.empty() ? "." : source.source_dir) / lib;
    std::error_code ec;
    const fs::path out_dir = fs::absolute(fs::path(args.output), ec).parent_path();
    const fs::path rel = fs::relative(fs::absolute(from, ec), out_dir, ec);
    if (!ec && !rel.empty()) lib = rel.generic_string();
  }
  if (!args.tet.empty()) tet::write_tet_mesh(result.volume, args.tet);
  if (out_ext == "obj")
    io::write_obj(result.output, args.output);
  else
    io::write_ply(result.output, args.output);

  const nlohmann::json& total = result.report["total"];
  std::cout << fmt::format("simready convert: {} -> {}  ({} parts, {} triangles, {:.2f} s)\n", args.input, args.output,
                           total["parts"].get<std::size_t>(), total["triangles"].get<std::size_t>(),
                           result.report["timings"]["total"].get<double>());
  for (const nlohmann::json& p : result.report["parts"]) {
    const nlohmann::json& v = p["verification"];
    const nlohmann::json& d = p["distance_to_source"]["result_to_source"];
    std::cout << fmt::format("  {:<28} {:>8} triangles  min angle {:5.1f}  max distance {:.3g}% of bbox ({:.1f}% of the "
                             "surface is new)  {}\n",
                             p["name"].get<std::string>(), v["triangles"].get<std::size_t>(),
                             p["quality"]["min_angle_degrees"].get<double>(),
                             100.0 * d["max_fraction_of_bbox_diagonal"].get<double>(),
                             100.0 * d["fraction_beyond_threshold"].get<double>(),
                             v["simulation_ready"].get<bool>() ? "simulation ready" : "NOT READY");
    if (p.contains("uv") && p["uv"].contains("fidelity")) {
      const nlohmann::json& t = p["uv"]["fidelity"]["transferred"];
      const std::size_t created = p["uv"]["fidelity"]["created_surface"]["faces"].get<std::size_t>();
      std::cout << fmt::format("  {:<28} UVs ({}): p99 {:.2f} texels, max {:.2f}, {:.2f}% broken faces, {:.2f}% with "
                               "density in [0.5, 2], {} flipped{}\n",
                               "", p["uv"]["mode"].get<std::string>(), t["texels"]["p99"].get<double>(),
                               t["texels"]["max"].get<double>(), t["broken_faces_percent"].get<double>(),
                               t["density_ratio"]["inside_percent"].get<double>(), t["flipped_faces"].get<std::size_t>(),
                               created ? fmt::format("; {} faces on surface stage 1 created, measured apart", created) : "");
      if (p["uv"].contains("comparison"))
        for (const auto& [mode, b] : p["uv"]["comparison"].items()) {
          const nlohmann::json& bt = b["fidelity"]["transferred"];
          std::cout << fmt::format("  {:<28}   same surface, {:<7}: p99 {:.2f} texels, max {:.2f}, {:.2f}% broken faces, {:.2f}% "
                                   "with density in [0.5, 2], {} flipped\n",
                                   "", mode, bt["texels"]["p99"].get<double>(), bt["texels"]["max"].get<double>(),
                                   bt["broken_faces_percent"].get<double>(), bt["density_ratio"]["inside_percent"].get<double>(),
                                   bt["flipped_faces"].get<std::size_t>());
        }
    }
  }
  if (!args.tet.empty()) print_tet_summary(result.report["total"]["tetrahedralization"]["total"], args.tet);
  return kExitOk;
}

struct CheckArgs {
  std::string input, source, report;
  bool no_tetgen = false;
  simready::pipeline::CheckOptions options;
};

/// Any surface mesh through simready's own checks (a peer tool's output, or ours).
int run_check(CheckArgs& args) {
  using namespace simready;
  args.options.run_tetgen = !args.no_tetgen;
  const Mesh mesh = read_input(args.input);
  std::unique_ptr<Mesh> source;
  if (!args.source.empty()) source = std::make_unique<Mesh>(read_input(args.source));
  pipeline::CheckResult result = pipeline::check(mesh, source.get(), args.options);
  result.report["input"] = args.input;
  if (source) result.report["source"] = args.source;
  if (!args.report.empty())
    io::write_atomically(args.report, [&](std::ostream& out) { out << dump_json(result.report, 2) << "\n"; });
  const nlohmann::json& total = result.report["total"];
  std::cout << fmt::format("simready check: {}  ({} parts, {} triangles): {}\n", args.input, total["parts"].get<std::size_t>(),
                           total["triangles"].get<std::size_t>(), result.simulation_ready ? "simulation ready" : "NOT simulation ready");
  for (const nlohmann::json& p : result.report["parts"]) {
    const nlohmann::json& v = p["verification"];
    std::cout << fmt::format("  {:<28} {:>8} triangles  open edges {}  non-manifold {}/{}  self-intersecting pairs {}  min angle {:.1f}",
                             p["name"].get<std::string>(), v["triangles"].get<std::size_t>(), v["boundary_edges"].get<std::size_t>(),
                             v["non_manifold_edges"].get<std::size_t>(), v["non_manifold_vertices"].get<std::size_t>(),
                             v["self_intersecting_pairs"].get<std::size_t>(), p["quality"]["min_angle_degrees"].get<double>());
    if (v.contains("tetgen")) std::cout << (v["tetgen"]["accepted"].get<bool>() ? "  TetGen ok" : "  TetGen refused");
    if (p.contains("distance_to_source"))
      std::cout << fmt::format("  max distance {:.3f}% of bbox",
                               100 * p["distance_to_source"]["result_to_source"]["max_fraction_of_bbox_diagonal"].get<double>());
    std::cout << "\n";
    if (p.contains("uv")) {
      const nlohmann::json& t = p["uv"]["fidelity"]["transferred"];
      std::cout << fmt::format("  {:<28} UVs: p99 {:.2f} texels, max {:.2f}, {:.2f}% broken faces\n", "", t["texels"]["p99"].get<double>(),
                               t["texels"]["max"].get<double>(), t["broken_faces_percent"].get<double>());
    }
  }
  for (const nlohmann::json& f : result.report["failures"]) std::cout << "  " << f.get<std::string>() << "\n";
  return kExitOk;
}

struct TetrahedralizeArgs {
  std::string input, output, report;
  simready::tet::TetOptions options;
};

int run_tetrahedralize(const TetrahedralizeArgs& args) {
  using namespace simready;
  if (!tet::is_tet_mesh_extension(args.output))
    throw InputError(args.output, "the tet mesh must be a .vtu, .msh, .mesh or .node file");
  const Mesh surface = read_input(args.input);
  tet::PartsTetResult result = tet::tetrahedralize_parts(surface, args.options);
  result.report["input"] = args.input;
  result.report["output"] = args.output;
  if (!args.report.empty())
    io::write_atomically(args.report, [&](std::ostream& out) { out << dump_json(result.report, 2) << "\n"; });
  if (!result.ok()) {
    for (const std::string& f : result.failures) std::cerr << "simready: error: " << args.input << ": part " << f << "\n";
    std::cerr << "simready: error: no output written\n";
    return kExitBadInput;
  }
  tet::write_tet_mesh(result.mesh, args.output);
  for (const nlohmann::json& p : result.report["parts"])
    std::cout << fmt::format("  {:<28} {:>9} tets  dihedral {:5.1f}..{:5.1f} deg  radius-edge p95 {:.2f}  volume "
                             "difference {:.1e}  {:.2f} s\n",
                             p["name"].get<std::string>(), p["quality"]["tetrahedra"].get<std::size_t>(),
                             p["quality"]["min_dihedral_degrees"].get<double>(), p["quality"]["max_dihedral_degrees"].get<double>(),
                             p["quality"]["radius_edge_ratio"]["p95"].get<double>(),
                             p["quality"]["volume_relative_difference"].get<double>(), p["seconds"].get<double>());
  print_tet_summary(result.report["total"], args.output);
  return kExitOk;
}

struct SimulateArgs {
  std::string input, output_dir, report, fix_part, gravity = "0,-9.81,0";
  double fix_below = std::numeric_limits<double>::quiet_NaN(), fix_bottom = std::numeric_limits<double>::quiet_NaN();
  int steps = 100, every = 1;
  double unit_scale = 1;  ///< meters per model unit
  std::string solver = "auto";
  bool quiet = false;
  simready::sim::Material material;
  simready::sim::StepOptions step;
};

simready::Vec3 parse_vector(const std::string& text, const std::string& what) {
  const std::vector<std::string> items = split_commas(text);
  simready::Vec3 v;
  try {
    if (items.size() != 3) throw std::invalid_argument(text);
    for (int k = 0; k < 3; ++k) v[k] = std::stod(items[k]);
  } catch (const std::exception&) {
    throw simready::InputError(what, "expected three numbers x,y,z, got '" + text + "'");
  }
  return v;
}

int run_simulate(SimulateArgs& args) {
  using namespace simready;
  args.step.gravity = parse_vector(args.gravity, "--gravity");
  args.step.solver = args.solver == "direct" ? sim::Solver::direct
                     : args.solver == "cg"   ? sim::Solver::conjugate_gradient
                                             : sim::Solver::automatic;
  // The physics runs in meters; heights, frames and the summary stay in model units.
  tet::TetMesh model = tet::read_vtu(args.input);
  tet::TetMesh mesh = model;
  for (Vec3& p : mesh.points) p *= args.unit_scale;
  // "Below" is along the up axis, against gravity (y when there is none).
  const Vec3 up = args.step.gravity.norm() > 0 ? Vec3(-args.step.gravity.normalized()) : Vec3(0, 1, 0);
  double low = std::numeric_limits<double>::infinity(), high = -low;
  for (const Vec3& p : mesh.points) {
    low = std::min(low, up.dot(p));
    high = std::max(high, up.dot(p));
  }
  std::vector<char> fixed(mesh.points.size(), 0);
  std::string fixing = "no fixed points (free fall)";
  try {
    if (!args.fix_part.empty()) {
      fixed = sim::points_of_part(mesh, args.fix_part);
      fixing = "part '" + args.fix_part + "' fixed";
    } else if (!std::isnan(args.fix_below) || !std::isnan(args.fix_bottom)) {
      const double height =
          !std::isnan(args.fix_below) ? args.fix_below * args.unit_scale : low + args.fix_bottom * (high - low);
      fixed = sim::points_below(mesh, up, height);
      fixing = fmt::format("points up to height {:.4g} fixed (the mesh spans {:.4g} to {:.4g} along the up axis)",
                           height / args.unit_scale, low / args.unit_scale, high / args.unit_scale);
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(args.input, e.what());
  }
  const std::size_t fixed_count = static_cast<std::size_t>(std::count(fixed.begin(), fixed.end(), 1));
  if ((!args.fix_part.empty() || !std::isnan(args.fix_below) || !std::isnan(args.fix_bottom)) && fixed_count == 0)
    throw InputError(args.input, fmt::format("no point is fixed: the mesh spans {:.4g} to {:.4g} along the up axis",
                                             low / args.unit_scale, high / args.unit_scale));
  std::unique_ptr<sim::CorotationalFem> fem;
  try {
    fem = std::make_unique<sim::CorotationalFem>(mesh, args.material, fixed);
  } catch (const std::invalid_argument& e) {
    throw InputError(args.input, e.what());
  }
  std::cout << fmt::format("simready simulate: {}  ({} points, {} tets, {} parts; {}, {} of them)\n", args.input,
                           mesh.points.size(), mesh.tets.size(), mesh.region_names.size(), fixing, fixed_count);
  if (fem->num_degenerate_tets())
    std::cerr << fmt::format("simready: warning: {}: {} tets have no volume (below 1e-10 of the mean); they carry no "
                             "mass or stiffness\n", args.input, fem->num_degenerate_tets());
  std::vector<std::pair<double, std::string>> frames;
  namespace fs = std::filesystem;
  auto write_frame = [&](int s) {
    if (args.output_dir.empty() || s % args.every != 0) return;
    tet::TetMesh frame = model;
    tet::Field displacement{"displacement", 3, {}}, velocity{"velocity", 3, {}};
    for (std::size_t p = 0; p < mesh.points.size(); ++p) {
      frame.points[p] = fem->positions()[p] / args.unit_scale;
      const Vec3 d = frame.points[p] - model.points[p];
      displacement.values.insert(displacement.values.end(), {d.x(), d.y(), d.z()});
      const Vec3& v = fem->velocities()[p];
      velocity.values.insert(velocity.values.end(), {v.x(), v.y(), v.z()});
    }
    tet::Field ratio{"volume_ratio", 1, {}};
    ratio.values.reserve(mesh.tets.size());
    {
      // Per cell of the file: the simulated tets in order, 1 for the degenerate ones left out.
      const std::vector<double> simulated = fem->volume_ratios();
      std::size_t k = 0;
      for (const tet::Tet& t : mesh.tets)
        ratio.values.push_back(k < fem->tets().size() && fem->tets()[k] == t ? simulated[k++] : 1.0);
    }
    const std::string name = fmt::format("frame_{:05d}.vtu", s);
    tet::write_vtu(frame, (fs::path(args.output_dir) / name).string(), {displacement, velocity}, {ratio});
    frames.emplace_back(s * args.step.dt, name);
  };
  if (!args.output_dir.empty()) {
    std::error_code ec;
    fs::create_directories(args.output_dir, ec);
    if (ec) throw InputError(args.output_dir, "cannot create the frames folder: " + ec.message());
  }
  write_frame(0);
  const sim::SimulationReport report = sim::run_simulation(*fem, args.step, args.steps, [&](int s, const sim::StepStats& st) {
    if (!args.quiet)
      std::cout << fmt::format("  step {:4d}  t {:7.3f} s  CG {:4d} it{}  kinetic {:.4e} J  elastic {:.4e} J  min volume "
                               "ratio {:.4f}  inverted {}\n",
                               s, s * args.step.dt, st.iterations, st.converged ? "" : " (not converged)", st.kinetic_energy,
                               st.elastic_energy, st.min_volume_ratio, st.inverted_tets);
    write_frame(s);
  });
  if (!args.output_dir.empty()) tet::write_pvd((fs::path(args.output_dir) / "simulation.pvd").string(), frames);
  nlohmann::json j = sim::to_json(report);
  if (!args.report.empty()) {
    j["input"] = args.input;
    j["points"] = mesh.points.size();
    j["tets"] = mesh.tets.size();
    j["fixed_points"] = fixed_count;
    j["degenerate_tets_left_out"] = fem->num_degenerate_tets();
    j["options"] = {{"dt", args.step.dt}, {"unit_scale", args.unit_scale}, {"steps", args.steps}, {"young", args.material.young},
                    {"poisson", args.material.poisson}, {"density", args.material.density},
                    {"damping", args.material.damping}, {"gravity", args.gravity}};
    io::write_atomically(args.report, [&](std::ostream& out) { out << dump_json(j, 2) << "\n"; });
  }
  std::cout << fmt::format("  {} steps in {:.2f} s ({:.3f} s per step, {:.1f} CG iterations on average), min volume ratio "
                           "{:.4f}: {}\n",
                           args.steps, report.seconds, j["seconds_per_step"].get<double>(), j["mean_iterations"].get<double>(),
                           j["min_volume_ratio"].get<double>(), report.ready ? "simulation ready" : "NOT simulation ready: " + report.verdict);
  if (!args.output_dir.empty()) std::cout << "  frames: " << (fs::path(args.output_dir) / "simulation.pvd").string() << "\n";
  return report.ready ? kExitOk : kExitInternal;
}

/// The TetGen quality switches, the same for convert --tet and tetrahedralize.
void add_tet_options(CLI::App* command, simready::tet::TetOptions& options) {
  command->add_option("--tet-quality", options.radius_edge_ratio, "Tet radius-edge ratio bound (TetGen -q; 0: none)")
      ->check(CLI::Range(0.0, 100.0));
  command->add_option("--tet-max-volume", options.max_volume, "Largest tet volume (TetGen -a; 0: no limit)")
      ->check(CLI::NonNegativeNumber);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"simready: turns broken, UV-mapped polygon models into simulation-ready meshes"};
  app.set_version_flag("--version", std::string("simready ") + SIMREADY_VERSION);
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("-j,--jobs", threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);

  std::string inspect_input;
  bool inspect_json = false;
  CLI::App* inspect = app.add_subcommand("inspect", "Report the defects of a mesh, per part and in total");
  inspect->add_option("IN", inspect_input, "Input mesh (.obj .gltf .glb .ply .stl .off)")->required();
  inspect->add_flag("--json", inspect_json, "Print one JSON object instead of tables");

  ConvertArgs c;
  auto& o = c.options;
  CLI::App* convert = app.add_subcommand("convert", "Make every part a verified, simulation-ready closed surface");
  convert->add_option("IN", c.input, "Input mesh (.obj .gltf .glb .ply .stl .off)")->required();
  convert->add_option("-o,--output", c.output, "Output mesh (.obj or .ply), one group per part")->required();
  auto* res = convert->add_option("--resolution", o.resolution, "Voxels along the longest side of each part")
                  ->check(CLI::Range(8, 4096));
  convert->add_option("--voxel-size", o.voxel_size, "Voxel size in model units (same for all parts)")
      ->check(CLI::PositiveNumber)
      ->excludes(res);
  convert->add_option("--edge-length", o.edge_length, "Target edge length (default: the source's, within 1 to 8 voxels)")
      ->check(CLI::PositiveNumber);
  convert->add_flag("--adaptive", o.adaptive, "Curvature-driven edge lengths limited by --gradation");
  convert->add_option("--gradation", o.gradation, "Max rate of edge-length change between neighbours (adaptive)")
      ->check(CLI::Range(0.01, 10.0));
  convert->add_option("--min-edge-length", o.min_edge_length, "Adaptive: shortest edge (default: one voxel)")->check(CLI::PositiveNumber);
  convert->add_option("--max-edge-length", o.max_edge_length, "Adaptive: longest edge (default: 4x the uniform length)")->check(CLI::PositiveNumber);
  convert->add_option("--tolerance", o.tolerance, "Adaptive: approximation tolerance (default: 0.1 voxel)")->check(CLI::PositiveNumber);
  convert->add_option("--iterations", o.remesh_iterations, "Remeshing iterations")->check(CLI::Range(0, 100));
  convert->add_option("--project", c.project, "Project the remeshed surface onto the source where it agrees, or onto the isosurface only")
      ->check(CLI::IsMember({"source", "isosurface"}));
  convert->add_option("--merge", c.merge, "none: every part its own closed surface, made disjoint; all: one union")
      ->check(CLI::IsMember({"none", "all"}));
  convert->add_option("--priority", c.priority, "Part order for making parts disjoint (a,b,c; default: file order)");
  convert->add_option("--csg", c.csg, "CSG between parts before anything else: a+b (union), a-b, a*b; repeatable");
  convert->add_option("--clearance", o.clearance, "Gap kept between parts (default: one voxel)")->check(CLI::NonNegativeNumber);
  convert->add_option("--max-memory", c.max_memory_gib, "Memory limit in GiB (default: half the RAM)")->check(CLI::PositiveNumber);
  convert->add_option("--uv-transfer", c.uv_transfer,
                      "UV transfer: cut (along the seams, default), island (island labelling), nearest (proximity "
                      "baseline) or none")
      ->check(CLI::IsMember({"cut", "island", "nearest", "none"}));
  convert->add_option("--texture", o.texture, "The texture image of a model whose materials name none (shown in the "
                      "visual report; its size counts for the UV error figures)");
  convert->add_option("--texture-size", o.texture_size, "Texels per UV unit for the UV error figures (default: the "
                      "material's texture, else 1024)")->check(CLI::PositiveNumber);
  convert->add_flag("--uv-compare", o.compare_uv_modes, "Also measure the nearest and island baselines on the same "
                    "surface and print them beside the chosen mode");
  convert->add_flag("--texture-clamp", o.texture_clamps, "UV errors for a texture that clamps: UVs a whole repeat apart "
                    "count as apart (default: the texture repeats, as OBJ and glTF default to)");
  // Below 0.05 the cut's slivers defeat its remesh (spot falls back to island labelling; the
  // makehuman hair ran for over an hour at 0 and grew to 9 GB).
  convert->add_option("--snap-ratio", o.snap_ratio, "Cut: move an edge's end onto a seam instead of splitting closer "
                      "than this fraction of the edge (0.05 to 0.5)")->check(CLI::Range(0.05, 0.5));
  convert->add_option("--uv-jump", o.uv_jump_texels, "Cut: where the source's UVs jump inside one chart (the sides of "
                      "a thin sheet, a gap the voxels closed) by more than this many texels, cut there like at a seam "
                      "(default 2; 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-kink", o.uv_kink_texels, "Cut: where the source's UVs bend inside one chart (a crease the "
                      "texture wraps around) so that an edge's linear UVs miss them by more than this many texels, cut "
                      "the edge there (default 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-bend", o.uv_bend_texels, "Cut: along the creases of the source where its UVs bend inside "
                      "one chart (turning by a degree or more, longer than two target edge lengths) so that a rounding "
                      "one voxel in radius would miss them by this many texels, as along seams; a part with such creases is "
                      "cut both with and without them and the cut with fewer broken faces kept (default 4; 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-source-kink", o.uv_source_kink_texels, "Cut: along the source's edges inside one chart "
                      "where its UVs kink or fold back (the surface turning by under 20 degrees, in chains spanning two "
                      "target edge lengths) so that a triangle across them would miss them by this many texels, as "
                      "along seams (default 16; 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-seam-chord", o.uv_seam_chord_voxels, "Cut: split an edge between two points of a seam "
                      "whose middle lies this many voxels farther from one of its charts than from the source (a seam "
                      "that bends away; default 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-tolerance", o.uv_tolerance, "Cut: remesh finer where the UVs inside a triangle stray from "
                      "the source's by more than this many texels, bisect them past half of it (default 1; 0: never)")->check(CLI::NonNegativeNumber);
  convert->add_option("--uv-samples", o.uv_samples, "Area-uniform samples per face on average in the UV error figures, "
                      "besides 4 fixed ones (default 4; the largest error grows with them)")->check(CLI::Range(0.0, 1024.0));
  convert->add_option("--report", c.report, "Write every figure as JSON");
  convert->add_option("--report-dir", c.report_dir, "Write a visual report: DIR/index.html with renders of every part "
                      "(textured before / after, UV error, distance to the source, UV layout)");
  convert->add_flag("--no-tetgen", c.no_tetgen, "Skip the TetGen check");
  convert->add_option("--tet", c.tet, "Also write the tet mesh of every part (.vtu .msh .mesh .node)");
  add_tet_options(convert, o.tet);
  convert->add_flag("-q,--quiet", c.quiet, "No progress bar");

  CheckArgs k;
  CLI::App* check = app.add_subcommand("check", "Measure any surface mesh with simready's checks (e.g. a peer tool's output)");
  check->add_option("IN", k.input, "Mesh to check")->required();
  check->add_option("--source", k.source, "The source it was made from: distance to it and UV error against its UVs");
  check->add_option("--report", k.report, "Write every figure as JSON");
  check->add_option("--texture-size", k.options.texture_size, "Texels per UV unit (default: the source's texture, else 1024)")
      ->check(CLI::PositiveNumber);
  check->add_flag("--texture-clamp", k.options.texture_clamps, "Count UVs a whole texture repeat apart as apart");
  check->add_option("--uv-samples", k.options.uv_samples, "Area-uniform samples per face on average in the UV error "
                    "figures, besides 4 fixed ones (default 4, as convert; the largest error grows with them)")
      ->check(CLI::Range(0.0, 1024.0));
  check->add_flag("--no-tetgen", k.no_tetgen, "Skip the TetGen check");

  TetrahedralizeArgs t;
  CLI::App* tetra = app.add_subcommand("tetrahedralize", "Fill every closed part of a surface mesh with tetrahedra (TetGen)");
  tetra->add_option("IN", t.input, "Closed surface mesh, one part per group (e.g. the output of convert)")->required();
  tetra->add_option("-o,--output", t.output, "Tet mesh (.vtu .msh .mesh .node)")->required();
  add_tet_options(tetra, t.options);
  tetra->add_option("--report", t.report, "Write the tet quality figures as JSON");

  SimulateArgs s;
  CLI::App* simulate = app.add_subcommand("simulate", "Co-rotational FEM with implicit Euler and gravity on a tet mesh");
  simulate->add_option("IN", s.input, "Tet mesh (.vtu, as tetrahedralize or convert --tet write it)")->required();
  simulate->add_option("--steps", s.steps, "Time steps")->check(CLI::Range(0, 1000000));
  simulate->add_option("--dt", s.step.dt, "Time step (s)")->check(CLI::PositiveNumber);
  simulate->add_option("--young", s.material.young, "Young's modulus (Pa)")->check(CLI::PositiveNumber);
  simulate->add_option("--poisson", s.material.poisson, "Poisson's ratio")->check(CLI::Range(0.0, 0.4999));
  simulate->add_option("--density", s.material.density, "Density (kg/m^3)")->check(CLI::PositiveNumber);
  simulate->add_option("--damping", s.material.damping, "Stiffness-proportional damping (s)")->check(CLI::NonNegativeNumber);
  simulate->add_option("--unit-scale", s.unit_scale, "Meters per model unit (0.01 for a model in cm)")->check(CLI::PositiveNumber);
  simulate->add_option("--gravity", s.gravity, "Gravity x,y,z (m/s^2); up is against it");
  auto* below = simulate->add_option("--fix-below", s.fix_below, "Fix the points up to this height along the up axis");
  auto* bottom = simulate->add_option("--fix-bottom", s.fix_bottom, "Fix the lowest fraction of the height (0..1)")
                     ->check(CLI::Range(0.0, 1.0))
                     ->excludes(below);
  simulate->add_option("--fix-part", s.fix_part, "Fix every point of this part")->excludes(below)->excludes(bottom);
  simulate->add_option("-o,--output", s.output_dir, "Folder for the VTU frames and their simulation.pvd");
  simulate->add_option("--every", s.every, "Write every Nth step")->check(CLI::PositiveNumber);
  simulate->add_option("--tolerance", s.step.tolerance, "CG relative residual")->check(CLI::PositiveNumber);
  simulate->add_option("--solver", s.solver, "Linear solver: auto (direct while affordable), direct (sparse LDLT) or cg")
      ->check(CLI::IsMember({"auto", "direct", "cg"}));
  simulate->add_option("--report", s.report, "Write the per-step figures as JSON");
  simulate->add_flag("-q,--quiet", s.quiet, "No line per step");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help/version on stdout, errors on stderr
    return code == 0 ? kExitOk : kExitBadInput;
  }

  std::unique_ptr<tbb::global_control> thread_limit;
  if (threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  try {
    if (*inspect) return run_inspect(inspect_input, inspect_json);
    if (*convert) return run_convert(c);
    if (*check) return run_check(k);
    if (*tetra) return run_tetrahedralize(t);
    if (*simulate) return run_simulate(s);
  } catch (const simready::InputError& e) {
    std::cerr << "simready: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "simready: internal error: out of memory\n";
    return kExitInternal;
  } catch (const std::exception& e) {
    std::cerr << "simready: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitInternal;
}
