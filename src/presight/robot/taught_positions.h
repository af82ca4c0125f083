// Taught positions: the named arm positions a teach pendant stores, in a human-editable text file.
//
// The seed's teach pendant stores "end-effector positions and orientations" under names "in an ASCII
// file for later use in the teachpendant, or for use from an ARCL program" (§4.5.3); the disassembly
// program reads its via points from such a file. In presight a taught position holds both what the
// joints were and where the tool was:
//
//   q        the joint angles [rad] (written in degrees)
//   pose     base_from_tool: the tool frame in frame 0, position [m] and roll-pitch-yaw (written in
//            degrees; R = Rz(yaw) Ry(pitch) Rx(roll), geometry/rotation.h)
//   config   the arm configuration of q (arm_config.h)
//   tool     the tool mounted when it was taught (tool.h); the pose is that tool's TCP
//
// File format (one position per line; FormatPositionsFile writes this explanation as a header):
//
//   # comment: '#' starts a comment that runs to the end of the line; blank lines are ignored
//   NAME  [q Q1 Q2 Q3 Q4 Q5 Q6]  [pose X Y Z ROLL PITCH YAW]  [config CFG]  [tool TOOL]
//
// The fields after the name are keywords with their values, in any order, each at most once. A line
// needs q or pose (or both). Without pose, the pose follows from q by forward kinematics; without q, q
// follows from the pose by inverse kinematics in `config` (which is then required); with both, they
// must agree (within 0.5 mm and 0.05 deg), so that a hand edit of one without the other is caught.
// config defaults to the configuration of q; tool defaults to "none" (the bare flange). Names start
// with a letter or '_' and go on with letters, digits, '_' or '-' (so that robot programs can use them,
// program.h); each name appears once.
//
// Errors name the file, the line and the token:
//   vias.txt:12: 'q' needs 6 numbers, got 5
//   vias.txt:7: unknown field 'pos' (fields: q, pose, config, tool)
//   vias.txt:9: duplicate position 'home' (first on line 4)
//   vias.txt:3: position 'bolt1': its joint angles put the tool 3.20 mm and 0.00 deg from its pose
//
// Parsing (ParsePositionsText) checks the syntax; ResolvePositions fills in what a line left out and
// checks what needs the robot model (joint ranges, reach, agreement of q and pose).
//
// Saving is atomic: the text goes to a temporary file in the same folder, is flushed to disk, and
// replaces the file by rename(2); when anything fails, the file keeps its previous contents.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/robot/arm_config.h"
#include "presight/robot/program.h"
#include "presight/robot/puma560.h"
#include "presight/util/file.h"
#include "presight/util/status.h"

namespace presight::robot {

struct TaughtPosition {
  std::string name;
  std::optional<JointVector> q;          // [rad]
  std::optional<Rigid3> base_from_tool;  // [m], frame 0
  std::optional<ArmConfig> config;
  std::string tool = "none";  // the tool whose TCP the pose is
  int line = 0;               // 1-based line in the file it came from (0: not from a file)

  // Whether q, pose and config are all known (after ResolvePositions, or as stored by the pendant).
  bool complete() const { return q.has_value() && base_from_tool.has_value() && config.has_value(); }
};

// Whether `name` is a valid position name (see the essay).
bool IsPositionName(std::string_view name);

// An ordered list of uniquely named positions. Every change that could break uniqueness or a name
// rule is refused with the reason.
class TaughtPositions {
 public:
  TaughtPositions() = default;
  explicit TaughtPositions(std::string source_name) : source_name_(std::move(source_name)) {}

  // The file (or other source) the positions came from, for messages; "" when none.
  const std::string& source_name() const { return source_name_; }
  void set_source_name(std::string name) { source_name_ = std::move(name); }

  const std::vector<TaughtPosition>& positions() const { return positions_; }
  std::size_t size() const { return positions_.size(); }
  bool empty() const { return positions_.empty(); }

  // nullptr when there is no position of that name.
  const TaughtPosition* Find(std::string_view name) const;
  // kNotFound "no position 'x' in vias.txt (positions: a, b, c)".
  Result<TaughtPosition> Get(std::string_view name) const;

  // Appends. kInvalidArgument for a bad name or a position with neither q nor pose; kRefused for a
  // name already present ("position 'home' exists already (line 4)").
  Status Add(TaughtPosition position);
  // Replaces the position of that name, keeping its place in the list; appends when there is none.
  Status Replace(TaughtPosition position);
  // kNotFound when absent.
  Status Remove(std::string_view name);
  // kNotFound when `from` is absent, kRefused when `to` exists, kInvalidArgument for a bad name.
  Status Rename(std::string_view from, std::string_view to);

  // The joint positions by name, for robot programs (program.h). Positions without q are left out.
  NamedPositions ToNamedPositions() const;

  // "where" for messages: "vias.txt:12" for a position from line 12 of vias.txt, else "position 'x'".
  std::string Where(const TaughtPosition& position) const;

 private:
  std::string source_name_;
  std::vector<TaughtPosition> positions_;
};

// Parses the text of a positions file (syntax only); `source_name` stands for the file in messages.
Result<TaughtPositions> ParsePositionsText(std::string_view text, std::string source_name);

// Completes every position (q from the pose by inverse kinematics, the pose from q by forward
// kinematics with the position's tool, config from q) and checks it: the tool name is known (tool.h),
// q lies within the joint ranges, q and pose agree. `robot` gives the kinematics; its own tool is not
// used (each position names its tool). Errors name the file and line.
Result<TaughtPositions> ResolvePositions(const TaughtPositions& positions, const Puma560& robot);

// Reads, parses and resolves a positions file. kNotFound when it cannot be read.
Result<TaughtPositions> LoadPositionsFile(const std::string& path, const Puma560& robot);

// The text of a positions file: the explanatory header, `preamble` (comment lines, each starting with
// '#', e.g. what the positions are for), then one line per position with every known field, names padded
// to a column. Parsing it gives the positions back (angles to 1e-4 deg, positions to 1e-5 m). Comments of
// a file read earlier are not kept: a pendant that rewrites a file writes this header again.
std::string FormatPositionsFile(const TaughtPositions& positions, std::string_view preamble = {});

// Writes FormatPositionsFile(positions) to `path` atomically (temporary file, fsync, rename).
// kIo with the path and the system's reason on failure; the file at `path` is then unchanged.
Status SavePositionsFile(const TaughtPositions& positions, const std::string& path);

}  // namespace presight::robot
