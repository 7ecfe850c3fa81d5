// glTF 2.0 / GLB reader on top of tinygltf, which parses the JSON and loads the buffers; the
// accessor decoding is ours so that every offset, stride and index is checked against the buffer
// it points into before a byte is read (tinygltf validates only part of that).
#include "simready/error.hpp"
#include "simready/io/read_mesh.hpp"

#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace simready::io {
namespace {

/// Texture pixels are not needed to read geometry; skipping the decode saves time and memory and
/// keeps an undecodable image from failing the whole model.
bool skip_image_decoding(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                         void*) {
  return true;
}

/// An accessor's elements as doubles, `components` per element, normalized integers mapped to [0,1]/[-1,1].
struct AccessorValues {
  std::size_t count = 0;
  int components = 0;
  std::vector<double> values;
};

double read_component(const unsigned char* p, int component_type, bool normalized) {
  // glTF buffers are little-endian by definition.
  std::uint32_t bits = 0;
  const int size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(component_type));
  for (int i = 0; i < size; ++i) bits |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const double v = static_cast<std::int8_t>(bits);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
      const double v = static_cast<std::uint8_t>(bits);
      return normalized ? v / 255.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      const double v = static_cast<std::int16_t>(bits);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      const double v = static_cast<std::uint16_t>(bits);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      const double v = bits;
      return normalized ? v / 4294967295.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      const double v = static_cast<std::int32_t>(bits);
      return normalized ? std::max(v / 2147483647.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return f;
    }
    default: return 0.0;
  }
}

Eigen::Matrix4d local_transform(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) return Eigen::Map<const Eigen::Matrix4d>(node.matrix.data());  // column-major, like Eigen
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4)
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

class GltfConverter {
 public:
  GltfConverter(const std::string& path, const tinygltf::Model& model, Warnings* warnings)
      : path_(path), model_(model), warnings_(warnings) {
    mesh_.source_dir = std::filesystem::path(path).parent_path().string();
    for (const tinygltf::Buffer& b : model.buffers) total_buffer_bytes_ += b.data.size();
  }

  Mesh convert() {
    for (const std::string& ext : model_.extensionsRequired)
      if (ext == "KHR_draco_mesh_compression" || ext == "EXT_meshopt_compression")
        fail("the model requires the unsupported glTF extension " + ext);

    if (model_.nodes.empty()) {
      // No node hierarchy at all: read every mesh untransformed.
      for (std::size_t m = 0; m < model_.meshes.size(); ++m)
        add_mesh(static_cast<int>(m), Eigen::Matrix4d::Identity(), part_for_node(-1, static_cast<int>(m)));
    } else {
      for (const std::vector<int>& roots : scene_roots()) traverse(roots);
    }
    if (mesh_.num_faces() == 0) fail("no faces");
    return std::move(mesh_);
  }

 private:
  /// Root nodes of the default scene, else of every scene, else every node nobody lists as a child.
  std::vector<std::vector<int>> scene_roots() const {
    const auto& scenes = model_.scenes;
    if (model_.defaultScene >= 0 && static_cast<std::size_t>(model_.defaultScene) < scenes.size())
      return {scenes[static_cast<std::size_t>(model_.defaultScene)].nodes};
    std::vector<std::vector<int>> result;
    for (const tinygltf::Scene& scene : scenes) result.push_back(scene.nodes);
    if (!result.empty()) return result;
    std::vector<char> is_child(model_.nodes.size(), 0);
    for (const tinygltf::Node& node : model_.nodes)
      for (int child : node.children)
        if (child >= 0 && static_cast<std::size_t>(child) < is_child.size()) is_child[child] = 1;
    std::vector<int> roots;
    for (std::size_t i = 0; i < model_.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back(static_cast<int>(i));
    return {roots};
  }

  /// Depth-first over the node trees with an explicit stack: a deep hostile hierarchy cannot
  /// overflow the call stack, and a node reached twice (a cycle or shared child) is an error.
  void traverse(const std::vector<int>& roots) {
    std::vector<char> visited(model_.nodes.size(), 0);
    std::vector<std::pair<int, Eigen::Matrix4d>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.emplace_back(*it, Eigen::Matrix4d::Identity());
    while (!stack.empty()) {
      const auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || static_cast<std::size_t>(index) >= model_.nodes.size())
        fail("node index " + std::to_string(index) + " out of range");
      if (visited[index]) fail("node " + std::to_string(index) + " is reached twice (node hierarchies must be trees)");
      visited[index] = 1;
      const tinygltf::Node& node = model_.nodes[index];
      const Eigen::Matrix4d world = parent * local_transform(node);
      if (node.mesh >= 0) add_mesh(node.mesh, world, part_for_node(index, node.mesh));
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.emplace_back(*it, world);
    }
  }

  /// Part named after the node, else its mesh, else "mesh_<i>"; a second node with the same name
  /// (an instanced mesh, say) gets its own suffixed part rather than merging into the first.
  Index part_for_node(int node_index, int mesh_index) {
    std::string base;
    if (node_index >= 0) base = model_.nodes[node_index].name;
    if (base.empty() && mesh_index >= 0 && static_cast<std::size_t>(mesh_index) < model_.meshes.size())
      base = model_.meshes[mesh_index].name;
    if (base.empty()) base = "mesh_" + std::to_string(mesh_index);
    std::string name = base;
    for (int k = 2; used_part_names_.count(name); ++k) name = base + "_" + std::to_string(k);
    used_part_names_.insert(name);
    return mesh_.part_index(name);
  }

  Index material_for(int material) {
    if (material < 0) return kNone;
    if (static_cast<std::size_t>(material) >= model_.materials.size())
      fail("material index " + std::to_string(material) + " out of range");
    const std::string& name = model_.materials[material].name;
    return mesh_.material_index(name.empty() ? "material_" + std::to_string(material) : name);
  }

  void add_mesh(int mesh_index, const Eigen::Matrix4d& transform, Index part) {
    if (mesh_index < 0 || static_cast<std::size_t>(mesh_index) >= model_.meshes.size())
      fail("mesh index " + std::to_string(mesh_index) + " out of range");
    const tinygltf::Mesh& gltf_mesh = model_.meshes[mesh_index];
    for (std::size_t p = 0; p < gltf_mesh.primitives.size(); ++p)
      add_primitive(gltf_mesh.primitives[p], mesh_index, static_cast<int>(p), transform, part);
  }

  void add_primitive(const tinygltf::Primitive& primitive, int mesh_index, int primitive_index,
                     const Eigen::Matrix4d& transform, Index part) {
    const std::string where = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(primitive_index);
    const int mode = primitive.mode < 0 ? TINYGLTF_MODE_TRIANGLES : primitive.mode;
    if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
      warn(where + ": mode " + std::to_string(mode) + " (points or lines) skipped");
      return;
    }
    if (primitive.extensions.count("KHR_draco_mesh_compression"))
      fail(where + ": Draco-compressed primitives are not supported");
    const auto position = primitive.attributes.find("POSITION");
    if (position == primitive.attributes.end()) {
      warn(where + ": no POSITION attribute, skipped");
      return;
    }
    const AccessorValues positions = read_accessor(position->second, TINYGLTF_TYPE_VEC3, where + " POSITION");
    const std::size_t vertex_count = positions.count;
    if (mesh_.points.size() + vertex_count >= kNone) fail(where + ": too many vertices for 32-bit indices");

    AccessorValues uvs;
    if (const auto texcoord = primitive.attributes.find("TEXCOORD_0"); texcoord != primitive.attributes.end()) {
      uvs = read_accessor(texcoord->second, TINYGLTF_TYPE_VEC2, where + " TEXCOORD_0");
      if (uvs.count != vertex_count)
        fail(where + ": TEXCOORD_0 has " + std::to_string(uvs.count) + " elements, POSITION has " +
             std::to_string(vertex_count));
    }

    std::vector<Index> indices;
    if (primitive.indices >= 0) {
      const tinygltf::Accessor& accessor = accessor_at(primitive.indices, where + " indices");
      if (accessor.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          accessor.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          accessor.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(where + ": indices must be unsigned byte, short or int");
      const AccessorValues values = read_accessor(primitive.indices, TINYGLTF_TYPE_SCALAR, where + " indices");
      indices.reserve(values.count);
      for (double v : values.values) {
        if (v >= static_cast<double>(vertex_count))
          fail(where + ": vertex index " + std::to_string(static_cast<std::uint64_t>(v)) + " out of range (" +
               std::to_string(vertex_count) + " vertices)");
        indices.push_back(static_cast<Index>(v));
      }
    } else {
      indices.resize(vertex_count);
      for (std::size_t i = 0; i < vertex_count; ++i) indices[i] = static_cast<Index>(i);
    }

    // Points and UVs of this primitive are appended; its corners refer to them by offset.
    const Index point_base = static_cast<Index>(mesh_.points.size());
    const Index uv_base = static_cast<Index>(mesh_.uvs.size());
    for (std::size_t i = 0; i < vertex_count; ++i) {
      const Eigen::Vector4d p(positions.values[3 * i], positions.values[3 * i + 1], positions.values[3 * i + 2], 1.0);
      const Vec3 world = (transform * p).head<3>();
      if (!world.allFinite()) fail(where + ": vertex " + std::to_string(i) + " position is NaN or infinite");
      mesh_.points.push_back(world);
    }
    const bool has_uv = uvs.count > 0;
    for (std::size_t i = 0; has_uv && i < vertex_count; ++i) {
      // glTF's UV origin is top-left; OBJ's (and ours) bottom-left.
      const Vec2 uv(uvs.values[2 * i], 1.0 - uvs.values[2 * i + 1]);
      if (!uv.allFinite()) fail(where + ": vertex " + std::to_string(i) + " texture coordinate is NaN or infinite");
      mesh_.uvs.push_back(uv);
    }

    const Index material = material_for(primitive.material);
    // A mirroring transform turns the faces inside out; swapping two corners restores the winding.
    const bool mirrored = transform.topLeftCorner<3, 3>().determinant() < 0;
    auto emit = [&](Index a, Index b, Index c) {
      if (mirrored) std::swap(b, c);
      const Index points[3] = {point_base + a, point_base + b, point_base + c};
      const Index uv_indices[3] = {uv_base + a, uv_base + b, uv_base + c};
      mesh_.add_face(points, has_uv ? uv_indices : nullptr, 3, part, material);
    };
    const std::size_t n = indices.size();
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (n % 3 != 0) warn(where + ": " + std::to_string(n % 3) + " trailing indices do not form a triangle");
      for (std::size_t i = 0; i + 2 < n; i += 3) emit(indices[i], indices[i + 1], indices[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (std::size_t i = 0; i + 2 < n; ++i) {
        const Index a = indices[i], b = indices[i + 1 + i % 2], c = indices[i + 2 - i % 2];
        // Repeated indices join separate strips; they are not triangles of the surface.
        if (a == b || b == c || a == c) continue;
        emit(a, b, c);
      }
    } else {
      for (std::size_t i = 0; i + 2 < n; ++i) emit(indices[i + 1], indices[i + 2], indices[0]);
    }
  }

  const tinygltf::Accessor& accessor_at(int index, const std::string& what) const {
    if (index < 0 || static_cast<std::size_t>(index) >= model_.accessors.size())
      fail(what + ": accessor index " + std::to_string(index) + " out of range");
    return model_.accessors[index];
  }

  /// Checks that [offset, offset + length) lies inside buffer view \p view_index and that the
  /// view lies inside its buffer; returns the first byte.
  const unsigned char* view_bytes(int view_index, std::uint64_t offset, std::uint64_t length,
                                  const std::string& what) const {
    if (view_index < 0 || static_cast<std::size_t>(view_index) >= model_.bufferViews.size())
      fail(what + ": buffer view index " + std::to_string(view_index) + " out of range");
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    if (view.buffer < 0 || static_cast<std::size_t>(view.buffer) >= model_.buffers.size())
      fail(what + ": buffer index " + std::to_string(view.buffer) + " out of range");
    const std::vector<unsigned char>& data = model_.buffers[view.buffer].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
      fail(what + ": buffer view " + std::to_string(view_index) + " (bytes " + std::to_string(view.byteOffset) + "+" +
           std::to_string(view.byteLength) + ") exceeds its buffer of " + std::to_string(data.size()) + " bytes");
    if (offset > view.byteLength || length > view.byteLength - offset)
      fail(what + ": accessor data (bytes " + std::to_string(offset) + "+" + std::to_string(length) +
           ") exceeds buffer view " + std::to_string(view_index) + " of " + std::to_string(view.byteLength) + " bytes");
    return data.data() + view.byteOffset + offset;
  }

  AccessorValues read_accessor(int index, int expected_type, const std::string& what) const {
    const tinygltf::Accessor& accessor = accessor_at(index, what);
    if (accessor.type != expected_type) fail(what + ": accessor " + std::to_string(index) + " has the wrong element type");
    const int component_size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(accessor.componentType));
    const int components = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(accessor.type));
    if (component_size <= 0 || components <= 0 || accessor.componentType == TINYGLTF_COMPONENT_TYPE_DOUBLE)
      fail(what + ": accessor " + std::to_string(index) + " has an invalid component type");
    const std::uint64_t element_size = static_cast<std::uint64_t>(component_size) * components;
    const std::uint64_t count = accessor.count;

    AccessorValues result;
    result.count = count;
    result.components = components;
    if (accessor.bufferView >= 0) {
      if (static_cast<std::size_t>(accessor.bufferView) >= model_.bufferViews.size())
        fail(what + ": buffer view index " + std::to_string(accessor.bufferView) + " out of range");
      const tinygltf::BufferView& view = model_.bufferViews[accessor.bufferView];
      const std::uint64_t stride = view.byteStride ? view.byteStride : element_size;
      if (stride < element_size) fail(what + ": byteStride " + std::to_string(stride) + " is smaller than an element");
      // Bytes spanned: the last element starts (count-1)*stride after the first. Divide before
      // multiplying so a hostile count cannot overflow the check.
      if (count > 0 && count - 1 > (UINT64_MAX - element_size) / stride) fail(what + ": accessor count too large");
      const std::uint64_t span = count == 0 ? 0 : (count - 1) * stride + element_size;
      const unsigned char* first = view_bytes(accessor.bufferView, accessor.byteOffset, span, what);
      result.values.resize(count * components);
      for (std::uint64_t i = 0; i < count; ++i)
        for (int c = 0; c < components; ++c)
          result.values[i * components + c] =
              read_component(first + i * stride + c * component_size, accessor.componentType, accessor.normalized);
    } else {
      // No buffer view: zeros, normally overwritten by sparse values. Bound the size by the data
      // the file actually carries so an absurd count cannot allocate absurd memory.
      if (!accessor.sparse.isSparse) fail(what + ": accessor " + std::to_string(index) + " has no data");
      if (count > std::max<std::uint64_t>(total_buffer_bytes_, 1u << 20))
        fail(what + ": accessor count " + std::to_string(count) + " is not backed by the file's buffers");
      result.values.assign(count * components, 0.0);
    }

    if (accessor.sparse.isSparse) apply_sparse(accessor, result, what);
    return result;
  }

  /// Sparse accessors replace listed elements of the base data (tinygltf leaves this to us).
  void apply_sparse(const tinygltf::Accessor& accessor, AccessorValues& result, const std::string& what) const {
    const auto& sparse = accessor.sparse;
    if (sparse.count < 0) fail(what + ": negative sparse count");
    const auto n = static_cast<std::uint64_t>(sparse.count);
    const int index_type = sparse.indices.componentType;
    const int index_size = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(index_type));
    if (index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        index_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      fail(what + ": sparse indices must be unsigned byte, short or int");
    const std::uint64_t component_size =
        tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(accessor.componentType));
    const std::uint64_t element_size = component_size * result.components;
    if (sparse.indices.byteOffset < 0 || sparse.values.byteOffset < 0) fail(what + ": negative sparse byte offset");
    if (n > UINT32_MAX) fail(what + ": sparse count too large");
    const unsigned char* index_bytes =
        view_bytes(sparse.indices.bufferView, static_cast<std::uint64_t>(sparse.indices.byteOffset), n * index_size, what);
    const unsigned char* value_bytes =
        view_bytes(sparse.values.bufferView, static_cast<std::uint64_t>(sparse.values.byteOffset), n * element_size, what);
    for (std::uint64_t k = 0; k < n; ++k) {
      const auto target = static_cast<std::uint64_t>(read_component(index_bytes + k * index_size, index_type, false));
      if (target >= result.count)
        fail(what + ": sparse index " + std::to_string(target) + " out of range (" + std::to_string(result.count) +
             " elements)");
      for (int c = 0; c < result.components; ++c)
        result.values[target * result.components + c] =
            read_component(value_bytes + k * element_size + c * component_size, accessor.componentType, accessor.normalized);
    }
  }

  void warn(const std::string& message) {
    if (warnings_) warnings_->push_back(path_ + ": " + message);
  }

  [[noreturn]] void fail(const std::string& problem) const { throw InputError(path_, problem); }

  const std::string& path_;
  const tinygltf::Model& model_;
  Warnings* warnings_;
  Mesh mesh_;
  std::set<std::string> used_part_names_;
  std::uint64_t total_buffer_bytes_ = 0;
};

/// tinygltf joins messages with newlines; trim the last one so messages end cleanly.
std::string trimmed(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' ')) text.pop_back();
  return text;
}

}  // namespace

Mesh read_gltf(const std::string& path, Warnings* warnings) {
  // tinygltf reports a missing file only as a generic load failure; say it plainly instead.
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError(path, std::string("cannot open file: ") + std::strerror(errno));
  char head[4] = {};
  file.read(head, 4);
  const std::string ext = lowercase_extension(path);
  // The extension decides; the GLB magic only for files named otherwise.
  const bool binary = ext == "glb" || (ext != "gltf" && std::string(head, 4) == "glTF");

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&skip_image_decoding, nullptr);
  tinygltf::Model model;
  std::string error, warning;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &error, &warning, path)
                         : loader.LoadASCIIFromFile(&model, &error, &warning, path);
  if (warnings && !trimmed(warning).empty()) {
    std::istringstream lines(warning);
    for (std::string line; std::getline(lines, line);)
      if (!line.empty()) warnings->push_back(path + ": glTF: " + line);
  }
  if (!ok) throw InputError(path, "cannot load glTF: " + (trimmed(error).empty() ? std::string("unknown error") : trimmed(error)));
  return GltfConverter(path, model, warnings).convert();
}

}  // namespace simready::io
