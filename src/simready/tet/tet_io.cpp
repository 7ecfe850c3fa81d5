#include "simready/tet/tet_io.hpp"

#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"
#include "simready/io/write_mesh.hpp"
#include "simready/io/xml_escape.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

namespace simready::tet {
namespace {

const char* const kBase64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

void append_base64(std::string& out, const unsigned char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b0 = data[i], b1 = i + 1 < n ? data[i + 1] : 0, b2 = i + 2 < n ? data[i + 2] : 0;
    const std::uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += i + 1 < n ? kBase64[(v >> 6) & 63] : '=';
    out += i + 2 < n ? kBase64[v & 63] : '=';
  }
}

/// VTK's inline binary: the byte count (UInt64) and the data, each base64-encoded on its own.
template <class T>
std::string vtk_binary(const std::vector<T>& values) {
  std::string out;
  const std::uint64_t bytes = sizeof(T) * values.size();
  append_base64(out, reinterpret_cast<const unsigned char*>(&bytes), sizeof bytes);
  append_base64(out, reinterpret_cast<const unsigned char*>(values.data()), bytes);
  return out;
}

/// Names in one attribute: ';' separates, '%XX' escapes what XML or the separator would break.
std::string escape_names(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) out += ';';
    for (unsigned char c : names[i]) {
      if (c == '%' || c == ';' || c == '"' || c == '<' || c == '>' || c == '&' || c < 32)
        out += fmt::format("%{:02X}", c);
      else
        out += static_cast<char>(c);
    }
  }
  return out;
}

std::vector<std::string> unescape_names(const std::string& text) {
  std::vector<std::string> names(1);
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == ';') {
      names.emplace_back();
    } else if (text[i] == '%' && i + 2 < text.size()) {
      names.back() += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      names.back() += text[i];
    }
  }
  return names;
}

void write_field(std::ostream& out, const Field& f) {
  out << "        <DataArray type=\"Float64\" Name=\"" << io::xml_escape(f.name) << "\" NumberOfComponents=\"" << f.components
      << "\" format=\"binary\">\n"
      << vtk_binary(f.values) << "\n        </DataArray>\n";
}

std::string region_name(const TetMesh& mesh, std::size_t r) {
  return r < mesh.region_names.size() && !mesh.region_names[r].empty() ? mesh.region_names[r] : fmt::format("part{}", r);
}

/// Every point's region (the first tet's that uses it); points used by no tet get region 0.
std::vector<Index> point_regions(const TetMesh& mesh) {
  std::vector<Index> region(mesh.points.size(), kNone);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    for (Index p : mesh.tets[t])
      if (region[p] == kNone) region[p] = mesh.tet_region[t];
  for (Index& r : region)
    if (r == kNone) r = 0;
  return region;
}

std::size_t num_regions(const TetMesh& mesh) {
  std::size_t n = mesh.region_names.size();
  for (Index r : mesh.tet_region) n = std::max<std::size_t>(n, r + 1);
  return std::max<std::size_t>(n, 1);
}

}  // namespace

bool is_tet_mesh_extension(const std::string& path) {
  const std::string ext = io::lowercase_extension(path);
  return ext == "vtu" || ext == "msh" || ext == "mesh" || ext == "node";
}

void write_tet_mesh(const TetMesh& mesh, const std::string& path) {
  const std::string ext = io::lowercase_extension(path);
  if (ext == "vtu")
    write_vtu(mesh, path);
  else if (ext == "msh")
    write_msh(mesh, path);
  else if (ext == "mesh")
    write_medit(mesh, path);
  else if (ext == "node")
    write_tetgen_files(mesh, path);
  else
    throw InputError(path, "unknown tet-mesh format (use .vtu, .msh, .mesh or .node)");
}

void write_vtu(const TetMesh& mesh, const std::string& path, const std::vector<Field>& point_fields,
               const std::vector<Field>& cell_fields) {
  io::write_atomically(path, [&](std::ostream& out) {
    out << "<?xml version=\"1.0\"?>\n"
        << "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
        << "  <UnstructuredGrid>\n"
        << "    <Piece NumberOfPoints=\"" << mesh.points.size() << "\" NumberOfCells=\"" << mesh.tets.size() << "\">\n";
    out << "      <PointData>\n";
    if (mesh.point_uv.size() == mesh.points.size()) {
      Field uv{"uv", 2, {}};
      for (const Vec2& t : mesh.point_uv) uv.values.insert(uv.values.end(), {t.x(), t.y()});
      write_field(out, uv);
    }
    for (const Field& f : point_fields) write_field(out, f);
    out << "      </PointData>\n      <CellData Scalars=\"part\">\n";
    std::vector<std::int32_t> part(mesh.tet_region.begin(), mesh.tet_region.end());
    out << "        <DataArray type=\"Int32\" Name=\"part\" format=\"binary\" simready_part_names=\""
        << escape_names(mesh.region_names) << "\">\n"
        << vtk_binary(part) << "\n        </DataArray>\n";
    for (const Field& f : cell_fields) write_field(out, f);
    out << "      </CellData>\n      <Points>\n";
    std::vector<double> xyz;
    xyz.reserve(3 * mesh.points.size());
    for (const Vec3& p : mesh.points) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
    out << "        <DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"binary\">\n"
        << vtk_binary(xyz) << "\n        </DataArray>\n      </Points>\n      <Cells>\n";
    std::vector<std::int64_t> connectivity, offsets;
    connectivity.reserve(4 * mesh.tets.size());
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      for (Index p : mesh.tets[t]) connectivity.push_back(p);
      offsets.push_back(static_cast<std::int64_t>(4 * (t + 1)));
    }
    const std::vector<std::uint8_t> types(mesh.tets.size(), 10);  // VTK_TETRA
    out << "        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"binary\">\n" << vtk_binary(connectivity)
        << "\n        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">\n"
        << vtk_binary(offsets) << "\n        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"binary\">\n"
        << vtk_binary(types) << "\n        </DataArray>\n      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  });
}

void write_msh(const TetMesh& mesh, const std::string& path) {
  // Gmsh MSH 4.1 (ASCII): one volume entity and one surface entity per region, both with the
  // region's physical group (tag = region + 1, named after the part).
  const std::size_t regions = num_regions(mesh);
  const std::vector<Index> node_region = point_regions(mesh);
  std::vector<BoundingBox> box(regions);
  for (std::size_t p = 0; p < mesh.points.size(); ++p) box[node_region[p]].extend(mesh.points[p]);
  io::write_atomically(path, [&](std::ostream& out) {
    out << std::setprecision(17);
    out << "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n" << 2 * regions << "\n";
    for (std::size_t r = 0; r < regions; ++r) {
      std::string name = region_name(mesh, r);
      std::replace(name.begin(), name.end(), '"', '\'');
      out << "2 " << r + 1 << " \"" << name << "_surface\"\n3 " << r + 1 << " \"" << name << "\"\n";
    }
    out << "$EndPhysicalNames\n$Entities\n0 0 " << regions << " " << regions << "\n";
    auto bounds = [&](std::size_t r) {
      const BoundingBox& b = box[r];
      const Vec3 lo = b.empty() ? Vec3::Zero() : b.min, hi = b.empty() ? Vec3::Zero() : b.max;
      return fmt::format("{:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g}", lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
    };
    for (std::size_t r = 0; r < regions; ++r) out << r + 1 << " " << bounds(r) << " 1 " << r + 1 << " 0\n";
    for (std::size_t r = 0; r < regions; ++r) out << r + 1 << " " << bounds(r) << " 1 " << r + 1 << " 1 " << r + 1 << "\n";
    out << "$EndEntities\n$Nodes\n";
    std::vector<std::vector<Index>> nodes(regions);
    for (std::size_t p = 0; p < mesh.points.size(); ++p) nodes[node_region[p]].push_back(static_cast<Index>(p));
    std::size_t blocks = 0;
    for (const auto& n : nodes) blocks += !n.empty();
    out << blocks << " " << mesh.points.size() << " 1 " << mesh.points.size() << "\n";
    for (std::size_t r = 0; r < regions; ++r) {
      if (nodes[r].empty()) continue;
      out << "3 " << r + 1 << " 0 " << nodes[r].size() << "\n";
      for (Index p : nodes[r]) out << p + 1 << "\n";
      for (Index p : nodes[r]) out << mesh.points[p].x() << " " << mesh.points[p].y() << " " << mesh.points[p].z() << "\n";
    }
    out << "$EndNodes\n$Elements\n";
    std::vector<std::vector<std::size_t>> tris(regions), tets(regions);
    for (std::size_t f = 0; f < mesh.boundary.size(); ++f) tris[mesh.boundary_region[f]].push_back(f);
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) tets[mesh.tet_region[t]].push_back(t);
    std::size_t element_blocks = 0;
    for (std::size_t r = 0; r < regions; ++r) element_blocks += !tris[r].empty() + !tets[r].empty();
    const std::size_t elements = mesh.boundary.size() + mesh.tets.size();
    out << element_blocks << " " << elements << " 1 " << elements << "\n";
    std::size_t tag = 1;
    for (std::size_t r = 0; r < regions; ++r) {
      if (tris[r].empty()) continue;
      out << "2 " << r + 1 << " 2 " << tris[r].size() << "\n";
      for (std::size_t f : tris[r]) {
        const Triangle& t = mesh.boundary[f];
        out << tag++ << " " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
      }
    }
    for (std::size_t r = 0; r < regions; ++r) {
      if (tets[r].empty()) continue;
      out << "3 " << r + 1 << " 4 " << tets[r].size() << "\n";
      for (std::size_t i : tets[r]) {
        const Tet& t = mesh.tets[i];
        out << tag++ << " " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << " " << t[3] + 1 << "\n";
      }
    }
    out << "$EndElements\n";
  });
}

void write_medit(const TetMesh& mesh, const std::string& path) {
  const std::vector<Index> node_region = point_regions(mesh);
  io::write_atomically(path, [&](std::ostream& out) {
    out << std::setprecision(17);
    out << "MeshVersionFormatted 2\nDimension 3\n\n# parts (reference = index + 1):";
    for (std::size_t r = 0; r < num_regions(mesh); ++r) out << " " << r + 1 << "=" << region_name(mesh, r);
    out << "\n\nVertices\n" << mesh.points.size() << "\n";
    for (std::size_t p = 0; p < mesh.points.size(); ++p)
      out << mesh.points[p].x() << " " << mesh.points[p].y() << " " << mesh.points[p].z() << " " << node_region[p] + 1 << "\n";
    out << "\nTriangles\n" << mesh.boundary.size() << "\n";
    for (std::size_t f = 0; f < mesh.boundary.size(); ++f) {
      const Triangle& t = mesh.boundary[f];
      out << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << " " << mesh.boundary_region[f] + 1 << "\n";
    }
    out << "\nTetrahedra\n" << mesh.tets.size() << "\n";
    for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
      const Tet& t = mesh.tets[i];
      out << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << " " << t[3] + 1 << " " << mesh.tet_region[i] + 1 << "\n";
    }
    out << "\nEnd\n";
  });
}

void write_tetgen_files(const TetMesh& mesh, const std::string& node_path) {
  // TetGen's own files, 1-based; the region is the tet's attribute and the face's marker.
  const std::filesystem::path base = std::filesystem::path(node_path).replace_extension();
  io::write_atomically(node_path, [&](std::ostream& out) {
    out << std::setprecision(17) << "# simready: " << mesh.points.size() << " points\n" << mesh.points.size() << " 3 0 0\n";
    for (std::size_t p = 0; p < mesh.points.size(); ++p)
      out << p + 1 << " " << mesh.points[p].x() << " " << mesh.points[p].y() << " " << mesh.points[p].z() << "\n";
  });
  io::write_atomically(base.string() + ".ele", [&](std::ostream& out) {
    out << "# regions:";
    for (std::size_t r = 0; r < num_regions(mesh); ++r) out << " " << r + 1 << "=" << region_name(mesh, r);
    out << "\n" << mesh.tets.size() << " 4 1\n";
    for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
      const Tet& t = mesh.tets[i];
      out << i + 1 << " " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << " " << t[3] + 1 << " "
          << mesh.tet_region[i] + 1 << "\n";
    }
  });
  io::write_atomically(base.string() + ".face", [&](std::ostream& out) {
    out << mesh.boundary.size() << " 1\n";
    for (std::size_t f = 0; f < mesh.boundary.size(); ++f) {
      const Triangle& t = mesh.boundary[f];
      out << f + 1 << " " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << " " << mesh.boundary_region[f] + 1 << "\n";
    }
  });
}

void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& frames) {
  io::write_atomically(path, [&](std::ostream& out) {
    out << std::setprecision(10);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
    for (const auto& [time, file] : frames)
      out << "    <DataSet timestep=\"" << time << "\" group=\"\" part=\"0\" file=\"" << io::xml_escape(file) << "\"/>\n";
    out << "  </Collection>\n</VTKFile>\n";
  });
}

// ---------------------------------------------------------------------------------------------
// Reading VTU

namespace {

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

/// Decodes base64, where '=' padding may end an inner block (VTK encodes header and data apart).
std::vector<unsigned char> decode_base64(const std::string& text, const std::string& file) {
  std::vector<unsigned char> out;
  int quad[4], n = 0;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) continue;
    quad[n++] = c == '=' ? -2 : base64_value(c);
    if (quad[n - 1] == -1) throw InputError(file, "invalid character in binary (base64) data");
    if (n < 4) continue;
    n = 0;
    if (quad[0] < 0 || quad[1] < 0) throw InputError(file, "invalid padding in binary (base64) data");
    out.push_back(static_cast<unsigned char>((quad[0] << 2) | (quad[1] >> 4)));
    if (quad[2] >= 0) out.push_back(static_cast<unsigned char>(((quad[1] & 15) << 4) | (quad[2] >> 2)));
    if (quad[2] >= 0 && quad[3] >= 0) out.push_back(static_cast<unsigned char>(((quad[2] & 3) << 6) | quad[3]));
  }
  if (n != 0) throw InputError(file, "truncated binary (base64) data");
  return out;
}

struct XmlTag {
  std::map<std::string, std::string> attributes;
  std::size_t end = 0;  ///< just after '>'
};

XmlTag parse_tag(const std::string& text, std::size_t start, const std::string& file) {
  XmlTag tag;
  const std::size_t close = text.find('>', start);
  if (close == std::string::npos) throw InputError(file, "unterminated XML tag");
  tag.end = close + 1;
  std::size_t i = text.find_first_of(" \t\r\n/>", start + 1);
  while (i < close) {
    while (i < close && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == '/')) ++i;
    const std::size_t eq = text.find('=', i);
    if (eq == std::string::npos || eq > close) break;
    std::string key = text.substr(i, eq - i);
    while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
    const std::size_t q0 = text.find_first_of("\"'", eq);
    if (q0 == std::string::npos || q0 > close) break;
    const std::size_t q1 = text.find(text[q0], q0 + 1);
    if (q1 == std::string::npos) throw InputError(file, "unterminated XML attribute");
    tag.attributes[key] = text.substr(q0 + 1, q1 - q0 - 1);
    i = q1 + 1;
  }
  return tag;
}

struct DataArray {
  std::map<std::string, std::string> attributes;
  std::vector<double> values;
  std::string name() const {
    auto it = attributes.find("Name");
    return it == attributes.end() ? std::string() : it->second;
  }
};

template <class T>
void append_values(const unsigned char* data, std::size_t count, std::vector<double>& out) {
  for (std::size_t i = 0; i < count; ++i) {
    T v;
    std::memcpy(&v, data + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

std::size_t type_size(const std::string& type, const std::string& file) {
  static const std::map<std::string, std::size_t> sizes = {{"Int8", 1},   {"UInt8", 1},  {"Int16", 2},  {"UInt16", 2},
                                                           {"Int32", 4},  {"UInt32", 4}, {"Int64", 8},  {"UInt64", 8},
                                                           {"Float32", 4}, {"Float64", 8}};
  auto it = sizes.find(type);
  if (it == sizes.end()) throw InputError(file, "unsupported VTU data type '" + type + "'");
  return it->second;
}

void decode_binary(const std::string& type, const unsigned char* data, std::size_t count, std::vector<double>& out) {
  if (type == "Int8") append_values<std::int8_t>(data, count, out);
  else if (type == "UInt8") append_values<std::uint8_t>(data, count, out);
  else if (type == "Int16") append_values<std::int16_t>(data, count, out);
  else if (type == "UInt16") append_values<std::uint16_t>(data, count, out);
  else if (type == "Int32") append_values<std::int32_t>(data, count, out);
  else if (type == "UInt32") append_values<std::uint32_t>(data, count, out);
  else if (type == "Int64") append_values<std::int64_t>(data, count, out);
  else if (type == "UInt64") append_values<std::uint64_t>(data, count, out);
  else if (type == "Float32") append_values<float>(data, count, out);
  else append_values<double>(data, count, out);
}

DataArray read_data_array(const std::string& text, std::size_t start, bool header64, const std::string& file,
                          std::size_t* next) {
  DataArray a;
  const XmlTag tag = parse_tag(text, start, file);
  a.attributes = tag.attributes;
  const std::size_t stop = text.find("</DataArray>", tag.end);
  if (stop == std::string::npos) throw InputError(file, "unterminated DataArray '" + a.name() + "'");
  *next = stop + 12;
  const std::string body = text.substr(tag.end, stop - tag.end);
  const std::string type = a.attributes.count("type") ? a.attributes["type"] : "";
  const std::string format = a.attributes.count("format") ? a.attributes["format"] : "ascii";
  const std::size_t size = type_size(type, file);
  if (format == "ascii") {
    std::istringstream in(body);
    double v;
    while (in >> v) a.values.push_back(v);
    if (!in.eof()) throw InputError(file, "unreadable number in DataArray '" + a.name() + "'");
  } else if (format == "binary") {
    const std::size_t header = header64 ? 8 : 4;
    std::string compact;
    for (char c : body)
      if (!std::isspace(static_cast<unsigned char>(c))) compact += c;
    std::vector<unsigned char> bytes = decode_base64(compact, file);
    if (bytes.size() < header) throw InputError(file, "binary DataArray '" + a.name() + "' has no byte count");
    std::uint64_t count_bytes = 0;
    std::memcpy(&count_bytes, bytes.data(), header);
    if (bytes.size() - header < count_bytes || count_bytes % size)
      throw InputError(file, "binary DataArray '" + a.name() + "' is shorter than its byte count");
    decode_binary(type, bytes.data() + header, count_bytes / size, a.values);
  } else {
    throw InputError(file, "DataArray format '" + format + "' is not supported (write ascii or binary VTU)");
  }
  return a;
}

}  // namespace

void compute_boundary(TetMesh& mesh) {
  // A face is on the boundary when exactly one tet has it. Faces of tet (a,b,c,d), outward.
  std::map<std::array<Index, 3>, std::pair<int, std::pair<Triangle, Index>>> count;
  for (std::size_t i = 0; i < mesh.tets.size(); ++i) {
    const Tet& t = mesh.tets[i];
    const Triangle local[4] = {{t[1], t[2], t[3]}, {t[0], t[3], t[2]}, {t[0], t[1], t[3]}, {t[0], t[2], t[1]}};
    for (const Triangle& f : local) {
      std::array<Index, 3> sorted = f;
      std::sort(sorted.begin(), sorted.end());
      auto [it, inserted] = count.try_emplace(sorted, 0, std::make_pair(f, mesh.tet_region[i]));
      ++it->second.first;
    }
  }
  mesh.boundary.clear();
  mesh.boundary_region.clear();
  for (const auto& [sorted, entry] : count)
    if (entry.first == 1) {
      mesh.boundary.push_back(entry.second.first);
      mesh.boundary_region.push_back(entry.second.second);
    }
}

TetMesh read_vtu(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const std::size_t vtk = text.find("<VTKFile");
  if (vtk == std::string::npos) throw InputError(path, "not a VTK XML file (no <VTKFile> element)");
  const XmlTag root = parse_tag(text, vtk, path);
  auto attr = [&](const XmlTag& t, const std::string& k) {
    auto it = t.attributes.find(k);
    return it == t.attributes.end() ? std::string() : it->second;
  };
  if (attr(root, "type") != "UnstructuredGrid") throw InputError(path, "not an unstructured grid (VTKFile type is '" + attr(root, "type") + "')");
  if (!attr(root, "compressor").empty()) throw InputError(path, "compressed VTU is not supported; save it uncompressed");
  if (attr(root, "byte_order") == "BigEndian") throw InputError(path, "big-endian VTU is not supported");
  if (text.find("<AppendedData") != std::string::npos)
    throw InputError(path, "VTU with appended data is not supported; save it as ascii or binary (inline)");
  const bool header64 = attr(root, "header_type") == "UInt64";
  const std::size_t piece_at = text.find("<Piece", root.end);
  if (piece_at == std::string::npos) throw InputError(path, "no <Piece> in the unstructured grid");
  if (text.find("<Piece", piece_at + 6) != std::string::npos) throw InputError(path, "VTU with several pieces is not supported");
  const XmlTag piece = parse_tag(text, piece_at, path);
  std::size_t num_points = 0, num_cells = 0;
  try {
    num_points = std::stoull(attr(piece, "NumberOfPoints"));
    num_cells = std::stoull(attr(piece, "NumberOfCells"));
  } catch (const std::exception&) {
    throw InputError(path, "<Piece> lacks NumberOfPoints or NumberOfCells");
  }
  const std::size_t points_at = text.find("<Points", piece.end), cells_at = text.find("<Cells", piece.end);
  const std::size_t cell_data_at = text.find("<CellData", piece.end);
  if (points_at == std::string::npos || cells_at == std::string::npos) throw InputError(path, "no <Points> or no <Cells>");
  std::size_t next = 0;
  const std::size_t first_array = text.find("<DataArray", points_at);
  if (first_array == std::string::npos) throw InputError(path, "<Points> has no DataArray");
  const DataArray xyz = read_data_array(text, first_array, header64, path, &next);
  if (xyz.values.size() != 3 * num_points) throw InputError(path, fmt::format("expected {} point coordinates, found {}", 3 * num_points, xyz.values.size()));
  std::map<std::string, DataArray> cells;
  for (std::size_t at = text.find("<DataArray", cells_at); at != std::string::npos && at < text.find("</Cells>", cells_at);
       at = text.find("<DataArray", next)) {
    DataArray a = read_data_array(text, at, header64, path, &next);
    cells[a.name()] = std::move(a);
  }
  for (const char* name : {"connectivity", "offsets", "types"})
    if (!cells.count(name)) throw InputError(path, std::string("<Cells> has no '") + name + "' array");
  const std::vector<double>& types = cells["types"].values;
  const std::vector<double>& offsets = cells["offsets"].values;
  const std::vector<double>& connectivity = cells["connectivity"].values;
  if (types.size() != num_cells || offsets.size() != num_cells) throw InputError(path, "cell arrays disagree with NumberOfCells");

  TetMesh mesh;
  mesh.points.resize(num_points);
  for (std::size_t i = 0; i < num_points; ++i) mesh.points[i] = Vec3(xyz.values[3 * i], xyz.values[3 * i + 1], xyz.values[3 * i + 2]);
  std::size_t begin = 0, other_cells = 0;
  std::vector<std::size_t> cell_tet(num_cells, SIZE_MAX);
  for (std::size_t c = 0; c < num_cells; ++c) {
    const std::size_t end = static_cast<std::size_t>(offsets[c]);
    if (end < begin || end > connectivity.size()) throw InputError(path, fmt::format("cell {} has offsets out of range", c));
    if (types[c] == 10 && end - begin == 4) {
      Tet t;
      for (int k = 0; k < 4; ++k) {
        const double v = connectivity[begin + k];
        if (!(v >= 0 && v < static_cast<double>(num_points))) throw InputError(path, fmt::format("cell {} names point {} of {}", c, v, num_points));
        t[k] = static_cast<Index>(v);
      }
      if (signed_volume6(mesh.points[t[0]], mesh.points[t[1]], mesh.points[t[2]], mesh.points[t[3]]) < 0) std::swap(t[2], t[3]);
      cell_tet[c] = mesh.tets.size();
      mesh.tets.push_back(t);
    } else if (types[c] == 5 || types[c] == 1 || types[c] == 3) {
      ++other_cells;  // vertices, lines and triangles (a boundary some writers add) carry no volume
    } else {
      throw InputError(path, fmt::format("cell {} is of VTK type {}; only tetrahedra (10) are simulated", c, types[c]));
    }
    begin = end;
  }
  if (mesh.tets.empty()) throw InputError(path, "has no tetrahedra");
  mesh.tet_region.assign(mesh.tets.size(), 0);
  if (cell_data_at != std::string::npos) {
    for (std::size_t at = text.find("<DataArray", cell_data_at); at != std::string::npos && at < text.find("</CellData>", cell_data_at);
         at = text.find("<DataArray", next)) {
      DataArray a = read_data_array(text, at, header64, path, &next);
      if (a.name() != "part") continue;
      if (a.values.size() != num_cells) throw InputError(path, "cell array 'part' disagrees with NumberOfCells");
      for (std::size_t c = 0; c < num_cells; ++c)
        if (cell_tet[c] != SIZE_MAX) {
          if (!(a.values[c] >= 0 && a.values[c] < 1e6)) throw InputError(path, fmt::format("cell {} has part {}", c, a.values[c]));
          mesh.tet_region[cell_tet[c]] = static_cast<Index>(a.values[c]);
        }
      if (a.attributes.count("simready_part_names")) mesh.region_names = unescape_names(a.attributes["simready_part_names"]);
    }
  }
  const std::size_t regions = num_regions(mesh);
  for (std::size_t r = mesh.region_names.size(); r < regions; ++r) mesh.region_names.push_back(fmt::format("part{}", r));
  compute_boundary(mesh);
  return mesh;
}

}  // namespace simready::tet
