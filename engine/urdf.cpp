// URDF in (through urdfdom) and out (written here) for serial revolute arms; see engine/urdf.hpp.
#include "engine/urdf.hpp"

#include "engine/files.hpp"      // readRegularFile
#include "engine/recording.hpp"  // writeFileAtomically

#include <console_bridge/console.h>
#include <tinyxml.h>  // urdfdom's own XML parser: here for the line of an XML error
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Geometry>

namespace osclab {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Where an XML text nests its elements deepest, found by a scan of its markup that is cheaper
/// than parsing it and needs no stack: TinyXML (urdfdom's parser) recurses once per level, so
/// 200 000 nested elements overflow the stack before any error can be reported. Comments and
/// CDATA are skipped to their ends, processing instructions and declarations to the first '>'
/// (where TinyXML ends them: "<?x <a><a>...?>" is elements to it), quoted attribute values too
/// (a '>' in one does not end the tag). Where the scan and TinyXML could differ, the scan counts
/// more levels, never fewer. A text that is not XML is left to the parser to name.
struct Nesting {
  int deepest = 0;        // elements open at once, at most
  int lineOverLimit = 0;  // the line of the first element past the limit (0: none)
};

class MarkupScan {
 public:
  MarkupScan(const std::string& xml, int limit) : xml_(xml), limit_(limit) {}

  Nesting run() {
    while (i_ < xml_.size()) {
      const char c = xml_[i_];
      if (c != '<') {
        step();
        continue;
      }
      if (startsWith("<!--")) skipPast("-->");
      else if (startsWith("<![CDATA[")) skipPast("]]>");
      else if (startsWith("<?") || startsWith("<!")) skipPast(">");  // as TinyXML ends them
      else if (startsWith("</")) endTag();
      else startTag();
    }
    return nesting_;
  }

 private:
  void step() {
    if (xml_[i_] == '\n') ++line_;
    ++i_;
  }
  bool startsWith(const char* s) const { return xml_.compare(i_, std::strlen(s), s) == 0; }
  void skipPast(const char* end) {
    const std::size_t stop = xml_.find(end, i_);
    const std::size_t next = stop == std::string::npos ? xml_.size() : stop + std::strlen(end);
    while (i_ < next) step();
  }
  void endTag() {
    if (depth_ > 0) --depth_;
    skipPast(">");
  }
  // <name attributes...> opens a level, <name .../> is one level for its own length.
  void startTag() {
    const int line = line_;
    char quote = 0, last = 0;
    for (step(); i_ < xml_.size(); step()) {
      const char c = xml_[i_];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '>') {
        break;
      }
      last = c;
    }
    if (i_ < xml_.size()) step();  // the '>'
    const int level = depth_ + 1;
    if (last != '/') depth_ = level;
    nesting_.deepest = std::max(nesting_.deepest, level);
    if (level > limit_ && nesting_.lineOverLimit == 0) nesting_.lineOverLimit = line;
  }

  const std::string& xml_;
  const int limit_;
  std::size_t i_ = 0;
  int line_ = 1, depth_ = 0;
  Nesting nesting_;
};

/// Refuses, before any parser sees it, a text that nests elements deeper than kMaxUrdfDepth or
/// that holds a NUL byte (which would silently end the text for TinyXML, a C-string parser).
void checkMarkup(const std::string& xml, const std::string& source) {
  const std::size_t nul = xml.find('\0');
  if (nul != std::string::npos)
    throw std::invalid_argument(cat(source, ":", 1 + std::count(xml.begin(), xml.begin() + nul, '\n'),
                                    ": a NUL byte (at byte ", nul + 1, "): not XML text"));
  const Nesting n = MarkupScan(xml, kMaxUrdfDepth).run();
  if (n.lineOverLimit > 0)
    throw std::invalid_argument(cat(source, ":", n.lineOverLimit, ": XML elements nested ", n.deepest,
                                    " deep; osclab reads at most ", kMaxUrdfDepth,
                                    " (a URDF needs about 5: robot > link > visual > geometry > mesh)"));
}

/// Collects what urdfdom reports through console_bridge while it parses, so that its reasons end
/// up in our error message instead of on stderr. Restores the previous handler when done.
class CapturedLog : public console_bridge::OutputHandler {
 public:
  CapturedLog() : previous_(console_bridge::getOutputHandler()) { console_bridge::useOutputHandler(this); }
  ~CapturedLog() override { console_bridge::useOutputHandler(previous_); }
  CapturedLog(const CapturedLog&) = delete;
  CapturedLog& operator=(const CapturedLog&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors_ += (errors_.empty() ? "" : "; ") + text;
  }
  const std::string& errors() const { return errors_; }

 private:
  console_bridge::OutputHandler* previous_;
  std::string errors_;
};

/// A rigid transform: x_parent = R x_child + p.
struct Transform {
  Mat3 R = Mat3::Identity();
  Vec3 p = Vec3::Zero();
  Transform operator*(const Transform& b) const { return {R * b.R, R * b.p + p}; }
};

Transform toTransform(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  Transform t;
  t.R = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
  t.p = Vec3(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

/// Mass properties of a rigid body in some frame: mass, centre of mass, inertia about it.
struct MassProperties {
  double mass = 0;
  Vec3 com = Vec3::Zero();
  Mat3 inertia = Mat3::Zero();
};

/// A link's <inertial> in the link's own frame: I_link = R I R^T for the inertial frame's rotation R.
MassProperties massProperties(const urdf::Link& link) {
  MassProperties mp;
  if (!link.inertial) return mp;
  const urdf::Inertial& in = *link.inertial;
  const Transform t = toTransform(in.origin);
  Mat3 I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  mp.mass = in.mass;
  mp.com = t.p;
  mp.inertia = t.R * I * t.R.transpose();
  return mp;
}

/// The mass properties of two bodies rigidly joined, both given in the same frame:
/// c = (m1 c1 + m2 c2) / m, I = sum_k I_k + m_k (|d_k|^2 1 - d_k d_k^T), d_k = c_k - c.
MassProperties combine(const MassProperties& a, const MassProperties& b) {
  MassProperties out;
  out.mass = a.mass + b.mass;
  if (out.mass == 0) return out;
  out.com = (a.mass * a.com + b.mass * b.com) / out.mass;
  for (const MassProperties* k : {&a, &b}) {
    const Vec3 d = k->com - out.com;
    out.inertia += k->inertia + k->mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
  }
  return out;
}

MassProperties transformed(const MassProperties& mp, const Transform& t) {
  return {mp.mass, t.R * mp.com + t.p, t.R * mp.inertia * t.R.transpose()};
}

const char* jointTypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

/// 0 (URDF's "not given") and negative values mean no limit.
double limitOrInfinity(double v) { return v > 0 ? v : kInf; }

/// The one child joint of `link` on the way to the end effector, or nullptr at a leaf.
urdf::JointConstSharedPtr nextJoint(const urdf::Link& link, const std::string& source,
                                    const std::string& endEffectorLink) {
  if (!endEffectorLink.empty() && link.name == endEffectorLink) return nullptr;  // links beyond are left out
  if (link.child_joints.empty()) return nullptr;
  if (link.child_joints.size() > 1) {
    std::string names;
    for (const auto& j : link.child_joints) names += (names.empty() ? "'" : ", '") + j->name + "'";
    throw std::invalid_argument(cat(source, ": link '", link.name, "' has ", link.child_joints.size(),
                                    " child joints (", names,
                                    "): osclab loads serial chains only (name an end_effector link before the "
                                    "branch to load the chain up to it)"));
  }
  return link.child_joints.front();
}

/// The URDF model of `xml`, after checking its markup and XML (so the error names the line) and
/// that it is a tree (urdfdom keeps the last of several parents of a link without a word).
urdf::ModelInterfaceSharedPtr readUrdfModel(const std::string& xml, const std::string& source,
                                            const UrdfOptions& options) {
  checkMarkup(xml, source);
  {
    TiXmlDocument xmlDocument;
    xmlDocument.Parse(xml.c_str());
    if (xmlDocument.Error())
      throw std::invalid_argument(cat(source, ":", xmlDocument.ErrorRow(), ": not valid XML: ", xmlDocument.ErrorDesc()));
  }
  urdf::ModelInterfaceSharedPtr model;
  {
    CapturedLog log;
    model = urdf::parseURDF(xml);
    if (!model)
      throw std::invalid_argument(cat(source, ": not a valid URDF: ",
                                      log.errors().empty() ? "urdfdom could not parse it" : log.errors()));
  }
  std::map<std::string, std::string> parentJoint;  // child link -> the first joint found for it
  for (const auto& [jointName, joint] : model->joints_) {
    auto [it, inserted] = parentJoint.emplace(joint->child_link_name, jointName);
    if (!inserted)
      throw std::invalid_argument(cat(source, ": link '", joint->child_link_name, "' is the child of joints '",
                                      it->second, "' and '", jointName,
                                      "': a closed loop, which osclab (and URDF's tree) cannot hold"));
  }
  if (!options.endEffectorLink.empty() && !model->getLink(options.endEffectorLink))
    throw std::invalid_argument(cat(source, ": end effector link '", options.endEffectorLink,
                                    "' is not a link of the robot '", model->getName(), "'"));
  return model;
}

/// The moving link that a revolute or continuous joint starts, placed at `place` (the joint's
/// frame in the previous moving link's frame); its mass is filled in once the chain has passed it.
Link movingLink(const urdf::Joint& joint, const urdf::Link& child, const Transform& place, const std::string& where) {
  Link l;
  l.name = child.name;
  l.parentOffset = place.p;
  l.parentRotation = place.R;
  l.axis = Vec3(joint.axis.x, joint.axis.y, joint.axis.z);
  if (l.axis.norm() == 0) throw std::invalid_argument(where + ": the axis is zero");
  if (joint.limits) {
    if (joint.type == urdf::Joint::REVOLUTE) {
      l.lowerLimit = joint.limits->lower;
      l.upperLimit = joint.limits->upper;
    }
    l.torqueLimit = limitOrInfinity(joint.limits->effort);
    l.velocityLimit = limitOrInfinity(joint.limits->velocity);
  }
  if (joint.dynamics) {
    l.damping = joint.dynamics->damping;
    l.coulombFriction = joint.dynamics->friction;
  }
  return l;
}

void setMass(Link& link, const MassProperties& body) {
  link.mass = body.mass;
  link.com = body.com;
  link.inertia = body.inertia;
}

/// Walks the chain from the root into arm.links. `fixed` is the frame of the current URDF link
/// in the frame of the last moving link (or of the base, before the first joint); `body` gathers
/// the mass of the current moving link and the links fixed to it. Returns the last link's frame
/// in the last moving link's (its origin is the end effector).
Transform walkChain(const urdf::ModelInterface& model, const std::string& source, const UrdfOptions& options,
                    ArmDescription& arm) {
  urdf::LinkConstSharedPtr link = model.getRoot();
  Transform fixed;
  MassProperties body;
  std::string lastLinkName = link->name;
  while (urdf::JointConstSharedPtr joint = nextJoint(*link, source, options.endEffectorLink)) {
    const std::string where = cat(source, ": joint '", joint->name, "'");
    const Transform origin = toTransform(joint->parent_to_joint_origin_transform);
    urdf::LinkConstSharedPtr child = model.getLink(joint->child_link_name);
    OSCLAB_DEMAND(child != nullptr);  // urdfdom has checked that the tree is complete
    if (joint->type == urdf::Joint::FIXED) {
      fixed = fixed * origin;
      if (!arm.links.empty()) body = combine(body, transformed(massProperties(*child), fixed));
    } else if (joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::CONTINUOUS) {
      if (!arm.links.empty()) setMass(arm.links.back(), body);
      arm.links.push_back(movingLink(*joint, *child, fixed * origin, where));
      fixed = Transform();
      body = massProperties(*child);
    } else {
      throw std::invalid_argument(cat(where, " is ", jointTypeName(joint->type),
                                      ": osclab loads serial chains of revolute, continuous and fixed joints only"));
    }
    link = child;
    lastLinkName = link->name;
  }
  if (arm.links.empty())
    throw std::invalid_argument(cat(source, ": no revolute or continuous joint between the root link '",
                                    model.getRoot()->name, "' and '", lastLinkName, "': nothing moves"));
  setMass(arm.links.back(), body);
  return fixed;
}

}  // namespace

ArmDescription parseUrdf(const std::string& xml, const std::string& source, const UrdfOptions& options) {
  const urdf::ModelInterfaceSharedPtr model = readUrdfModel(xml, source, options);
  ArmDescription arm;
  arm.name = options.name.empty() ? model->getName() : options.name;
  arm.gravity = options.gravity;
  arm.task = options.task;
  arm.endEffector = walkChain(*model, source, options, arm).p;  // the origin of the chain's last link (or the named one)
  for (int i = 0; i < arm.dof(); ++i)
    arm.links[i].length = (i + 1 < arm.dof() ? arm.links[i + 1].parentOffset : arm.endEffector).norm();
  arm.poses["zero"] = Vec::Zero(arm.dof());
  try {
    arm.validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(cat(source, ": ", e.what()));
  }
  return arm;
}

ArmDescription loadUrdf(const std::string& path, const UrdfOptions& options) {
  std::string text;
  try {
    text = readRegularFile(path, path, FileKind{"URDF file", "a URDF file (.urdf)", kMaxUrdfBytes});
  } catch (const FileRefused& e) {
    throw std::invalid_argument(e.what());
  }
  return parseUrdf(text, path, options);
}

// ---- Writing ------------------------------------------------------------------------------------

namespace {

/// URDF's roll-pitch-yaw of R = Rz(yaw) Ry(pitch) Rx(roll).
Vec3 rollPitchYaw(const Mat3& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(0, 0), R(1, 0)));
  double roll, yaw;
  if (std::hypot(R(0, 0), R(1, 0)) > 1e-12) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: only roll -+ yaw is defined; put it all in yaw
    roll = 0;
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return Vec3(roll, pitch, yaw);
}

/// The code point of the UTF-8 sequence at s[i] in `cp` and the sequence's length, or 0 when
/// none starts there (a stray continuation byte, an overlong form, a surrogate, past U+10FFFF).
int utf8At(const std::string& s, std::size_t i, unsigned& cp) {
  const unsigned char c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return cp = c, 1;
  const int len = c >= 0xf0 && c <= 0xf4 ? 4 : c >= 0xe0 ? (c < 0xf0 ? 3 : 0) : c >= 0xc2 ? 2 : 0;
  if (len == 0 || i + static_cast<std::size_t>(len) > s.size()) return 0;
  cp = len == 4 ? c & 0x07u : len == 3 ? c & 0x0fu : c & 0x1fu;
  for (int k = 1; k < len; ++k) {
    const unsigned char cc = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
    if ((cc & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (cc & 0x3fu);
  }
  if (len == 3 && (cp < 0x800 || (cp >= 0xd800 && cp <= 0xdfff))) return 0;
  if (len == 4 && (cp < 0x10000 || cp > 0x10ffff)) return 0;
  return len;
}

/// XML 1.0's Char production: #x9 | #xA | #xD | [#x20-#xD7FF] | [#xE000-#xFFFD] | [#x10000-#x10FFFF].
bool xmlChar(unsigned cp) {
  return cp == 0x9 || cp == 0xa || cp == 0xd || (cp >= 0x20 && cp <= 0xd7ff) || (cp >= 0xe000 && cp <= 0xfffd) ||
         (cp >= 0x10000 && cp <= 0x10ffff);
}

/// `s` as an attribute value in double quotes: & < > " ' as entities, and tab, newline and CR as
/// character references (a parser turns raw ones into spaces, so the name would not come back).
/// A character XML 1.0 cannot carry is refused, naming `what`, rather than silently changed.
std::string xmlAttribute(const std::string& s, const std::string& what) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    unsigned cp = 0;
    const int len = utf8At(s, i, cp);
    if (len == 0)
      throw std::invalid_argument(cat(what, " is not valid UTF-8 (at byte ", i + 1, "): it cannot be written as URDF"));
    if (!xmlChar(cp)) {
      char code[16];
      std::snprintf(code, sizeof code, "U+%04X", cp);
      throw std::invalid_argument(cat(what, " holds ", code, " (at byte ", i + 1,
                                      "), which XML 1.0 cannot carry (control characters other than tab, newline "
                                      "and CR, U+FFFE, U+FFFF): it cannot be written as URDF"));
    }
    switch (cp) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\t': out += "&#9;"; break;
      case '\n': out += "&#10;"; break;
      case '\r': out += "&#13;"; break;
      default: out.append(s, i, static_cast<std::size_t>(len));
    }
    i += static_cast<std::size_t>(len);
  }
  return out;
}

/// `s` inside a comment, which XML forbids to hold "--": each run of '-' becomes one. (`s` has
/// passed xmlAttribute, so every character in it is one XML can carry.)
std::string commentText(const std::string& s) {
  std::string out;
  for (char c : s)
    if (c != '-' || out.empty() || out.back() != '-') out += c;
  return out;
}

/// Link names made unique (URDF requires it): a repeated name gets a suffix _2, _3, ...
std::vector<std::string> uniqueLinkNames(const ArmDescription& arm) {
  std::set<std::string> used = {"base", "tool"};
  std::vector<std::string> out;
  for (int i = 0; i < arm.dof(); ++i) {
    std::string name = arm.links[i].name.empty() ? cat("link", i + 1) : arm.links[i].name;
    for (int k = 2; used.count(name); ++k) name = cat(arm.links[i].name, "_", k);
    used.insert(name);
    out.push_back(name);
  }
  return out;
}

double orZero(double limit) { return std::isinf(limit) ? 0 : limit; }

}  // namespace

std::string toUrdf(const ArmDescription& arm) {
  arm.validate();
  std::ostringstream os;
  os << std::setprecision(17);
  auto v3 = [&](const Vec3& v) { return cat(std::setprecision(17), v.x(), " ", v.y(), " ", v.z()); };
  const std::vector<std::string> names = uniqueLinkNames(arm);
  std::vector<std::string> xmlNames;  // each name as an attribute value, checked once
  for (int i = 0; i < arm.dof(); ++i) xmlNames.push_back(xmlAttribute(names[i], cat("link ", i + 1, "'s name")));
  const std::string robot = xmlAttribute(arm.name, "the arm's name");
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<!-- The arm '" << commentText(arm.name) << "' written by osclab: " << arm.dof()
     << " joints, gravity (" << v3(arm.gravity) << ") m/s^2, which URDF does not record. -->\n"
     << "<robot name=\"" << robot << "\">\n"
     << "  <link name=\"base\"/>\n";
  std::string parent = "base";
  for (int i = 0; i < arm.dof(); ++i) {
    const Link& l = arm.links[i];
    const bool bounded = std::isfinite(l.lowerLimit) || std::isfinite(l.upperLimit);
    os << "  <joint name=\"" << xmlNames[i] << "_joint\" type=\"" << (bounded ? "revolute" : "continuous")
       << "\">\n"
       << "    <parent link=\"" << parent << "\"/>\n"
       << "    <child link=\"" << xmlNames[i] << "\"/>\n"
       << "    <origin xyz=\"" << v3(l.parentOffset) << "\" rpy=\"" << v3(rollPitchYaw(l.parentRotation)) << "\"/>\n"
       << "    <axis xyz=\"" << v3(l.axis.normalized()) << "\"/>\n";
    if (bounded || std::isfinite(l.torqueLimit) || std::isfinite(l.velocityLimit)) {
      os << "    <limit";
      if (bounded) os << " lower=\"" << std::max(l.lowerLimit, -1e300) << "\" upper=\"" << std::min(l.upperLimit, 1e300) << "\"";
      os << " effort=\"" << orZero(l.torqueLimit) << "\" velocity=\"" << orZero(l.velocityLimit) << "\"/>\n";
    }
    if (l.damping > 0 || l.coulombFriction > 0)
      os << "    <dynamics damping=\"" << l.damping << "\" friction=\"" << l.coulombFriction << "\"/>\n";
    os << "  </joint>\n"
       << "  <link name=\"" << xmlNames[i] << "\">\n"
       << "    <inertial>\n"
       << "      <origin xyz=\"" << v3(l.com) << "\" rpy=\"0 0 0\"/>\n"
       << "      <mass value=\"" << l.mass << "\"/>\n"
       << "      <inertia ixx=\"" << l.inertia(0, 0) << "\" ixy=\"" << l.inertia(0, 1) << "\" ixz=\"" << l.inertia(0, 2)
       << "\" iyy=\"" << l.inertia(1, 1) << "\" iyz=\"" << l.inertia(1, 2) << "\" izz=\"" << l.inertia(2, 2) << "\"/>\n"
       << "    </inertial>\n"
       << "  </link>\n";
    parent = xmlNames[i];
  }
  os << "  <joint name=\"tool_joint\" type=\"fixed\">\n"
     << "    <parent link=\"" << parent << "\"/>\n"
     << "    <child link=\"tool\"/>\n"
     << "    <origin xyz=\"" << v3(arm.endEffector) << "\" rpy=\"0 0 0\"/>\n"
     << "  </joint>\n"
     << "  <link name=\"tool\"/>\n"
     << "</robot>\n";
  return os.str();
}

void writeUrdf(const ArmDescription& arm, const std::string& path) { writeFileAtomically(path, toUrdf(arm)); }

}  // namespace osclab
