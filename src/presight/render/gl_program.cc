#include "presight/render/gl_program.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <array>
#include <string>
#include <utility>

namespace presight::render {
namespace {

std::string ShaderLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return log.c_str();
}

std::string ProgramLog(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetProgramInfoLog(program, length, nullptr, log.data());
  return log.c_str();
}

Result<GLuint> Compile(GLenum stage, std::string_view name, std::string_view prelude, std::string_view source) {
  const GLuint shader = glCreateShader(stage);
  const std::array<const GLchar*, 2> texts = {prelude.data(), source.data()};
  const std::array<GLint, 2> lengths = {static_cast<GLint>(prelude.size()), static_cast<GLint>(source.size())};
  glShaderSource(shader, 2, texts.data(), lengths.data());
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = ShaderLog(shader);
    glDeleteShader(shader);
    return Error(ErrorCode::kInternal, "compiling the " +
                                           std::string(stage == GL_VERTEX_SHADER ? "vertex" : "fragment") +
                                           " shader of '" + std::string(name) + "': " + log);
  }
  return shader;
}

}  // namespace

GlProgram::~GlProgram() {
  if (id_ != 0) glDeleteProgram(id_);
}

GlProgram::GlProgram(GlProgram&& other) noexcept : id_(std::exchange(other.id_, 0)) {}

GlProgram& GlProgram::operator=(GlProgram&& other) noexcept {
  if (this != &other) {
    if (id_ != 0) glDeleteProgram(id_);
    id_ = std::exchange(other.id_, 0);
  }
  return *this;
}

Result<GlProgram> GlProgram::Build(std::string_view name, std::string_view prelude, std::string_view vertex_source,
                                   std::string_view fragment_source) {
  PRESIGHT_ASSIGN_OR_RETURN(const GLuint vertex, Compile(GL_VERTEX_SHADER, name, prelude, vertex_source));
  auto fragment = Compile(GL_FRAGMENT_SHADER, name, prelude, fragment_source);
  if (!fragment.ok()) {
    glDeleteShader(vertex);
    return fragment.error();
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, vertex);
  glAttachShader(program, *fragment);
  glLinkProgram(program);
  glDetachShader(program, vertex);
  glDetachShader(program, *fragment);
  glDeleteShader(vertex);
  glDeleteShader(*fragment);
  GLint ok = GL_FALSE;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = ProgramLog(program);
    glDeleteProgram(program);
    return Error(ErrorCode::kInternal, "linking the shader program '" + std::string(name) + "': " + log);
  }
  GlProgram result;
  result.id_ = program;
  return result;
}

int GlProgram::Uniform(const char* name) const {
  return glGetUniformLocation(id_, name);
}

}  // namespace presight::render
