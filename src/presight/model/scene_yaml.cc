// Scene::LoadFile and Scene::LoadString: the YAML scene format of docs/scene-format.md.
#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <utility>

#include "presight/geometry/rotation.h"
#include "presight/image/colour.h"
#include "presight/image/image_io.h"
#include "presight/model/procedural_texture.h"
#include "presight/model/scene.h"
#include "presight/util/config.h"
#include "presight/util/text.h"

namespace presight::model {
namespace {

constexpr int kRobotLinkParts = robot::kNumJoints + 1;

bool IsRobotFrame(std::string_view name) {
  if (name == "robot.base" || name == "robot.flange" || name == "robot.tool") return true;
  return name.size() == 11 && name.starts_with("robot.link") && name[10] >= '1' && name[10] <= '6';
}

Result<Eigen::Vector3d> Vector3Or(const ConfigNode& node, std::string_view key, const Eigen::Vector3d& fallback) {
  if (!node.Has(key)) return fallback;
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, node.GetDoubleList(key, 3));
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Result<Eigen::Vector3f> ColourOr(const ConfigNode& node, std::string_view key, const Eigen::Vector3f& fallback) {
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Vector3d v, Vector3Or(node, key, fallback.cast<double>()));
  return Eigen::Vector3f(v.cast<float>());
}

// A pose map {xyz: [m], rpy: [deg]}; the identity when the key is absent.
Result<Rigid3> PoseOr(const ConfigNode& parent, std::string_view key) {
  if (!parent.Has(key)) return Rigid3();
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode node, parent.Child(key));
  PRESIGHT_TRY(node.CheckKeys({"xyz", "rpy"}));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Vector3d xyz, Vector3Or(node, "xyz", Eigen::Vector3d::Zero()));
  PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Vector3d rpy, Vector3Or(node, "rpy", Eigen::Vector3d::Zero()));
  return Rigid3(RotationFromRollPitchYaw(DegToRad(rpy.x()), DegToRad(rpy.y()), DegToRad(rpy.z())), xyz);
}

Result<double> PositiveOr(const ConfigNode& node, std::string_view key, double fallback) {
  PRESIGHT_ASSIGN_OR_RETURN(const double value, node.GetDoubleOr(key, fallback));
  if (!(value > 0.0)) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child(key));
    return child.ErrorHere(StringPrintf("must be positive, got %g", value));
  }
  return value;
}

Result<double> Positive(const ConfigNode& node, std::string_view key) {
  if (!node.Has(key)) return node.ErrorHere("missing key '" + std::string(key) + "'", ErrorCode::kNotFound);
  return PositiveOr(node, key, 1.0);
}

Result<int> IntInRange(const ConfigNode& node, std::string_view key, int fallback, int min, int max) {
  PRESIGHT_ASSIGN_OR_RETURN(const long long value, node.GetIntOr(key, fallback));
  if (value < min || value > max) {
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child(key));
    return child.ErrorHere(StringPrintf("must be within %d..%d, got %lld", min, max, value));
  }
  return static_cast<int>(value);
}

// Keys of a part, by shape.
Status CheckPartKeys(const ConfigNode& node, std::string_view shape) {
  if (shape == "box") return node.CheckKeys({"name", "id", "shape", "material", "pose", "uv_fit", "size"});
  if (shape == "cylinder") {
    return node.CheckKeys(
        {"name", "id", "shape", "material", "pose", "uv_fit", "radius", "length", "segments", "caps"});
  }
  if (shape == "sphere")
    return node.CheckKeys({"name", "id", "shape", "material", "pose", "uv_fit", "radius", "segments"});
  if (shape == "plane")
    return node.CheckKeys({"name", "id", "shape", "material", "pose", "uv_fit", "size", "divisions"});
  if (shape == "torus_section") {
    return node.CheckKeys(
        {"name", "id", "shape", "material", "pose", "uv_fit", "bend_radius", "pipe_radius", "angle", "segments"});
  }
  if (shape == "quadric") {
    return node.CheckKeys(
        {"name", "id", "shape", "material", "pose", "uv_fit", "matrix", "coefficients", "size", "divisions"});
  }
  return node.CheckKeys({"name", "id", "shape", "material", "pose", "uv_fit", "file", "scale"});
}

// Stretches the texture coordinates of `mesh` over [0, 1] x [0, 1], the image's top row (t = 0) at the
// largest v (upright on a part whose +y is up).
void FitUvs(TriangleMesh& mesh) {
  if (mesh.uvs.empty()) return;
  Eigen::Vector2f lo = mesh.uvs.front(), hi = mesh.uvs.front();
  for (const Eigen::Vector2f& uv : mesh.uvs) {
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  const Eigen::Vector2f span = (hi - lo).cwiseMax(1e-12f);
  for (Eigen::Vector2f& uv : mesh.uvs) {
    uv = Eigen::Vector2f((uv.x() - lo.x()) / span.x(), (hi.y() - uv.y()) / span.y());
  }
}

class Loader {
 public:
  Loader(std::string origin, std::filesystem::path base_dir)
      : origin_(std::move(origin)), base_dir_(std::move(base_dir)) {}

  Result<Scene> Load(const ConfigNode& root) {
    if (!root.IsMap()) return root.ErrorHere("a scene file must be a map", ErrorCode::kParse);
    PRESIGHT_TRY(root.CheckKeys(
        {"name", "description", "materials", "objects", "lights", "cameras", "lasers", "robot", "script"}));
    PRESIGHT_ASSIGN_OR_RETURN(scene_.name, root.GetStringOr("name", std::filesystem::path(origin_).stem().string()));
    PRESIGHT_ASSIGN_OR_RETURN(scene_.description, root.GetStringOr("description", ""));
    PRESIGHT_TRY(ForEach(root, "materials", [this](const ConfigNode& n) { return ReadMaterial(n); }));
    PRESIGHT_TRY(ForEach(root, "objects", [this](const ConfigNode& n) { return ReadObject(n); }));
    if (root.Has("robot")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode node, root.Child("robot"));
      PRESIGHT_TRY(ReadRobot(node));
    }
    PRESIGHT_TRY(CheckObjectParents());
    PRESIGHT_TRY(ForEach(root, "lights", [this](const ConfigNode& n) { return ReadLight(n); }));
    PRESIGHT_TRY(ForEach(root, "cameras", [this](const ConfigNode& n) { return ReadCamera(n); }));
    PRESIGHT_TRY(ForEach(root, "lasers", [this](const ConfigNode& n) { return ReadLaser(n); }));
    PRESIGHT_TRY(ForEach(root, "script", [this](const ConfigNode& n) { return ReadChange(n); }));
    std::stable_sort(scene_.script.begin(), scene_.script.end(),
                     [](const ScriptedChange& a, const ScriptedChange& b) { return a.time < b.time; });
    PRESIGHT_TRY(AssignIds());
    if (const Status valid = scene_.Validate(); !valid.ok()) return valid.error().WithContext(origin_);
    return std::move(scene_);
  }

 private:
  template <typename F>
  Status ForEach(const ConfigNode& root, std::string_view key, F read) {
    if (!root.Has(key)) return OkStatus();
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode list, root.Child(key));
    PRESIGHT_ASSIGN_OR_RETURN(const std::vector<ConfigNode> elements, list.Elements());
    for (const ConfigNode& element : elements) {
      if (!element.IsMap()) return element.ErrorHere("expected a map");
      PRESIGHT_TRY(read(element));
    }
    return OkStatus();
  }

  Result<std::string> Name(const ConfigNode& node, std::set<std::string>& used, std::string_view what) {
    PRESIGHT_ASSIGN_OR_RETURN(std::string name, node.GetString("name"));
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("name"));
    if (name.empty()) return child.ErrorHere("a " + std::string(what) + " name must not be empty");
    if (!used.insert(name).second) return child.ErrorHere("two " + std::string(what) + "s are named '" + name + "'");
    return name;
  }

  // --- Materials and textures.
  Status ReadMaterial(const ConfigNode& node) {
    PRESIGHT_TRY(
        node.CheckKeys({"name", "albedo", "albedo_srgb", "texture", "uv_scale", "specular", "shininess", "emission"}));
    Material m;
    PRESIGHT_ASSIGN_OR_RETURN(m.name, Name(node, material_names_, "material"));
    if (node.Has("albedo") && node.Has("albedo_srgb")) {
      return node.ErrorHere("give either 'albedo' (linear) or 'albedo_srgb', not both");
    }
    if (node.Has("albedo_srgb")) {
      PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Vector3f srgb, ColourOr(node, "albedo_srgb", m.albedo));
      for (int i = 0; i < 3; ++i) m.albedo[i] = SrgbToLinear(srgb[i]);
      PRESIGHT_TRY(CheckUnitRange(node, "albedo_srgb", srgb));
    } else {
      PRESIGHT_ASSIGN_OR_RETURN(m.albedo, ColourOr(node, "albedo", m.albedo));
      PRESIGHT_TRY(CheckUnitRange(node, "albedo", m.albedo));
    }
    PRESIGHT_ASSIGN_OR_RETURN(const double uv_scale, node.GetDoubleOr("uv_scale", 1.0));
    PRESIGHT_ASSIGN_OR_RETURN(const double specular, node.GetDoubleOr("specular", 0.0));
    PRESIGHT_ASSIGN_OR_RETURN(const double shininess, node.GetDoubleOr("shininess", 1.0));
    if (specular < 0.0) return node.ErrorHere("key 'specular' must be >= 0");
    if (!(shininess > 0.0)) return node.ErrorHere("key 'shininess' must be positive");
    m.uv_scale = static_cast<float>(uv_scale);
    m.specular = static_cast<float>(specular);
    m.shininess = static_cast<float>(shininess);
    PRESIGHT_ASSIGN_OR_RETURN(m.emission, ColourOr(node, "emission", m.emission));
    if ((m.emission.array() < 0.0f).any()) return node.ErrorHere("key 'emission' must be >= 0");
    if (node.Has("texture")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode texture, node.Child("texture"));
      PRESIGHT_ASSIGN_OR_RETURN(m.texture, ReadTexture(texture));
    }
    scene_.materials.push_back(std::move(m));
    return OkStatus();
  }

  Status CheckUnitRange(const ConfigNode& node, std::string_view key, const Eigen::Vector3f& v) {
    if ((v.array() < 0.0f).any() || (v.array() > 1.0f).any()) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child(key));
      return child.ErrorHere("each component must lie in [0, 1]");
    }
    return OkStatus();
  }

  Result<int> ReadTexture(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys({"file", "procedural", "seed", "size", "height", "colour", "squares", "border"}));
    if (node.Has("file") == node.Has("procedural"))
      return node.ErrorHere("a texture needs one of 'file' or 'procedural'");
    Texture texture;
    std::string key;
    if (node.Has("file")) {
      PRESIGHT_ASSIGN_OR_RETURN(const std::string file, node.GetString("file"));
      PRESIGHT_TRY(node.CheckKeys({"file"}));
      const std::filesystem::path path = base_dir_ / file;
      key = "file:" + path.string();
      if (const auto it = textures_.find(key); it != textures_.end()) return it->second;
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("file"));
      Result<Image> image = ReadImage(path.string());
      if (!image.ok()) return child.ErrorHere(image.error().message(), image.error().code());
      if (image->format() == PixelFormat::kGrey8) {
        PRESIGHT_ASSIGN_OR_RETURN(Image rgb, image->ToRgb());
        image = std::move(rgb);
      }
      if (image->format() != PixelFormat::kRgb8) {
        return child.ErrorHere("texture '" + path.string() + "' must be an 8-bit grey or colour image");
      }
      texture.name = file;
      texture.image = *image;
    } else {
      PRESIGHT_ASSIGN_OR_RETURN(const std::string pattern_name, node.GetString("procedural"));
      ProceduralTextureOptions options;
      Result<ProceduralPattern> pattern = ParseProceduralPattern(pattern_name);
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode pattern_node, node.Child("procedural"));
      if (!pattern.ok()) return pattern_node.ErrorHere(pattern.error().message());
      options.pattern = *pattern;
      PRESIGHT_ASSIGN_OR_RETURN(const long long seed, node.GetIntOr("seed", 1));
      options.seed = static_cast<std::uint64_t>(seed);
      PRESIGHT_ASSIGN_OR_RETURN(options.width, IntInRange(node, "size", 512, 8, 4096));
      PRESIGHT_ASSIGN_OR_RETURN(options.height, IntInRange(node, "height", options.width, 8, 4096));
      PRESIGHT_ASSIGN_OR_RETURN(options.colour, ColourOr(node, "colour", options.colour));
      if (node.Has("colour")) PRESIGHT_TRY(CheckUnitRange(node, "colour", options.colour));
      if (node.Has("squares")) {
        PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> squares, node.GetDoubleList("squares", 2));
        options.squares_x = static_cast<int>(squares[0]);
        options.squares_y = static_cast<int>(squares[1]);
      }
      PRESIGHT_ASSIGN_OR_RETURN(options.border, node.GetDoubleOr("border", 0.0));
      Result<Image> image = MakeProceduralTexture(options);
      if (!image.ok()) return node.ErrorHere(image.error().message());
      texture.name = StringPrintf("%s_%llu_%dx%d", pattern_name.c_str(), static_cast<unsigned long long>(seed),
                                  options.width, options.height);
      key = "procedural:" + texture.name +
            StringPrintf(":%g:%g:%g:%d:%d:%g", options.colour.x(), options.colour.y(), options.colour.z(),
                         options.squares_x, options.squares_y, options.border);
      if (const auto it = textures_.find(key); it != textures_.end()) return it->second;
      texture.image = *image;
    }
    texture.mean_linear = MeanLinearColour(texture.image);
    const int index = static_cast<int>(scene_.textures.size());
    scene_.textures.push_back(std::move(texture));
    textures_.emplace(key, index);
    return index;
  }

  // --- Objects.
  Status ReadObject(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys({"name", "id", "parent", "pose", "articulation", "parts", "known", "properties"}));
    SceneObject object;
    PRESIGHT_ASSIGN_OR_RETURN(object.name, Name(node, object_names_, "object"));
    if (object.name == "robot" || IsRobotFrame(object.name) || object.name.starts_with("marks/")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("name"));
      return child.ErrorHere("the name '" + object.name + "' is reserved");
    }
    PRESIGHT_ASSIGN_OR_RETURN(object.object_id, ReadId(node, object_ids_));
    PRESIGHT_ASSIGN_OR_RETURN(object.parent, node.GetStringOr("parent", ""));
    PRESIGHT_ASSIGN_OR_RETURN(object.parent_from_object, PoseOr(node, "pose"));
    PRESIGHT_ASSIGN_OR_RETURN(object.known, node.GetBoolOr("known", true));
    if (node.Has("properties")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode properties, node.Child("properties"));
      if (!properties.IsMap()) return properties.ErrorHere("expected a map of numbers");
      for (const std::string& key : properties.Keys()) {
        PRESIGHT_ASSIGN_OR_RETURN(object.properties[key], properties.GetDouble(key));
      }
    }
    if (node.Has("articulation")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode articulation, node.Child("articulation"));
      PRESIGHT_ASSIGN_OR_RETURN(object.articulation, ReadArticulation(articulation, object.name));
    }
    if (node.Has("parts")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode parts, node.Child("parts"));
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<ConfigNode> elements, parts.Elements());
      std::set<std::string> part_names;
      for (std::size_t i = 0; i < elements.size(); ++i) {
        if (!elements[i].IsMap()) return elements[i].ErrorHere("expected a map");
        PRESIGHT_ASSIGN_OR_RETURN(Part part, ReadPart(elements[i], static_cast<int>(i)));
        if (!part_names.insert(part.name).second)
          return elements[i].ErrorHere("two parts are named '" + part.name + "'");
        object.parts.push_back(std::move(part));
      }
    }
    object_nodes_.push_back(node);
    scene_.objects.push_back(std::move(object));
    return OkStatus();
  }

  // An explicit id (>= 1, unused), or 0 to be assigned later.
  Result<int> ReadId(const ConfigNode& node, std::set<int>& used) {
    if (!node.Has("id")) return 0;
    PRESIGHT_ASSIGN_OR_RETURN(const int id, IntInRange(node, "id", 1, 1, 1 << 30));
    if (!used.insert(id).second) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("id"));
      return child.ErrorHere(StringPrintf("id %d is used twice", id));
    }
    return id;
  }

  Result<Articulation> ReadArticulation(const ConfigNode& node, const std::string& object_name) {
    Articulation a;
    PRESIGHT_ASSIGN_OR_RETURN(const std::string type, node.GetString("type"));
    if (type == "fixed") {
      PRESIGHT_TRY(node.CheckKeys({"type"}));
      return a;
    }
    if (type == "revolute" || type == "prismatic") {
      PRESIGHT_TRY(node.CheckKeys({"type", "variable", "axis", "initial", "min", "max"}));
      const bool revolute = type == "revolute";
      a.kind = revolute ? Articulation::Kind::kRevolute : Articulation::Kind::kPrismatic;
      PRESIGHT_ASSIGN_OR_RETURN(a.variable,
                                node.GetStringOr("variable", object_name + (revolute ? ".angle" : ".position")));
      PRESIGHT_ASSIGN_OR_RETURN(const Eigen::Vector3d axis, Vector3Or(node, "axis", Eigen::Vector3d::UnitZ()));
      if (!(axis.norm() > 1e-9)) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("axis"));
        return child.ErrorHere("the axis must not be zero");
      }
      a.axis = axis.normalized();
      const double unit = revolute ? DegToRad(1.0) : 1.0;  // degrees in the file
      PRESIGHT_ASSIGN_OR_RETURN(const double initial, node.GetDoubleOr("initial", 0.0));
      PRESIGHT_ASSIGN_OR_RETURN(const double min, node.GetDoubleOr("min", -1e300));
      PRESIGHT_ASSIGN_OR_RETURN(const double max, node.GetDoubleOr("max", 1e300));
      a.initial = initial * unit;
      a.min = node.Has("min") ? min * unit : min;
      a.max = node.Has("max") ? max * unit : max;
      if (!(a.min <= a.initial && a.initial <= a.max)) return node.ErrorHere("needs min <= initial <= max");
      variable_kinds_[a.variable] = a.kind;
      return a;
    }
    if (type == "discrete") {
      PRESIGHT_TRY(node.CheckKeys({"type", "variable", "states"}));
      a.kind = Articulation::Kind::kDiscrete;
      PRESIGHT_ASSIGN_OR_RETURN(a.variable, node.GetStringOr("variable", object_name + ".state"));
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode states, node.Child("states"));
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<ConfigNode> elements, states.Elements());
      if (elements.empty()) return states.ErrorHere("a discrete articulation needs at least one state");
      std::set<std::string> names;
      for (const ConfigNode& s : elements) {
        PRESIGHT_TRY(s.CheckKeys({"name", "pose", "visible"}));
        DiscreteState state;
        PRESIGHT_ASSIGN_OR_RETURN(state.name, Name(s, names, "state"));
        PRESIGHT_ASSIGN_OR_RETURN(state.offset, PoseOr(s, "pose"));
        PRESIGHT_ASSIGN_OR_RETURN(state.visible, s.GetBoolOr("visible", true));
        a.states.push_back(std::move(state));
      }
      variable_kinds_[a.variable] = a.kind;
      discrete_states_[a.variable] = names;
      return a;
    }
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("type"));
    return child.ErrorHere("unknown articulation '" + type + "' (articulations: fixed, revolute, prismatic, discrete)");
  }

  Result<Part> ReadPart(const ConfigNode& node, int index) {
    Part part;
    PRESIGHT_ASSIGN_OR_RETURN(const std::string shape, node.GetString("shape"));
    static const std::set<std::string> kShapes = {"box",           "cylinder", "sphere", "plane",
                                                  "torus_section", "quadric",  "mesh"};
    if (!kShapes.contains(shape)) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("shape"));
      return child.ErrorHere("unknown shape '" + shape +
                             "' (shapes: box, cylinder, sphere, plane, torus_section, quadric, mesh)");
    }
    PRESIGHT_TRY(CheckPartKeys(node, shape));
    PRESIGHT_ASSIGN_OR_RETURN(part.name, node.GetStringOr("name", StringPrintf("part%d", index)));
    PRESIGHT_ASSIGN_OR_RETURN(part.part_id, ReadId(node, part_ids_));
    PRESIGHT_ASSIGN_OR_RETURN(part.object_from_part, PoseOr(node, "pose"));
    PRESIGHT_ASSIGN_OR_RETURN(part.material, ReadMaterialRef(node, "material"));
    PRESIGHT_ASSIGN_OR_RETURN(const bool uv_fit, node.GetBoolOr("uv_fit", false));
    if (shape == "mesh") {
      PRESIGHT_ASSIGN_OR_RETURN(const std::string file, node.GetString("file"));
      PRESIGHT_ASSIGN_OR_RETURN(const double scale, PositiveOr(node, "scale", 1.0));
      const std::filesystem::path path = base_dir_ / file;
      const std::string key = StringPrintf("%s|%.17g|%d", path.string().c_str(), scale, uv_fit ? 1 : 0);
      if (const auto it = meshes_.find(key); it != meshes_.end()) {
        part.mesh = it->second;
        return part;
      }
      Result<TriangleMesh> mesh = LoadMesh(path, scale);
      if (!mesh.ok()) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("file"));
        return child.ErrorHere(mesh.error().message(), mesh.error().code());
      }
      if (uv_fit) FitUvs(*mesh);
      part.mesh = std::make_shared<const TriangleMesh>(std::move(*mesh));
      meshes_.emplace(key, part.mesh);
      return part;
    }
    TriangleMesh mesh;
    if (shape == "box") {
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> size, node.GetDoubleList("size", 3));
      if (std::any_of(size.begin(), size.end(), [](double s) { return !(s > 0.0); })) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("size"));
        return child.ErrorHere("box sizes must be positive");
      }
      mesh = MakeBox(Eigen::Vector3d(size[0], size[1], size[2]));
    } else if (shape == "cylinder") {
      PRESIGHT_ASSIGN_OR_RETURN(const double radius, Positive(node, "radius"));
      PRESIGHT_ASSIGN_OR_RETURN(const double length, Positive(node, "length"));
      PRESIGHT_ASSIGN_OR_RETURN(const int segments, IntInRange(node, "segments", 48, 3, 4096));
      PRESIGHT_ASSIGN_OR_RETURN(const bool caps, node.GetBoolOr("caps", true));
      mesh = MakeCylinder(radius, length, segments, caps);
    } else if (shape == "sphere") {
      PRESIGHT_ASSIGN_OR_RETURN(const double radius, Positive(node, "radius"));
      PRESIGHT_ASSIGN_OR_RETURN(const int segments, IntInRange(node, "segments", 48, 3, 4096));
      mesh = MakeSphere(radius, segments);
    } else if (shape == "plane") {
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> size, node.GetDoubleList("size", 2));
      if (!(size[0] > 0.0 && size[1] > 0.0)) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("size"));
        return child.ErrorHere("plane sizes must be positive");
      }
      PRESIGHT_ASSIGN_OR_RETURN(const auto divisions, Divisions(node, 1));
      mesh = MakePlane(size[0], size[1], divisions.first, divisions.second);
    } else if (shape == "torus_section") {
      PRESIGHT_ASSIGN_OR_RETURN(const double bend, Positive(node, "bend_radius"));
      PRESIGHT_ASSIGN_OR_RETURN(const double pipe, Positive(node, "pipe_radius"));
      PRESIGHT_ASSIGN_OR_RETURN(const double angle, Positive(node, "angle"));
      if (angle > 360.0) return node.ErrorHere("key 'angle' must be at most 360 degrees");
      PRESIGHT_ASSIGN_OR_RETURN(const auto segments, Divisions(node, 32, "segments", 24));
      mesh = MakeTorusSection(bend, pipe, DegToRad(angle), segments.first, segments.second);
    } else {  // quadric
      Eigen::Matrix4d q;
      if (node.Has("matrix") == node.Has("coefficients")) {
        return node.ErrorHere("a quadric needs one of 'matrix' (16 numbers) or 'coefficients' (a..j)");
      }
      if (node.Has("matrix")) {
        PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> m, node.GetDoubleList("matrix", 16));
        for (int i = 0; i < 16; ++i) q(i / 4, i % 4) = m[i];
        if (!q.isApprox(q.transpose(), 1e-9)) {
          PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("matrix"));
          return child.ErrorHere("the quadric matrix must be symmetric");
        }
      } else {
        PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> c, node.GetDoubleList("coefficients", 10));
        // a b c d / b e f g / c f h i / d g i j
        q << c[0], c[1], c[2], c[3], c[1], c[4], c[5], c[6], c[2], c[5], c[7], c[8], c[3], c[6], c[8], c[9];
      }
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> size, node.GetDoubleList("size", 2));
      PRESIGHT_ASSIGN_OR_RETURN(const int divisions, IntInRange(node, "divisions", 32, 1, 1024));
      Result<TriangleMesh> patch = MakeQuadricPatch(q, size[0], size[1], divisions);
      if (!patch.ok()) return node.ErrorHere(patch.error().message(), patch.error().code());
      mesh = std::move(*patch);
    }
    if (uv_fit) FitUvs(mesh);
    part.mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
    return part;
  }

  // A pair of counts [a, b] (or one count for both), each >= 1.
  Result<std::pair<int, int>> Divisions(const ConfigNode& node, int fallback, std::string_view key = "divisions",
                                        int fallback_b = -1) {
    if (fallback_b < 0) fallback_b = fallback;
    if (!node.Has(key)) return std::pair<int, int>(fallback, fallback_b);
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child(key));
    PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> v, child.AsDoubleList(2));
    if (v[0] < 1 || v[1] < 1 || v[0] > 4096 || v[1] > 4096 || v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])) {
      return child.ErrorHere("expected two whole numbers within 1..4096");
    }
    return std::pair<int, int>(static_cast<int>(v[0]), static_cast<int>(v[1]));
  }

  Result<int> ReadMaterialRef(const ConfigNode& node, std::string_view key) {
    PRESIGHT_ASSIGN_OR_RETURN(const std::string name, node.GetString(key));
    const int index = scene_.FindMaterial(name);
    if (index < 0) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child(key));
      std::string known;
      for (const Material& m : scene_.materials) known += (known.empty() ? "" : ", ") + m.name;
      return child.ErrorHere("unknown material '" + name + "' (materials: " + (known.empty() ? "none" : known) + ")",
                             ErrorCode::kNotFound);
    }
    return index;
  }

  // Parents exist and the object tree has no cycle; errors point at the object's 'parent' key.
  Status CheckObjectParents() {
    std::map<std::string, int, std::less<>> index;
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) index.emplace(scene_.objects[i].name, static_cast<int>(i));
    for (std::size_t i = 0; i < scene_.objects.size(); ++i) {
      const SceneObject& object = scene_.objects[i];
      PRESIGHT_TRY(CheckParent(object_nodes_[i], object.parent));
      std::vector<std::string> chain = {object.name};
      std::string parent = object.parent;
      while (!parent.empty() && index.contains(parent)) {
        chain.push_back(parent);
        if (parent == object.name) {
          std::string path;
          for (const std::string& name : chain) path += (path.empty() ? "" : " -> ") + name;
          PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, object_nodes_[i].Child("parent"));
          return child.ErrorHere("the parents form a cycle: " + path);
        }
        if (chain.size() > scene_.objects.size() + 1) break;  // a cycle not through this object
        parent = scene_.objects[index.at(parent)].parent;
      }
    }
    return OkStatus();
  }

  Status CheckParent(const ConfigNode& node, const std::string& parent) {
    if (parent.empty() || scene_.FindObject(parent) >= 0) return OkStatus();
    if (IsRobotFrame(parent) && scene_.robot.present) return OkStatus();
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("parent"));
    return child.ErrorHere("unknown parent '" + parent + "'" +
                               (IsRobotFrame(parent) ? " (the scene has no robot)" : " (not an object or robot frame)"),
                           ErrorCode::kNotFound);
  }

  // --- Robot, lights, cameras, lasers.
  Status ReadRobot(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys(
        {"parent", "pose", "initial_q", "material", "id", "part_id_base", "pedestal", "pedestal_height"}));
    RobotInstance& r = scene_.robot;
    r.present = true;
    PRESIGHT_ASSIGN_OR_RETURN(r.parent, node.GetStringOr("parent", ""));
    if (IsRobotFrame(r.parent)) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("parent"));
      return child.ErrorHere("the robot cannot hang from its own frames");
    }
    PRESIGHT_ASSIGN_OR_RETURN(r.parent_from_base, PoseOr(node, "pose"));
    if (node.Has("initial_q")) {
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> q, node.GetDoubleList("initial_q", robot::kNumJoints));
      for (int i = 0; i < robot::kNumJoints; ++i) r.initial_q[i] = DegToRad(q[i]);
    }
    if (node.Has("material")) {
      PRESIGHT_ASSIGN_OR_RETURN(r.material, ReadMaterialRef(node, "material"));
    } else {
      Material paint;
      paint.name = "robot_paint";
      paint.albedo = Eigen::Vector3f(0.68f, 0.66f, 0.60f);
      paint.specular = 0.15f;
      paint.shininess = 30.0f;
      if (scene_.FindMaterial(paint.name) < 0) scene_.materials.push_back(paint);
      r.material = scene_.FindMaterial(paint.name);
    }
    PRESIGHT_ASSIGN_OR_RETURN(r.object_id, ReadId(node, object_ids_));
    if (node.Has("part_id_base")) {
      PRESIGHT_ASSIGN_OR_RETURN(r.part_id_base, IntInRange(node, "part_id_base", 1, 1, 1 << 30));
      for (int link = 0; link < kRobotLinkParts; ++link) {
        if (!part_ids_.insert(r.part_id_base + link).second) {
          PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("part_id_base"));
          return child.ErrorHere(StringPrintf("part id %d is used twice", r.part_id_base + link));
        }
      }
    }
    PRESIGHT_ASSIGN_OR_RETURN(r.pedestal, node.GetBoolOr("pedestal", true));
    PRESIGHT_ASSIGN_OR_RETURN(r.pedestal_height, PositiveOr(node, "pedestal_height", 0.66));
    return OkStatus();
  }

  Status ReadLight(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys(
        {"name", "type", "parent", "pose", "size", "radiance", "intensity", "spot_inner", "spot_outer", "on"}));
    Light light;
    PRESIGHT_ASSIGN_OR_RETURN(light.name, Name(node, light_names_, "light"));
    PRESIGHT_ASSIGN_OR_RETURN(const std::string type, node.GetStringOr("type", "area"));
    if (type == "area") {
      light.kind = Light::Kind::kArea;
    } else if (type == "point") {
      light.kind = Light::Kind::kPoint;
    } else if (type == "spot") {
      light.kind = Light::Kind::kSpot;
    } else {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("type"));
      return child.ErrorHere("unknown light type '" + type + "' (types: area, point, spot)");
    }
    PRESIGHT_ASSIGN_OR_RETURN(light.parent, node.GetStringOr("parent", ""));
    PRESIGHT_TRY(CheckParent(node, light.parent));
    PRESIGHT_ASSIGN_OR_RETURN(light.parent_from_light, PoseOr(node, "pose"));
    if (node.Has("size")) {
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> size, node.GetDoubleList("size", 2));
      light.size = Eigen::Vector2d(size[0], size[1]);
      if (!(size[0] > 0.0 && size[1] > 0.0)) return node.ErrorHere("key 'size' must be positive");
    }
    PRESIGHT_ASSIGN_OR_RETURN(light.radiance, ColourOr(node, "radiance", light.radiance));
    PRESIGHT_ASSIGN_OR_RETURN(light.intensity, ColourOr(node, "intensity", light.intensity));
    if ((light.radiance.array() < 0.0f).any() || (light.intensity.array() < 0.0f).any()) {
      return node.ErrorHere("radiance and intensity must be >= 0");
    }
    PRESIGHT_ASSIGN_OR_RETURN(const double inner, node.GetDoubleOr("spot_inner", RadToDeg(light.spot_inner)));
    PRESIGHT_ASSIGN_OR_RETURN(const double outer, node.GetDoubleOr("spot_outer", RadToDeg(light.spot_outer)));
    if (!(inner >= 0.0 && inner <= outer && outer <= 180.0)) {
      return node.ErrorHere("needs 0 <= spot_inner <= spot_outer <= 180 degrees");
    }
    light.spot_inner = DegToRad(inner);
    light.spot_outer = DegToRad(outer);
    PRESIGHT_ASSIGN_OR_RETURN(light.on, node.GetBoolOr("on", true));
    scene_.lights.push_back(std::move(light));
    return OkStatus();
  }

  Status ReadCamera(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys({"name", "parent", "pose", "intrinsics", "distortion", "effects"}));
    CameraSpec camera;
    PRESIGHT_ASSIGN_OR_RETURN(camera.name, Name(node, camera_names_, "camera"));
    PRESIGHT_ASSIGN_OR_RETURN(camera.parent, node.GetStringOr("parent", ""));
    PRESIGHT_TRY(CheckParent(node, camera.parent));
    PRESIGHT_ASSIGN_OR_RETURN(camera.parent_from_camera, PoseOr(node, "pose"));
    PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode k, node.Child("intrinsics"));
    PRESIGHT_TRY(k.CheckKeys({"fx", "fy", "cx", "cy", "width", "height"}));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.width, IntInRange(k, "width", 0, 1, 1 << 16));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.height, IntInRange(k, "height", 0, 1, 1 << 16));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.fx, Positive(k, "fx"));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.fy, Positive(k, "fy"));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.cx, k.GetDoubleOr("cx", 0.5 * (camera.model.width - 1)));
    PRESIGHT_ASSIGN_OR_RETURN(camera.model.cy, k.GetDoubleOr("cy", 0.5 * (camera.model.height - 1)));
    if (node.Has("distortion")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("distortion"));
      PRESIGHT_ASSIGN_OR_RETURN(const std::vector<double> d, child.AsDoubleList());
      Result<Distortion> distortion = Distortion::FromCoefficients(d);
      if (!distortion.ok()) return child.ErrorHere(distortion.error().message());
      camera.model.distortion = *distortion;
    }
    if (const Status valid = camera.model.Validate(); !valid.ok()) return k.ErrorHere(valid.error().message());
    if (node.Has("effects")) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode e, node.Child("effects"));
      PRESIGHT_TRY(e.CheckKeys({"exposure", "gamma", "noise_sigma", "narrow_band_690nm"}));
      PRESIGHT_ASSIGN_OR_RETURN(camera.effects.exposure, PositiveOr(e, "exposure", 1.0));
      PRESIGHT_ASSIGN_OR_RETURN(camera.effects.gamma, PositiveOr(e, "gamma", 2.2));
      PRESIGHT_ASSIGN_OR_RETURN(camera.effects.noise_sigma, e.GetDoubleOr("noise_sigma", 0.0));
      if (camera.effects.noise_sigma < 0.0) return e.ErrorHere("key 'noise_sigma' must be >= 0");
      PRESIGHT_ASSIGN_OR_RETURN(camera.effects.narrow_band_690nm, e.GetBoolOr("narrow_band_690nm", false));
    }
    scene_.cameras.push_back(std::move(camera));
    return OkStatus();
  }

  Status ReadLaser(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys({"name", "parent", "pose", "fan_angle", "line_width", "power", "on"}));
    LaserSpec laser;
    PRESIGHT_ASSIGN_OR_RETURN(laser.name, Name(node, laser_names_, "laser"));
    if (light_names_.contains(laser.name)) {
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("name"));
      return child.ErrorHere("a light has this name already");
    }
    PRESIGHT_ASSIGN_OR_RETURN(laser.parent, node.GetStringOr("parent", ""));
    PRESIGHT_TRY(CheckParent(node, laser.parent));
    PRESIGHT_ASSIGN_OR_RETURN(laser.parent_from_laser, PoseOr(node, "pose"));
    PRESIGHT_ASSIGN_OR_RETURN(const double fan, PositiveOr(node, "fan_angle", RadToDeg(laser.fan_angle)));
    if (fan >= 180.0) return node.ErrorHere("key 'fan_angle' must be below 180 degrees");
    laser.fan_angle = DegToRad(fan);
    PRESIGHT_ASSIGN_OR_RETURN(laser.line_width, PositiveOr(node, "line_width", laser.line_width));
    PRESIGHT_ASSIGN_OR_RETURN(laser.power, node.GetDoubleOr("power", laser.power));
    if (laser.power < 0.0) return node.ErrorHere("key 'power' must be >= 0");
    PRESIGHT_ASSIGN_OR_RETURN(laser.on, node.GetBoolOr("on", true));
    scene_.lasers.push_back(std::move(laser));
    return OkStatus();
  }

  // --- Script.
  Status ReadChange(const ConfigNode& node) {
    PRESIGHT_TRY(node.CheckKeys({"time", "set", "value", "state", "light", "on", "move", "pose"}));
    ScriptedChange c;
    PRESIGHT_ASSIGN_OR_RETURN(c.time, node.GetDouble("time"));
    const int kinds = static_cast<int>(node.Has("set")) + node.Has("light") + node.Has("move");
    if (kinds != 1) return node.ErrorHere("a script entry needs exactly one of 'set', 'light' or 'move'");
    if (node.Has("set")) {
      PRESIGHT_ASSIGN_OR_RETURN(c.target, node.GetString("set"));
      PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode target, node.Child("set"));
      const auto it = variable_kinds_.find(c.target);
      if (it == variable_kinds_.end())
        return target.ErrorHere("unknown variable '" + c.target + "'", ErrorCode::kNotFound);
      if (it->second == Articulation::Kind::kDiscrete) {
        PRESIGHT_TRY(node.CheckKeys({"time", "set", "state"}));
        c.kind = ScriptedChange::Kind::kSetDiscrete;
        PRESIGHT_ASSIGN_OR_RETURN(c.state, node.GetString("state"));
        if (!discrete_states_[c.target].contains(c.state)) {
          PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("state"));
          return child.ErrorHere("variable '" + c.target + "' has no state '" + c.state + "'");
        }
      } else {
        PRESIGHT_TRY(node.CheckKeys({"time", "set", "value"}));
        c.kind = ScriptedChange::Kind::kSetVariable;
        PRESIGHT_ASSIGN_OR_RETURN(const double value, node.GetDouble("value"));
        c.value = it->second == Articulation::Kind::kRevolute ? DegToRad(value) : value;
      }
    } else if (node.Has("light")) {
      PRESIGHT_TRY(node.CheckKeys({"time", "light", "on"}));
      c.kind = ScriptedChange::Kind::kLight;
      PRESIGHT_ASSIGN_OR_RETURN(c.target, node.GetString("light"));
      if (!light_names_.contains(c.target) && !laser_names_.contains(c.target)) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("light"));
        return child.ErrorHere("unknown light '" + c.target + "'", ErrorCode::kNotFound);
      }
      PRESIGHT_ASSIGN_OR_RETURN(c.on, node.GetBool("on"));
    } else {
      PRESIGHT_TRY(node.CheckKeys({"time", "move", "pose"}));
      c.kind = ScriptedChange::Kind::kMoveObject;
      PRESIGHT_ASSIGN_OR_RETURN(c.target, node.GetString("move"));
      if (scene_.FindObject(c.target) < 0) {
        PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode child, node.Child("move"));
        return child.ErrorHere("unknown object '" + c.target + "'", ErrorCode::kNotFound);
      }
      if (!node.Has("pose")) return node.ErrorHere("missing key 'pose'", ErrorCode::kNotFound);
      PRESIGHT_ASSIGN_OR_RETURN(c.pose, PoseOr(node, "pose"));
    }
    scene_.script.push_back(std::move(c));
    return OkStatus();
  }

  // Object ids in order from 1 and part ids from 1, skipping those given in the file; the robot's
  // object id and its seven part ids after them.
  Status AssignIds() {
    int next_object = 1;
    auto next_free = [](std::set<int>& used, int& next) {
      while (used.contains(next)) ++next;
      used.insert(next);
      return next;
    };
    int next_part = 1;
    for (SceneObject& object : scene_.objects) {
      if (object.object_id == 0) object.object_id = next_free(object_ids_, next_object);
      for (Part& part : object.parts) {
        if (part.part_id == 0) part.part_id = next_free(part_ids_, next_part);
      }
    }
    RobotInstance& r = scene_.robot;
    if (r.present) {
      if (r.object_id == 0) r.object_id = next_free(object_ids_, next_object);
      if (r.part_id_base == 0) {
        int base = part_ids_.empty() ? 1 : *part_ids_.rbegin() + 1;
        r.part_id_base = base;
        for (int link = 0; link < kRobotLinkParts; ++link) part_ids_.insert(base + link);
      }
    }
    return OkStatus();
  }

  std::string origin_;
  std::filesystem::path base_dir_;
  Scene scene_;
  std::set<std::string> material_names_, object_names_, light_names_, camera_names_, laser_names_;
  std::set<int> object_ids_, part_ids_;
  std::map<std::string, int> textures_;
  std::map<std::string, std::shared_ptr<const TriangleMesh>> meshes_;
  std::map<std::string, Articulation::Kind> variable_kinds_;
  std::map<std::string, std::set<std::string>> discrete_states_;
  std::vector<ConfigNode> object_nodes_;
};

}  // namespace

Result<Scene> Scene::LoadFile(const std::filesystem::path& path) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, ConfigNode::LoadFile(path.string()));
  Loader loader(path.string(), path.parent_path());
  return loader.Load(root);
}

Result<Scene> Scene::LoadString(std::string_view yaml, std::string_view origin, const std::filesystem::path& base_dir) {
  PRESIGHT_ASSIGN_OR_RETURN(const ConfigNode root, ConfigNode::LoadString(yaml, std::string(origin)));
  Loader loader(std::string(origin), base_dir);
  return loader.Load(root);
}

}  // namespace presight::model
