// GpuResourceCache: the OpenGL buffers of meshes and the textures of materials, made once and reused.
//
// A mesh is uploaded the first time it is drawn, keyed by the address of its TriangleMesh (meshes are
// shared between a scene and its snapshots through std::shared_ptr<const TriangleMesh>, model/mesh.h):
// one interleaved vertex buffer (position, normal, uv: 8 floats per vertex), one index buffer (32-bit)
// and a vertex array object with attribute 0 = position, 1 = normal, 2 = uv. A material texture is
// uploaded once per image (keyed by the address of its pixels) as GL_SRGB8_ALPHA8 with a full mipmap
// chain, so that sampling returns linear reflectance. The cache keeps a reference to every mesh and
// image it holds, so an address cannot be reused by another object while its entry exists; Release
// Unused() drops the entries nothing else refers to any more. Lookups of cached entries do not
// allocate.
//
// A context must be current for every call, including the destructor, which deletes the GL objects.
#pragma once

#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include <opencv2/core.hpp>

#include "presight/model/mesh.h"
#include "presight/model/scene.h"

namespace presight::render {

struct MeshBuffers {
  unsigned vertex_array = 0;   // GLuint
  unsigned vertex_buffer = 0;  // GLuint
  unsigned index_buffer = 0;   // GLuint
  int index_count = 0;         // 3 per triangle
};

struct GpuResourceCounts {
  int64_t mesh_uploads = 0;     // meshes uploaded since creation
  int64_t texture_uploads = 0;  // material textures uploaded since creation
  int cached_meshes = 0;
  int cached_textures = 0;
};

// The cache's vertex layout: `mesh`'s vertices appended to `into`, 8 floats each (position, normal, uv;
// +z and 0 where the mesh has no normals or uvs), each followed by the `extra` floats.
void AppendInterleavedVertices(const model::TriangleMesh& mesh, std::vector<float>& into,
                               const std::vector<float>& extra = {});
// A vertex array reading that layout (with `extra_floats` more per vertex, for the caller's own attributes)
// from `vertex_buffer` at binding 0 (attribute 0 = position, 1 = normal, 2 = uv), with `index_buffer` as
// its elements.
unsigned MakeInterleavedVertexArray(unsigned vertex_buffer, unsigned index_buffer, int extra_floats = 0);

class GpuResourceCache {
 public:
  GpuResourceCache() = default;
  ~GpuResourceCache();
  GpuResourceCache(const GpuResourceCache&) = delete;
  GpuResourceCache& operator=(const GpuResourceCache&) = delete;

  // The buffers of `mesh`, uploading it on first use. Precondition: mesh is not null.
  const MeshBuffers& Mesh(const std::shared_ptr<const model::TriangleMesh>& mesh);
  // The GL texture name of `texture`'s image (kRgb8 or kGrey8, sRGB), uploading it on first use; 0 for
  // an empty image or another pixel format (the material is then drawn with its constant albedo).
  unsigned Texture(const model::Texture& texture);

  // Deletes the entries whose mesh or image nobody else holds any more.
  void ReleaseUnused();

  GpuResourceCounts counts() const;

 private:
  struct MeshEntry {
    std::shared_ptr<const model::TriangleMesh> mesh;
    MeshBuffers buffers;
  };
  struct TextureEntry {
    cv::Mat pixels;  // holds the image alive
    unsigned name = 0;
  };

  std::unordered_map<const model::TriangleMesh*, MeshEntry> meshes_;
  std::unordered_map<const unsigned char*, TextureEntry> textures_;
  std::vector<float> scratch_vertices_;
  int64_t mesh_uploads_ = 0;
  int64_t texture_uploads_ = 0;
};

}  // namespace presight::render
