// Readers for the formats artists' models arrive in. Every reader fills the same Mesh: shared
// points, per-corner UVs where the format has them, a part per group/object/node and a material
// per face. Every failure is an InputError naming the file, the line where there is one, and the
// problem; a reader never returns a partly read mesh.
#pragma once

#include "simready/mesh/mesh.hpp"

#include <string>
#include <vector>

namespace simready::io {

/// Things a reader noticed that are not errors (unsupported OBJ statements, skipped glTF
/// primitives); the CLI prints them on stderr.
using Warnings = std::vector<std::string>;

/// Reads OBJ, glTF/GLB, PLY, STL or OFF, chosen by the file extension (case-insensitive).
/// \throw InputError for an unknown extension, an unreadable file or malformed content,
///        NaN/Inf coordinates, out-of-range indices, truncated binary data or a mesh without faces.
Mesh read_mesh(const std::string& path, Warnings* warnings = nullptr);

/// Wavefront OBJ: v/vt/vn, negative (relative) indices, `\` line continuations, n-gons,
/// g/o (parts), usemtl/mtllib (materials). Normals are validated and dropped: every stage
/// recomputes them from the geometry it produces.
Mesh read_obj(const std::string& path, Warnings* warnings = nullptr);
/// Same, from text in memory; \p name is used in error messages and \p source_dir for mtllib.
Mesh read_obj_text(const std::string& text, const std::string& name, const std::string& source_dir = "",
                   Warnings* warnings = nullptr);

/// glTF 2.0 (.gltf with external or embedded buffers) and GLB, through tinygltf: every triangle
/// primitive of every node of the default scene (all scenes when none is default), node
/// transforms applied, TEXCOORD_0 (flipped to OBJ's v-up convention), part = node or mesh name.
Mesh read_gltf(const std::string& path, Warnings* warnings = nullptr);

/// PLY, ascii and binary (little and big endian): vertex x/y/z, per-vertex u/v (s/t,
/// texture_u/texture_v) or per-face `texcoord` lists, face `vertex_indices`/`vertex_index`.
Mesh read_ply(const std::string& path, Warnings* warnings = nullptr);

/// STL, ascii and binary (detected from content and size). STL has no shared vertices, so
/// coincident corner positions are merged exactly into shared points.
Mesh read_stl(const std::string& path, Warnings* warnings = nullptr);

/// OFF (also COFF/NOFF/CNOFF headers), comments with #, polygon faces.
Mesh read_off(const std::string& path, Warnings* warnings = nullptr);

/// Reads a whole file into memory. \throw InputError when it cannot be opened or read.
std::string read_file_bytes(const std::string& path);

/// Lowercased extension without the dot ("obj", "glb"), empty when there is none.
std::string lowercase_extension(const std::string& path);

}  // namespace simready::io
