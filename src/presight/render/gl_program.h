// GlProgram: an OpenGL shader program compiled and linked from GLSL source, owned (move-only).
//
// Compile and link errors come back as kInternal with the driver's log and the program's name, so a
// shader that a driver rejects says why. The header does not include OpenGL: names are plain
// unsigned integers (GLuint) and locations ints (GLint). A context must be current for every call,
// including the destructor.
#pragma once

#include <string>
#include <string_view>

#include "presight/util/status.h"

namespace presight::render {

class GlProgram {
 public:
  GlProgram() = default;
  ~GlProgram();
  GlProgram(GlProgram&& other) noexcept;
  GlProgram& operator=(GlProgram&& other) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;

  // Compiles both stages (each source is used after `prelude`, which must start with a #version line)
  // and links them. `name` appears in error messages.
  static Result<GlProgram> Build(std::string_view name, std::string_view prelude, std::string_view vertex_source,
                                 std::string_view fragment_source);

  unsigned id() const { return id_; }
  // The location of a uniform, -1 when the program has none of that name (or the driver removed it as
  // unused; setting location -1 is a no-op in OpenGL).
  int Uniform(const char* name) const;

 private:
  unsigned id_ = 0;
};

}  // namespace presight::render
