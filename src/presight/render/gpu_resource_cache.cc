#include "presight/render/gpu_resource_cache.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <cstddef>

#include "presight/util/status.h"

namespace presight::render {
namespace {

void DeleteMesh(MeshBuffers& buffers) {
  glDeleteVertexArrays(1, &buffers.vertex_array);
  glDeleteBuffers(1, &buffers.vertex_buffer);
  glDeleteBuffers(1, &buffers.index_buffer);
  buffers = MeshBuffers();
}

}  // namespace

void AppendInterleavedVertices(const model::TriangleMesh& mesh, std::vector<float>& into,
                               const std::vector<float>& extra) {
  const std::size_t vertex_count = mesh.positions.size();
  const std::size_t stride = 8 + extra.size();
  const std::size_t start = into.size();
  into.resize(start + vertex_count * stride);
  for (std::size_t i = 0; i < vertex_count; ++i) {
    float* v = into.data() + start + stride * i;
    const Eigen::Vector3f& p = mesh.positions[i];
    const Eigen::Vector3f n = i < mesh.normals.size() ? mesh.normals[i] : Eigen::Vector3f::UnitZ();
    const Eigen::Vector2f uv = i < mesh.uvs.size() ? mesh.uvs[i] : Eigen::Vector2f::Zero();
    v[0] = p.x(), v[1] = p.y(), v[2] = p.z();
    v[3] = n.x(), v[4] = n.y(), v[5] = n.z();
    v[6] = uv.x(), v[7] = uv.y();
    std::copy(extra.begin(), extra.end(), v + 8);
  }
}

unsigned MakeInterleavedVertexArray(unsigned vertex_buffer, unsigned index_buffer, int extra_floats) {
  GLuint array = 0;
  glCreateVertexArrays(1, &array);
  glVertexArrayVertexBuffer(array, 0, vertex_buffer, 0, static_cast<GLsizei>((8 + extra_floats) * sizeof(float)));
  glVertexArrayElementBuffer(array, index_buffer);
  const GLuint offsets[3] = {0, 3 * sizeof(float), 6 * sizeof(float)};
  const GLint sizes[3] = {3, 3, 2};
  for (GLuint attribute = 0; attribute < 3; ++attribute) {
    glEnableVertexArrayAttrib(array, attribute);
    glVertexArrayAttribFormat(array, attribute, sizes[attribute], GL_FLOAT, GL_FALSE, offsets[attribute]);
    glVertexArrayAttribBinding(array, attribute, 0);
  }
  return array;
}

GpuResourceCache::~GpuResourceCache() {
  for (auto& [key, entry] : meshes_) DeleteMesh(entry.buffers);
  for (auto& [key, entry] : textures_) glDeleteTextures(1, &entry.name);
}

const MeshBuffers& GpuResourceCache::Mesh(const std::shared_ptr<const model::TriangleMesh>& mesh) {
  PRESIGHT_CHECK(mesh != nullptr, "GpuResourceCache::Mesh needs a mesh");
  auto found = meshes_.find(mesh.get());
  if (found != meshes_.end()) return found->second.buffers;

  const model::TriangleMesh& m = *mesh;
  scratch_vertices_.clear();
  AppendInterleavedVertices(m, scratch_vertices_);
  static_assert(sizeof(Eigen::Vector3i) == 3 * sizeof(GLuint));

  MeshBuffers buffers;
  glCreateBuffers(1, &buffers.vertex_buffer);
  glNamedBufferStorage(buffers.vertex_buffer, static_cast<GLsizeiptr>(scratch_vertices_.size() * sizeof(float)),
                       scratch_vertices_.empty() ? nullptr : scratch_vertices_.data(), 0);
  glCreateBuffers(1, &buffers.index_buffer);
  glNamedBufferStorage(buffers.index_buffer, static_cast<GLsizeiptr>(m.triangles.size() * sizeof(Eigen::Vector3i)),
                       m.triangles.empty() ? nullptr : m.triangles.data(), 0);
  buffers.index_count = 3 * static_cast<int>(m.triangles.size());
  buffers.vertex_array = MakeInterleavedVertexArray(buffers.vertex_buffer, buffers.index_buffer);
  ++mesh_uploads_;
  return meshes_.emplace(mesh.get(), MeshEntry{mesh, buffers}).first->second.buffers;
}

unsigned GpuResourceCache::Texture(const model::Texture& texture) {
  const cv::Mat pixels = texture.image.mat();
  if (pixels.empty() || (pixels.type() != CV_8UC3 && pixels.type() != CV_8UC1)) return 0;
  auto found = textures_.find(pixels.data);
  if (found != textures_.end() && found->second.pixels.size() == pixels.size() &&
      found->second.pixels.type() == pixels.type()) {
    return found->second.name;
  }
  if (found != textures_.end()) {
    glDeleteTextures(1, &found->second.name);
    textures_.erase(found);
  }
  cv::Mat rgb;
  if (pixels.type() == CV_8UC1) {
    cv::Mat channels[3] = {pixels, pixels, pixels};
    cv::merge(channels, 3, rgb);
  } else {
    rgb = pixels.isContinuous() ? pixels : pixels.clone();
  }
  GLuint name = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &name);
  int levels = 1;
  for (int size = std::max(rgb.cols, rgb.rows); size > 1; size /= 2) ++levels;
  glTextureStorage2D(name, levels, GL_SRGB8_ALPHA8, rgb.cols, rgb.rows);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
  glTextureSubImage2D(name, 0, 0, 0, rgb.cols, rgb.rows, GL_RGB, GL_UNSIGNED_BYTE, rgb.data);
  glGenerateTextureMipmap(name);
  glTextureParameteri(name, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  glTextureParameteri(name, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(name, GL_TEXTURE_WRAP_S, GL_REPEAT);
  glTextureParameteri(name, GL_TEXTURE_WRAP_T, GL_REPEAT);
  ++texture_uploads_;
  textures_.emplace(pixels.data, TextureEntry{pixels, name});
  return name;
}

void GpuResourceCache::ReleaseUnused() {
  for (auto it = meshes_.begin(); it != meshes_.end();) {
    if (it->second.mesh.use_count() == 1) {
      DeleteMesh(it->second.buffers);
      it = meshes_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = textures_.begin(); it != textures_.end();) {
    if (it->second.pixels.u != nullptr && it->second.pixels.u->refcount == 1) {
      glDeleteTextures(1, &it->second.name);
      it = textures_.erase(it);
    } else {
      ++it;
    }
  }
}

GpuResourceCounts GpuResourceCache::counts() const {
  GpuResourceCounts counts;
  counts.mesh_uploads = mesh_uploads_;
  counts.texture_uploads = texture_uploads_;
  counts.cached_meshes = static_cast<int>(meshes_.size());
  counts.cached_textures = static_cast<int>(textures_.size());
  return counts;
}

}  // namespace presight::render
