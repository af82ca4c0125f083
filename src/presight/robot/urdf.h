// A URDF description of the PUMA 560, generated from the same parameters as the model.
//
// URDF (the Unified Robot Description Format of ROS) places each joint at an `origin` (xyz, then
// fixed-axis roll-pitch-yaw) in its parent link's frame and turns the child link about `axis`:
//
//   parent_from_child(q) = origin * Rot(axis, q)
//
// Standard DH turns first and translates after (frame(i) = frame(i-1) Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)),
// so the URDF links are not the DH frames: URDF link i is DH frame i-1 turned by q_i,
//
//   link_i = frame(i-1) * Rz(q_i),   joint i origin = Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1}) (identity for i = 1),
//
// and a fixed joint adds Tz(d6) Tx(a6) Rx(alpha6) to reach the link "flange", which is DH frame 6.
// Identity (tested by parsing the text back): composing the URDF joints from "base_link" to "flange"
// gives Puma560::BaseFromFlange(q); to "tool_<name>" gives BaseFromFlange(q) * flange_from_tool.
//
// Contents: links base_link (frame 0), link1..link6, flange, and one frame link tool_<name> per tool;
// joints joint1..joint6 (revolute, with the position, velocity and torque limits), flange_joint and
// tool_<name>_joint (fixed). Each moving link has its inertial (mass, centre of mass and inertia of
// puma560_parameters.h, rotated into the URDF link frame) and simple visual geometry (boxes and
// cylinders of roughly the real arm's dimensions: a pedestal, trunk, shoulder, upper arm, forearm and
// wrist). Joint <dynamics> carries the joint-side viscous coefficient G^2 B as damping and the mean
// joint-side Coulomb torque |G| (Tc+ - Tc-) / 2 as friction, since URDF has one value for both
// directions; URDF has no place for the armature G^2 Jm, which is therefore absent. Lengths in metres,
// angles in radians, masses in kg, inertias in kg m^2, as URDF requires.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/tool.h"

namespace presight::robot {

struct UrdfOptions {
  std::string robot_name = "puma560";
  // A fixed frame link "tool_<name>" on the flange for each of these tools.
  std::vector<Tool> tools = StandardTools();
  // The tool on the flange: its shapes become visuals of the flange link and its mass that link's
  // inertial. None: a bare flange.
  std::optional<Tool> mounted_tool;
  // Draw the fixed pedestal below frame 0, from the floor up to `pedestal_height` [m] below the
  // shoulder (about 0.66 m for the standard PUMA 560 pedestal; an assumption of the visual model).
  bool pedestal = true;
  double pedestal_height = 0.66;
};

// The URDF text. Preconditions: parameters.Validate() succeeds; every tool validates and the tool
// names are distinct.
std::string Puma560Urdf(const Puma560Parameters& parameters = Puma560Parameters::CorkeArmstrong(),
                        const UrdfOptions& options = {});

// The visual shapes of URDF link `link` in that link's frame, as Puma560Urdf writes them: 0 is
// base_link (the pedestal when options.pedestal, else none), 1..6 are link1..link6, 7 is the flange
// (the shapes of options.mounted_tool, in the flange frame). Precondition: 0 <= link <= 7.
std::vector<VisualShape> Puma560LinkShapes(const Puma560Parameters& parameters, int link,
                                           const UrdfOptions& options = {});

// base_from_urdf_link(q, i): the frame of URDF link `link` in frame 0 for joint angles q [rad]:
// frame 0 for link 0 (base_link), DH frame i-1 turned by q_i for links 1..6, DH frame 6 for link 7
// (the flange). Closed form from the DH table (no solver state: safe from any thread).
// Precondition: 0 <= link <= 7.
Rigid3 BaseFromUrdfLink(const Puma560Parameters& parameters, const JointVector& q, int link);

// DH frame `frame` (0 = base ... 6 = flange) in frame 0 for joint angles q [rad], in closed form from
// the DH table; equals Puma560::BaseFromLink. Precondition: 0 <= frame <= 6.
Rigid3 BaseFromDhFrame(const Puma560Parameters& parameters, const JointVector& q, int frame);

}  // namespace presight::robot
