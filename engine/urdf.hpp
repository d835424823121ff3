// URDF in and out for serial revolute arms: a model goes on into RViz, Drake, Pinocchio or
// MuJoCo, and a robot's published URDF comes in. Parsing goes through urdfdom (Debian's
// liburdfdom-dev); engine/urdf.cpp does not include Simbody.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "engine/arm.hpp"

namespace osclab {

/// The deepest nesting of XML elements read. A URDF nests about 5 (robot > link > visual >
/// geometry > mesh); urdfdom's parser recurses once per level, so a file nested 200 000 deep
/// would overflow the stack: deeper files are refused by a scan before any parser sees them.
constexpr int kMaxUrdfDepth = 256;

/// The largest URDF file read (published robots' are a few hundred kilobytes).
constexpr std::size_t kMaxUrdfBytes = std::size_t{16} << 20;

/// What URDF does not say, and the choice of end effector.
struct UrdfOptions {
  std::string endEffectorLink;           // empty: the one leaf of the chain
  Vec3 gravity = Vec3(0, 0, -9.81);      // URDF has no gravity; robots stand z up
  TaskSpace task = TaskSpace::Pose;
  std::string name;                      // empty: the robot's name in the file
};

/// Reads a URDF file as an ArmDescription. Accepted: one chain from the root link through
/// revolute and continuous joints (continuous = revolute without a range) and fixed joints,
/// whose links are merged into the moving link before them (those fixed to the root are the base
/// and do not move). Mapped: <inertial> to mass, centre of mass and inertia; <limit> lower/upper
/// to the joint range, effort to torqueLimit and velocity to velocityLimit (0 means none);
/// <dynamics> damping and friction to viscous damping and Coulomb friction. The end effector is the
/// origin of the chain's last link, or of `endEffectorLink` (links beyond it are left out).
/// Refused, with a std::invalid_argument naming the file and the joint or link: prismatic,
/// floating and planar joints, branches (a link with two child joints), no moving joint, and any
/// file that is not XML (with the line) or that urdfdom cannot parse, and closed loops (a link with
/// two parents). The file is read as the grader reads files (engine/files.hpp): a missing file, a
/// FIFO, a device or a folder, or more than kMaxUrdfBytes, is refused without blocking; so is XML
/// nested deeper than kMaxUrdfDepth or holding a NUL byte (with the line). The arm's
/// orientation is that of its last moving link's frame (a rotated tool frame's rotation is not
/// applied).
ArmDescription loadUrdf(const std::string& path, const UrdfOptions& options = {});

/// The same, from the text of a URDF document (nesting and NUL bytes checked as for a file);
/// `source` names it in messages.
ArmDescription parseUrdf(const std::string& xml, const std::string& source, const UrdfOptions& options = {});

/// The URDF of an arm: a "base" link, one joint and link per Link (revolute, or continuous when
/// the range is unbounded; an unbounded torque or speed is written as 0, URDF's "none"), and a
/// fixed "tool" link at the end effector. Numbers are written to 17 significant digits, so that
/// parseUrdf(toUrdf(arm)) has the arm's dynamics to round-off. The text is XML 1.0 that a strict
/// parser accepts: names are escaped in full in attributes (& < > " ' and tab, newline and CR as
/// character references, so they come back as they were) and the comment that names the arm has
/// no "--". Throws std::invalid_argument naming the field when a name is not valid UTF-8 or holds
/// a character XML 1.0 cannot carry (a control character other than tab, newline and CR, U+FFFE,
/// U+FFFF).
std::string toUrdf(const ArmDescription& arm);

/// Writes toUrdf(arm) to `path` whole or not at all (a temporary file beside it, then renamed).
/// Throws std::runtime_error naming the path and the reason when it cannot.
void writeUrdf(const ArmDescription& arm, const std::string& path);

}  // namespace osclab
