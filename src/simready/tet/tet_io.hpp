// Tet-mesh formats the simulation tools read: VTK XML unstructured grid (.vtu, ParaView, SOFA,
// iMSTK), Gmsh MSH 4.1 (.msh), Medit (.mesh) and TetGen's own .node/.ele/.face. Every region
// (part) keeps its index and name. Writes are atomic: a failure leaves no partial file.
#pragma once

#include "simready/tet/tet_mesh.hpp"

#include <string>
#include <vector>

namespace simready::tet {

/// A named per-point or per-cell array for VTU files (simulation frames: displacement, ...).
struct Field {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< components x count
};

/// The formats by extension: vtu, msh, mesh, node (writes .node, .ele and .face beside each other).
/// \throw InputError for any other extension or an unwritable folder.
void write_tet_mesh(const TetMesh& mesh, const std::string& path);
bool is_tet_mesh_extension(const std::string& path);

/// VTU with base64-encoded binary arrays: points, tets, the cell array "part" (region index; the
/// names are in the `simready_part_names` attribute), the point array "uv" when the mesh has UVs,
/// and \p point_fields / \p cell_fields.
void write_vtu(const TetMesh& mesh, const std::string& path, const std::vector<Field>& point_fields = {},
               const std::vector<Field>& cell_fields = {});
void write_msh(const TetMesh& mesh, const std::string& path);
void write_medit(const TetMesh& mesh, const std::string& path);
void write_tetgen_files(const TetMesh& mesh, const std::string& node_path);

/// Reads a VTU of tetrahedra (ASCII or inline base64 binary, uncompressed, as simready and
/// ParaView's "ascii"/"binary" modes write it). The boundary is recomputed from the tets.
/// \throw InputError naming the file and the problem (not a VTU, compressed or appended data,
///        cells other than tetrahedra, indices out of range).
TetMesh read_vtu(const std::string& path);

/// Triangles of the tets that no other tet shares, oriented outward, with their tet's region.
void compute_boundary(TetMesh& mesh);

/// A ParaView collection (.pvd) of time-stamped frame files, relative to the .pvd's folder.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& frames);

}  // namespace simready::tet
