// Writers. Every write is atomic: the data goes to a temporary file in the target folder, which is
// renamed over the target only once it is complete, so a failure never leaves a partial file.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <functional>
#include <ostream>
#include <string>

namespace simready::io {

/// Writes through \p fill into a temporary file beside \p path, then renames it to \p path.
/// \throw InputError when the folder is not writable; rethrows whatever \p fill throws, after
///        removing the temporary file.
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& fill);

/// OBJ with one `g` per part, `usemtl` per material run, the source's `mtllib` lines, per-corner
/// `vt`, and positions at full double precision (17 significant digits round-trip exactly).
void write_obj(const Mesh& mesh, const std::string& path);
void write_obj(const Mesh& mesh, std::ostream& out);

/// Binary little-endian PLY: vertex x/y/z as double, face vertex_indices, and a per-face
/// `texcoord` list (MeshLab's convention) when the mesh has UVs, so seams survive.
void write_ply(const Mesh& mesh, const std::string& path);

}  // namespace simready::io
