#include "presight/robot/taught_positions.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "presight/geometry/rotation.h"
#include "presight/robot/tool.h"
#include "presight/util/text.h"

namespace presight::robot {
namespace {

// How far q and pose of one line may disagree.
constexpr double kAgreementMetres = 0.5e-3;
constexpr double kAgreementDegrees = 0.05;

constexpr std::string_view kFields[] = {"q", "pose", "config", "tool"};

std::string Quote(std::string_view token) {
  return "'" + std::string(token) + "'";
}

bool IsField(std::string_view token) {
  return std::find(std::begin(kFields), std::end(kFields), token) != std::end(kFields);
}

std::string FieldList() {
  std::string list;
  for (std::string_view field : kFields) list += (list.empty() ? "" : ", ") + std::string(field);
  return list;
}

std::string PositionList(const std::vector<TaughtPosition>& positions) {
  std::string list;
  for (const TaughtPosition& p : positions) list += (list.empty() ? "" : ", ") + p.name;
  return list.empty() ? "none" : list;
}

// Formats a number, writing 0 for values that would print as -0.
std::string Number(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  if (std::abs(value) * scale < 0.5) value = 0.0;
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

std::string FormatLine(const TaughtPosition& p, std::size_t name_width) {
  std::string line = p.name;
  if (line.size() < name_width) line.append(name_width - line.size(), ' ');
  if (p.q) {
    line += "  q";
    for (int i = 0; i < kNumJoints; ++i) line += " " + Number(RadToDeg((*p.q)[i]), 4);
  }
  if (p.base_from_tool) {
    const Eigen::Vector3d& t = p.base_from_tool->translation();
    const Eigen::Vector3d rpy = RollPitchYawFromRotation(p.base_from_tool->rotation());
    line += "  pose";
    for (int i = 0; i < 3; ++i) line += " " + Number(t[i], 5);
    for (int i = 0; i < 3; ++i) line += " " + Number(RadToDeg(rpy[i]), 4);
  }
  if (p.config) line += "  config " + p.config->ToString();
  line += "  tool " + p.tool;
  return line;
}

constexpr const char* kHeader =
    "# presight taught positions\n"
    "#\n"
    "# One position per line: a name, then fields (a keyword and its values) in any order:\n"
    "#   q Q1 Q2 Q3 Q4 Q5 Q6          joint angles [deg]\n"
    "#   pose X Y Z ROLL PITCH YAW    the tool frame in frame 0 (at the shoulder, z up): position [m],\n"
    "#                                roll-pitch-yaw [deg] with R = Rz(yaw) Ry(pitch) Rx(roll)\n"
    "#   config CFG                   arm configuration: arm l|r, elbow u|d, wrist n|f (e.g. run)\n"
    "#   tool TOOL                    the tool whose TCP the pose is: none, gripper, gator_grip, torch\n"
    "# A line needs q or pose. Without pose it follows from q; without q it follows from the pose by\n"
    "# inverse kinematics in config (then required); with both they must agree (0.5 mm, 0.05 deg), so\n"
    "# edit both or delete one. tool defaults to none. Names: a letter or '_', then letters, digits,\n"
    "# '_' or '-'; each name once. '#' starts a comment.\n";

Status CheckNewPosition(const TaughtPosition& position) {
  if (!IsPositionName(position.name)) {
    return Error(ErrorCode::kInvalidArgument,
                 Quote(position.name) + " is not a position name (a letter or '_', then letters, digits, '_' or '-')");
  }
  if (!position.q && !position.base_from_tool) {
    return Error(ErrorCode::kInvalidArgument, "position " + Quote(position.name) + " has neither q nor pose");
  }
  return OkStatus();
}

}  // namespace

bool IsPositionName(std::string_view name) {
  if (name.empty() || !(std::isalpha(static_cast<unsigned char>(name[0])) || name[0] == '_')) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------------------
// TaughtPositions

const TaughtPosition* TaughtPositions::Find(std::string_view name) const {
  for (const TaughtPosition& p : positions_) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

Result<TaughtPosition> TaughtPositions::Get(std::string_view name) const {
  if (const TaughtPosition* p = Find(name)) return *p;
  return Error(ErrorCode::kNotFound, "no position " + Quote(name) +
                                         (source_name_.empty() ? "" : " in " + source_name_) +
                                         " (positions: " + PositionList(positions_) + ")");
}

std::string TaughtPositions::Where(const TaughtPosition& position) const {
  if (position.line > 0 && !source_name_.empty()) return source_name_ + ":" + std::to_string(position.line);
  return "position " + Quote(position.name);
}

Status TaughtPositions::Add(TaughtPosition position) {
  PRESIGHT_TRY(CheckNewPosition(position));
  if (const TaughtPosition* existing = Find(position.name)) {
    return Error(ErrorCode::kRefused, "position " + Quote(position.name) + " exists already" +
                                          (existing->line > 0 ? " (line " + std::to_string(existing->line) + ")" : ""));
  }
  positions_.push_back(std::move(position));
  return OkStatus();
}

Status TaughtPositions::Replace(TaughtPosition position) {
  PRESIGHT_TRY(CheckNewPosition(position));
  for (TaughtPosition& p : positions_) {
    if (p.name == position.name) {
      p = std::move(position);
      return OkStatus();
    }
  }
  positions_.push_back(std::move(position));
  return OkStatus();
}

Status TaughtPositions::Remove(std::string_view name) {
  const auto it = std::find_if(positions_.begin(), positions_.end(), [&](const auto& p) { return p.name == name; });
  if (it == positions_.end()) return Get(name).error();
  positions_.erase(it);
  return OkStatus();
}

Status TaughtPositions::Rename(std::string_view from, std::string_view to) {
  const auto it = std::find_if(positions_.begin(), positions_.end(), [&](const auto& p) { return p.name == from; });
  if (it == positions_.end()) return Get(from).error();
  if (!IsPositionName(to)) {
    return Error(ErrorCode::kInvalidArgument,
                 Quote(to) + " is not a position name (a letter or '_', then letters, digits, '_' or '-')");
  }
  if (from == to) return OkStatus();
  if (Find(to) != nullptr) return Error(ErrorCode::kRefused, "position " + Quote(to) + " exists already");
  it->name = std::string(to);
  return OkStatus();
}

NamedPositions TaughtPositions::ToNamedPositions() const {
  NamedPositions named;
  for (const TaughtPosition& p : positions_) {
    if (p.q) named[p.name] = *p.q;
  }
  return named;
}

// ---------------------------------------------------------------------------------------------------------
// Parsing

Result<TaughtPositions> ParsePositionsText(std::string_view text, std::string source_name) {
  TaughtPositions out(source_name);
  std::map<std::string, int, std::less<>> first_line;
  std::size_t pos = 0;
  int line_number = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    if (const std::size_t hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    const std::vector<std::string_view> tokens = SplitWhitespace(line);
    if (tokens.empty()) {
      if (end == text.size()) break;
      continue;
    }
    const std::string where = source_name + ":" + std::to_string(line_number);
    auto fail = [&](const std::string& message) { return Error(ErrorCode::kParse, where + ": " + message); };

    TaughtPosition p;
    p.line = line_number;
    p.name = std::string(tokens[0]);
    if (!IsPositionName(p.name)) {
      return fail(Quote(p.name) + " is not a position name (a letter or '_', then letters, digits, '_' or '-')");
    }
    if (const auto it = first_line.find(p.name); it != first_line.end()) {
      return fail("duplicate position " + Quote(p.name) + " (first on line " + std::to_string(it->second) + ")");
    }
    bool have_tool = false;
    std::size_t i = 1;
    while (i < tokens.size()) {
      const std::string_view field = tokens[i++];
      if (!IsField(field)) return fail("unknown field " + Quote(field) + " (fields: " + FieldList() + ")");
      const bool repeated = (field == "q" && p.q) || (field == "pose" && p.base_from_tool) ||
                            (field == "config" && p.config) || (field == "tool" && have_tool);
      if (repeated) return fail("field " + Quote(field) + " given twice");
      if (field == "q" || field == "pose") {
        double values[kNumJoints];
        int count = 0;
        while (count < kNumJoints && i < tokens.size() && !IsField(tokens[i])) {
          const std::optional<double> v = ParseFiniteDouble(tokens[i]);
          if (!v) return fail(Quote(tokens[i]) + " is not a number (in " + Quote(field) + ")");
          values[count++] = *v;
          ++i;
        }
        if (count < kNumJoints) {
          return fail(Quote(field) + " needs 6 numbers, got " + std::to_string(count));
        }
        if (field == "q") {
          JointVector q;
          for (int k = 0; k < kNumJoints; ++k) q[k] = DegToRad(values[k]);
          p.q = q;
        } else {
          p.base_from_tool =
              Rigid3(RotationFromRollPitchYaw(DegToRad(values[3]), DegToRad(values[4]), DegToRad(values[5])),
                     Eigen::Vector3d(values[0], values[1], values[2]));
        }
        continue;
      }
      if (i >= tokens.size() || IsField(tokens[i])) return fail(Quote(field) + " needs a value");
      const std::string_view value = tokens[i++];
      if (field == "config") {
        Result<ArmConfig> config = ArmConfig::Parse(value);
        if (!config.ok()) return fail("config: " + config.error().message());
        p.config = *config;
      } else {
        Result<Tool> tool = FindTool(value);
        if (!tool.ok()) return fail("tool: " + tool.error().message());
        p.tool = std::string(value);
        have_tool = true;
      }
    }
    if (!p.q && !p.base_from_tool) return fail("position " + Quote(p.name) + " needs q or pose");
    if (!p.q && !p.config) {
      return fail("position " + Quote(p.name) + ": a pose without q needs config (e.g. config run)");
    }
    first_line.emplace(p.name, line_number);
    PRESIGHT_TRY(out.Add(std::move(p)));
    if (end == text.size()) break;
  }
  return out;
}

Result<TaughtPositions> ResolvePositions(const TaughtPositions& positions, const Puma560& robot) {
  TaughtPositions out(positions.source_name());
  std::map<std::string, Puma560, std::less<>> robots;  // the model with each tool, built once
  for (const TaughtPosition& given : positions.positions()) {
    TaughtPosition p = given;
    const std::string where = positions.Where(p) + ": position " + Quote(p.name);
    auto fail = [&](const Error& error) { return Error(error.code(), where + ": " + error.message()); };
    auto it = robots.find(p.tool);
    if (it == robots.end()) {
      Result<Tool> tool = FindTool(p.tool);
      if (!tool.ok()) return fail(tool.error());
      Puma560 with_tool = robot;
      if (const Status set = with_tool.SetTool(*tool); !set.ok()) return fail(set.error());
      it = robots.emplace(p.tool, std::move(with_tool)).first;
    }
    const Puma560& model = it->second;
    if (p.q) {
      if (const Status within = model.CheckJointLimits(*p.q); !within.ok()) return fail(within.error());
      const ArmConfig of_q = model.ConfigurationOf(*p.q);
      if (p.config && !(*p.config == of_q)) {
        return Error(ErrorCode::kInvalidArgument, where + ": config " + p.config->ToString() +
                                                      " does not match the configuration of its joint angles (" +
                                                      of_q.ToString() + ")");
      }
      p.config = of_q;
      const Rigid3 from_q = model.BaseFromTool(*p.q);
      if (p.base_from_tool) {
        const double metres = TranslationDistance(from_q, *p.base_from_tool);
        const double degrees = RadToDeg(RotationDistance(from_q, *p.base_from_tool));
        if (metres > kAgreementMetres || degrees > kAgreementDegrees) {
          char buffer[160];
          std::snprintf(buffer, sizeof(buffer),
                        ": its joint angles put the tool %.2f mm and %.2f deg from its pose (at most %.1f mm and "
                        "%.2f deg); edit both, or delete one of them",
                        metres * 1e3, degrees, kAgreementMetres * 1e3, kAgreementDegrees);
          return Error(ErrorCode::kInvalidArgument, where + buffer);
        }
      } else {
        p.base_from_tool = from_q;
      }
    } else {
      Result<JointVector> q =
          model.InverseKinematics(*p.base_from_tool * model.flange_from_tool().Inverse(), *p.config);
      if (!q.ok()) return fail(q.error());
      p.q = *q;
    }
    PRESIGHT_TRY(out.Add(std::move(p)));
  }
  return out;
}

Result<TaughtPositions> LoadPositionsFile(const std::string& path, const Puma560& robot) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error(ErrorCode::kNotFound, "cannot read the positions file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error(ErrorCode::kIo, "error reading the positions file '" + path + "'");
  PRESIGHT_ASSIGN_OR_RETURN(const TaughtPositions parsed, ParsePositionsText(text.str(), path));
  return ResolvePositions(parsed, robot);
}

// ---------------------------------------------------------------------------------------------------------
// Writing

std::string FormatPositionsFile(const TaughtPositions& positions, std::string_view preamble) {
  std::size_t width = 0;
  for (const TaughtPosition& p : positions.positions()) width = std::max(width, p.name.size());
  std::string text = kHeader;
  if (!preamble.empty()) {
    text += "#\n";
    text += preamble;
    if (text.back() != '\n') text += "\n";
  }
  text += "\n";
  for (const TaughtPosition& p : positions.positions()) text += FormatLine(p, width) + "\n";
  return text;
}

Status SavePositionsFile(const TaughtPositions& positions, const std::string& path) {
  return WriteFileAtomically(path, FormatPositionsFile(positions));
}

}  // namespace presight::robot
