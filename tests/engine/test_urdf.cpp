// URDF out and in: every built-in arm survives toUrdf -> parseUrdf with the same dynamics (M,
// C qd, g, J, Jdot qd to 1e-12 at several states); a hand-written URDF maps as URDF defines
// (fixed links merged, rotated inertial frames, limits, <dynamics>, the end-effector link); and
// the malformed corpus in tests/engine/urdf/ is refused with messages naming the file and the
// joint or link; hostile files (deep nesting, a FIFO, NUL bytes) are errors, not crashes or hangs,
// and hostile names are written as XML that Python's strict parser reads back as they were.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>

#include "engine/model.hpp"
#include "engine/urdf.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;

namespace {

const std::string corpus = std::string(OSCLAB_SOURCE_DIR) + "/tests/engine/urdf/";

struct BuiltIn {
  std::string label;
  ArmDescription arm;
};

std::vector<BuiltIn> builtInArms() {
  ArmDescription withFriction = twoLinkArm();
  withFriction.links[0].damping = 0.3;
  withFriction.links[1].coulombFriction = 0.2;
  withFriction.links[1].torqueLimit = 15;
  return {{"two_link", twoLinkArm()},
          {"two_link_point_masses", twoLinkArm(TwoLinkMass::PointMasses)},
          {"two_link_with_friction", withFriction},
          {"three_link", threeLinkPlanarArm()},
          {"spatial", spatialArm()},
          {"panda", pandaArm()},
          {"ur5e", ur5eArm()}};
}

UrdfOptions sameTaskAndGravity(const ArmDescription& arm) {
  UrdfOptions o;
  o.gravity = arm.gravity;
  o.task = arm.task;
  return o;
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("URDF round trip: every built-in arm keeps its dynamics", "[urdf]") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> angle(-3, 3), speed(-2, 2);
  for (const BuiltIn& b : builtInArms()) {
    CAPTURE(b.label);
    const std::string xml = toUrdf(b.arm);
    const ArmDescription back = parseUrdf(xml, b.label + ".urdf", sameTaskAndGravity(b.arm));
    REQUIRE(back.dof() == b.arm.dof());
    CHECK(back.name == b.arm.name);
    for (int i = 0; i < back.dof(); ++i) {
      CAPTURE(i + 1);
      CHECK(back.links[i].damping == b.arm.links[i].damping);
      CHECK(back.links[i].coulombFriction == b.arm.links[i].coulombFriction);
      CHECK(back.links[i].torqueLimit == b.arm.links[i].torqueLimit);
      CHECK(back.links[i].velocityLimit == b.arm.links[i].velocityLimit);
      CHECK(back.links[i].lowerLimit == b.arm.links[i].lowerLimit);
      CHECK(back.links[i].upperLimit == b.arm.links[i].upperLimit);
    }
    Model original(b.arm), loaded(back);
    const int n = b.arm.dof();
    for (int k = 0; k < 5; ++k) {
      Vec q(n), qd(n);
      for (int i = 0; i < n; ++i) q[i] = angle(rng), qd[i] = speed(rng);
      CAPTURE(q.transpose(), qd.transpose());
      original.setState(q, qd);
      loaded.setState(q, qd);
      CHECK_THAT(loaded.massMatrix(), WithinAbsMatrix(original.massMatrix(), 1e-12));
      CHECK_THAT(Mat(loaded.coriolisTimesQdot()), WithinAbsMatrix(original.coriolisTimesQdot(), 1e-12));
      CHECK_THAT(Mat(loaded.gravityTorque()), WithinAbsMatrix(original.gravityTorque(), 1e-12));
      CHECK_THAT(loaded.jacobian(), WithinAbsMatrix(original.jacobian(), 1e-12));
      CHECK_THAT(Mat(loaded.jacobianDotTimesQdot()), WithinAbsMatrix(original.jacobianDotTimesQdot(), 1e-12));
      CHECK_THAT(Mat(loaded.endEffectorOrientation()), WithinAbsMatrix(original.endEffectorOrientation(), 1e-12));
    }
  }
}

TEST_CASE("URDF files are written whole, and load back", "[urdf]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("osclab_urdf_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "panda.urdf").string();
  writeUrdf(pandaArm(), path);
  CHECK(fs::exists(path));
  CHECK_FALSE(fs::exists(path + ".tmp"));
  const ArmDescription back = loadUrdf(path);
  CHECK(back.dof() == 7);
  CHECK(back.links[0].name == "panda_link1");
  // A folder that does not exist: an error naming the path, and nothing written.
  const std::string nowhere = (dir / "missing" / "arm.urdf").string();
  CHECK_THROWS_WITH(writeUrdf(pandaArm(), nowhere), Contains(nowhere));
  CHECK_FALSE(fs::exists(dir / "missing"));
  fs::remove_all(dir);
}

TEST_CASE("URDF in: fixed links merge, inertial frames rotate, limits and dynamics map", "[urdf]") {
  UrdfOptions o;
  o.task = TaskSpace::Planar;
  o.endEffectorLink = "tool";  // the prismatic finger beyond the tool is left out
  const ArmDescription arm = loadUrdf(corpus + "two_link_with_tool.urdf", o);
  REQUIRE(arm.dof() == 2);
  CHECK(arm.name == "two_link_urdf");
  // The pedestal (0.5 m) and the shoulder's origin (0.1 m) place the first joint; the base's
  // mass does not move.
  CHECK_THAT(Mat(arm.links[0].parentOffset), WithinAbsMatrix(Vec3(0, 0, 0.6), 1e-15));
  // The upper arm's rotated inertial frame: a rod along x, Ixx = 0, Iyy = Izz = m l^2 / 12.
  const double rod = 1.0 / 12;
  CHECK_THAT(arm.links[0].inertia, WithinAbsMatrix(Mat3(Vec3(0, rod, rod).asDiagonal()), 1e-15));
  CHECK(arm.links[0].torqueLimit == 40);
  CHECK(arm.links[0].velocityLimit == 3);
  CHECK(arm.links[0].lowerLimit == -2.5);
  CHECK(arm.links[0].upperLimit == 2.5);
  CHECK(arm.links[0].damping == 0.2);
  CHECK(arm.links[0].coulombFriction == 0.05);
  // The continuous elbow: no range, 20 N m, velocity 0 = no limit.
  CHECK(std::isinf(arm.links[1].lowerLimit));
  CHECK(arm.links[1].torqueLimit == 20);
  CHECK(std::isinf(arm.links[1].velocityLimit));
  // The forearm with the 0.5 kg weight at 1 m: m = 1.5 kg, c = (1 * 0.5 + 0.5 * 1) / 1.5 = 2/3 m,
  // Izz = 1/12 + 1 (0.5 - 2/3)^2 + 0.5 (1 - 2/3)^2 = 1/12 + 1/36 + 1/18 = 1/6.
  CHECK_THAT(arm.links[1].mass, Catch::Matchers::WithinAbs(1.5, 1e-15));
  CHECK_THAT(Mat(arm.links[1].com), WithinAbsMatrix(Vec3(2.0 / 3, 0, 0), 1e-15));
  CHECK_THAT(arm.links[1].inertia(2, 2), Catch::Matchers::WithinAbs(1.0 / 6, 1e-15));
  CHECK_THAT(arm.links[1].inertia(0, 0), Catch::Matchers::WithinAbs(0, 1e-15));
  // The end effector: the tool link's origin, 0.1 m past the weight.
  CHECK_THAT(Mat(arm.endEffector), WithinAbsMatrix(Vec3(1.1, 0, 0), 1e-15));
  // Its dynamics: the two-link arm of the notes with a point mass of 0.5 kg at the tip, lifted
  // by 0.6 m (which a planar arm moving about z does not feel).
  ArmDescription expected = withPayload(twoLinkArm(), 0.5);
  expected.gravity = Vec3(0, 0, -9.81);
  Model a(arm), b(expected);
  Vec q(2), qd(2);
  q << 0.4, -0.9;
  qd << 1.0, 0.5;
  a.setState(q, qd);
  b.setState(q, qd);
  CHECK_THAT(a.massMatrix(), WithinAbsMatrix(b.massMatrix(), 1e-12));
  CHECK_THAT(Mat(a.coriolisTimesQdot()), WithinAbsMatrix(b.coriolisTimesQdot(), 1e-12));
}

TEST_CASE("URDF in: what is not a serial revolute chain is refused, naming the file and the joint", "[urdf]") {
  struct Case {
    std::string file;
    std::vector<std::string> words;
  };
  const std::vector<Case> cases = {
      {"prismatic.urdf", {"joint 'slider' is prismatic", "revolute, continuous and fixed joints only"}},
      {"floating.urdf", {"joint 'free' is floating"}},
      {"planar.urdf", {"joint 'table' is planar"}},
      {"branch.urdf", {"link 'torso' has 2 child joints", "'left_shoulder'", "'right_shoulder'", "serial chains"}},
      {"no_inertial.urdf", {"link 2 ('hand')", "mass must be > 0 for the last link"}},
      {"bad_xml.urdf", {"bad_xml.urdf:8: not valid XML"}},
      {"two_parents.urdf", {"link 'coupler' is the child of joints 'left_pin' and 'right_pin'", "closed loop"}},
      {"only_fixed.urdf", {"no revolute or continuous joint", "'base'", "nothing moves"}},
      {"no_such_file.urdf", {"no such URDF file"}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.file);
    const std::string message = messageOf([&] { loadUrdf(corpus + c.file); });
    CAPTURE(message);
    CHECK_THAT(message, Contains(corpus + c.file));
    for (const std::string& w : c.words) CHECK_THAT(message, Contains(w));
  }
  // The end-effector link must exist.
  UrdfOptions o;
  o.endEffectorLink = "gripper";
  CHECK_THROWS_WITH(loadUrdf(corpus + "two_link_with_tool.urdf", o),
                    Contains("end effector link 'gripper' is not a link of the robot 'two_link_urdf'"));
  // Without it, the chain runs into the prismatic finger.
  CHECK_THROWS_WITH(loadUrdf(corpus + "two_link_with_tool.urdf"), Contains("joint 'finger_joint' is prismatic"));
}

// ---- Hostile input: URDF is the instructor's, but a mistake must still be an error, never a
// crash or a hang (issue 21). ------------------------------------------------------------------

namespace {

namespace fs = std::filesystem;

struct TempFolder {
  fs::path path = fs::temp_directory_path() / ("osclab_urdf_hostile_" + std::to_string(::getpid()));
  TempFolder() { fs::create_directories(path); }
  ~TempFolder() { fs::remove_all(path); }
};

void writeText(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// `depth` elements open at once: <robot> and depth - 1 <a> inside it, the <a>s on line 3.
std::string nestedDocument(int depth) {
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"deep\">\n";
  for (int i = 1; i < depth; ++i) xml += "<a>";
  for (int i = 1; i < depth; ++i) xml += "</a>";
  return xml + "\n</robot>\n";
}

std::string hex(const std::string& s) {
  static const char* digits = "0123456789abcdef";
  std::string out;
  for (unsigned char c : s) out += {digits[c >> 4], digits[c & 15]};
  return out;
}

}  // namespace

TEST_CASE("URDF in: nesting deeper than the limit is an error naming the file, line and depth, not a crash",
          "[urdf][hostile]") {
  TempFolder dir;
  // 200 000 levels overflowed the stack inside TinyXML (SIGSEGV) before the depth was checked.
  const fs::path deep = dir.path / "deep.urdf";
  writeText(deep, nestedDocument(200001));
  const std::string message = messageOf([&] { loadUrdf(deep.string()); });
  CHECK_THAT(message, Contains(deep.string() + ":3: XML elements nested 200001 deep; osclab reads at most 256"));
  // At the limit the scan lets the text through (urdfdom then finds no link); one past it, not.
  CHECK_THAT(messageOf([&] { parseUrdf(nestedDocument(kMaxUrdfDepth), "at_limit.urdf"); }),
             Contains("at_limit.urdf: not a valid URDF"));
  CHECK_THAT(messageOf([&] { parseUrdf(nestedDocument(kMaxUrdfDepth + 1), "past_limit.urdf"); }),
             Contains("past_limit.urdf:3: XML elements nested 257 deep"));
}

TEST_CASE("URDF in: tags inside comments, CDATA and quoted values are not nesting, inside a <?...?> they are",
          "[urdf][hostile]") {
  // The hand-written corpus file with 300 levels of tags hidden where they are not elements: it
  // must load as the file itself does.
  const std::string original = readText(corpus + "two_link_with_tool.urdf");
  std::string comment = "<!--", cdata = "<![CDATA[";
  for (int i = 0; i < 300; ++i) comment += " <a>", cdata += " <b>";
  std::string xml = original;
  const std::size_t robot = xml.find("<robot");
  REQUIRE(robot != std::string::npos);
  xml.insert(xml.find('\n', robot) + 1, comment + " -->\n" + cdata + " ]]>\n");
  UrdfOptions o;
  o.endEffectorLink = "tool";
  const ArmDescription plain = parseUrdf(original, "plain.urdf", o);
  const ArmDescription back = parseUrdf(xml, "hidden.urdf", o);
  REQUIRE(back.dof() == plain.dof());
  CHECK(back.links[1].mass == plain.links[1].mass);
  CHECK_THAT(Mat(back.endEffector), WithinAbsMatrix(plain.endEffector, 0));
  // TinyXML ends a processing instruction at its first '>' (the first <a>'s), so the 299 <a>
  // after it are elements to it, and to the scan: robot + 299 = 300 levels. A scan that skipped
  // to "?>" would have let them through to the parser.
  std::string pi = "<?xml version=\"1.0\"?>\n<robot name=\"pi\">\n<?osclab ";
  for (int i = 0; i < 300; ++i) pi += "<a>";
  CHECK_THAT(messageOf([&] { parseUrdf(pi + "?>\n</robot>\n", "pi.urdf"); }),
             Contains("pi.urdf:3: XML elements nested 300 deep"));
  // A '>' inside a quoted value does not end the tag (300 siblings, not 300 levels), and a '/>'
  // inside one does not make the element empty (300 levels, not 0).
  std::string siblings = "<?xml version=\"1.0\"?>\n<robot name=\"q>\">\n";
  for (int i = 0; i < 300; ++i) siblings += "<a x=\">\" y='>'/>";
  CHECK_THAT(messageOf([&] { parseUrdf(siblings + "</robot>\n", "siblings.urdf"); }),
             !Contains("nested") && Contains("siblings.urdf: not a valid URDF"));
  std::string levels = "<?xml version=\"1.0\"?>\n<robot name=\"q\">\n";
  for (int i = 0; i < 300; ++i) levels += "<a y='/>'>";
  for (int i = 0; i < 300; ++i) levels += "</a>";
  CHECK_THAT(messageOf([&] { parseUrdf(levels + "\n</robot>\n", "levels.urdf"); }),
             Contains("levels.urdf:3: XML elements nested 301 deep"));
}

TEST_CASE("URDF in: a FIFO, a folder, a device, a huge file and a NUL byte are refused at once", "[urdf][hostile]") {
  TempFolder dir;
  // A FIFO blocked the open forever (nobody writes to it): this test hung under the old code,
  // ctest's timeout being the guard.
  const fs::path fifo = dir.path / "pipe.urdf";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  CHECK_THAT(messageOf([&] { loadUrdf(fifo.string()); }),
             Contains(fifo.string() + ": is a FIFO (named pipe), expected a URDF file (.urdf)"));
  CHECK_THAT(messageOf([&] { loadUrdf(dir.path.string()); }),
             Contains(dir.path.string() + ": is a folder, expected a URDF file (.urdf)"));
  CHECK_THAT(messageOf([&] { loadUrdf("/dev/zero"); }), Contains("/dev/zero: is a device, expected a URDF file"));
  // One byte over the limit (a sparse file: nothing is written).
  const fs::path huge = dir.path / "huge.urdf";
  writeText(huge, "");
  fs::resize_file(huge, kMaxUrdfBytes + 1);
  CHECK_THAT(messageOf([&] { loadUrdf(huge.string()); }),
             Contains(huge.string() + ": is larger than 16 MiB, expected a URDF file (.urdf)"));
  // A NUL byte ended the text for TinyXML, which then read a shorter document than the file.
  std::string text = readText(corpus + "two_link_with_tool.urdf");
  std::size_t line5 = 0;
  for (int k = 1; k < 5; ++k) line5 = text.find('\n', line5) + 1;
  text.insert(line5, 1, '\0');
  CHECK_THAT(messageOf([&] { parseUrdf(text, "nul.urdf"); }),
             Contains("nul.urdf:5: a NUL byte (at byte " + std::to_string(line5 + 1) + "): not XML text"));
}

TEST_CASE("URDF out: hostile names are written as XML a strict parser reads back as they were", "[urdf][hostile]") {
  ArmDescription arm = threeLinkPlanarArm();
  arm.name = "-- evil --> arm <robot> & \"quoted\" 'single'\ttab\nnewline\rcr ---";
  arm.links[0].name = "a\"/><link name=\"x";
  arm.links[1].name = "--\t\n\r\x7f";
  arm.links[2].name = "caf\xc3\xa9 \xe2\x9c\x93 \xf0\x9d\x84\x9e -->";  // café ✓ 𝄞 -->
  TempFolder dir;
  const fs::path file = dir.path / "hostile.urdf";
  writeText(file, toUrdf(arm));
  // Python's XML parser (expat) is strict: it refuses "--" in a comment, control characters,
  // bad UTF-8 and unescaped markup. It prints each name as hex, the way it read it.
  const fs::path script = dir.path / "names.py";
  writeText(script,
            "import sys, xml.etree.ElementTree as ET\n"
            "root = ET.parse(sys.argv[1]).getroot()\n"
            "print(root.get('name').encode().hex())\n"
            "for link in root.findall('link'): print(link.get('name').encode().hex())\n"
            "for joint in root.findall('joint'):\n"
            "    print(joint.find('parent').get('link').encode().hex(), joint.find('child').get('link').encode().hex())\n");
  const fs::path out = dir.path / "names.txt";
  const std::string command = "python3 '" + script.string() + "' '" + file.string() + "' > '" + out.string() + "' 2>&1";
  INFO(readText(file));
  REQUIRE(std::system(command.c_str()) == 0);
  std::vector<std::string> expected = {hex(arm.name), hex("base")};
  for (const Link& l : arm.links) expected.push_back(hex(l.name));
  expected.push_back(hex("tool"));
  std::string parent = "base";
  for (const Link& l : arm.links) expected.push_back(hex(parent) + " " + hex(l.name)), parent = l.name;
  expected.push_back(hex(parent) + " " + hex("tool"));
  std::string want;
  for (const std::string& line : expected) want += line + "\n";
  CHECK(readText(out) == want);
  // And urdfdom reads the same names and the same dynamics.
  const ArmDescription back = parseUrdf(readText(file), "hostile.urdf", sameTaskAndGravity(arm));
  CHECK(back.name == arm.name);
  REQUIRE(back.dof() == 3);
  for (int i = 0; i < 3; ++i) CHECK(hex(back.links[i].name) == hex(arm.links[i].name));
  Model a(arm), b(back);
  CHECK_THAT(b.massMatrix(), WithinAbsMatrix(a.massMatrix(), 1e-12));
}

TEST_CASE("URDF out: a name XML 1.0 cannot carry is an error naming the field and the character", "[urdf][hostile]") {
  ArmDescription arm = twoLinkArm();
  arm.name = std::string("bell\x07", 5);
  CHECK_THAT(messageOf([&] { toUrdf(arm); }),
             Contains("the arm's name holds U+0007 (at byte 5), which XML 1.0 cannot carry"));
  arm.name = "two";
  arm.links[1].name = "nul" + std::string(1, '\0');
  CHECK_THAT(messageOf([&] { toUrdf(arm); }), Contains("link 2's name holds U+0000 (at byte 4)"));
  arm.links[1].name = "not a char \xef\xbf\xbe";  // U+FFFE
  CHECK_THAT(messageOf([&] { toUrdf(arm); }), Contains("link 2's name holds U+FFFE (at byte 12)"));
  arm.links[1].name = "latin-1 caf\xe9";
  CHECK_THAT(messageOf([&] { toUrdf(arm); }), Contains("link 2's name is not valid UTF-8 (at byte 12)"));
  arm.links[1].name = "surrogate \xed\xa0\x80";  // U+D800 encoded: not UTF-8
  CHECK_THAT(messageOf([&] { toUrdf(arm); }), Contains("link 2's name is not valid UTF-8 (at byte 11)"));
  // Nothing is written when the text cannot be made.
  TempFolder dir;
  CHECK_THROWS(writeUrdf(arm, (dir.path / "arm.urdf").string()));
  CHECK(fs::is_empty(dir.path));
}
