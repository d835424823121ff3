// Descriptions: the ready-made arms are valid and as documented; invalid ones are refused with a
// message naming the link and the field.
#include <cmath>
#include <functional>

#include "engine/arm.hpp"
#include "engine/model.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using Catch::Matchers::Contains;

namespace {

void refuseLink(const std::function<void(Link&)>& change, const std::string& message) {
  ArmDescription arm = twoLinkArm();
  change(arm.links[1]);
  CHECK_THROWS_AS(arm.validate(), std::invalid_argument);
  CHECK_THROWS_WITH(arm.validate(), Contains(message));
  // A Model (and so a simulation) of it is refused the same way.
  CHECK_THROWS_WITH(Model(arm), Contains(message));
}

}  // namespace

TEST_CASE("ready-made arms are valid and have their documented shape", "[arm]") {
  CHECK_NOTHROW(twoLinkArm().validate());
  CHECK_NOTHROW(twoLinkArm(TwoLinkMass::PointMasses).validate());
  CHECK(twoLinkArm().dof() == 2);
  CHECK(twoLinkArm().taskDim() == 2);
  CHECK(threeLinkPlanarArm().dof() == 3);
  CHECK(threeLinkPlanarArm().taskDim() == 2);  // redundant for the planar task
  const ArmDescription s = spatialArm();
  CHECK(s.dof() == 6);
  CHECK(s.taskDim() == 6);
  CHECK(s.task == TaskSpace::Pose);
  CHECK(s.gravity == Vec3(0, 0, -9.81));
  for (const char* pose : {"home", "ready", "singular"}) CHECK(s.poses.count(pose) == 1);
  for (const char* pose : {"zero", "elbow_up", "elbow_down"}) CHECK(twoLinkArm().poses.count(pose) == 1);

  // elbow_up and elbow_down reach the same point, on either side (q2 < 0 is elbow up).
  const ArmDescription arm = twoLinkArm();
  Model model(arm);
  model.setState(arm.poses.at("elbow_up"), Vec::Zero(2));
  const Vec xUp = model.taskPosition();
  model.setState(arm.poses.at("elbow_down"), Vec::Zero(2));
  CHECK_THAT(Mat(xUp), test::WithinAbsMatrix(model.taskPosition(), 1e-12));
  CHECK(arm.poses.at("elbow_up")[1] < 0);

  SpringMassDamper smd;
  CHECK_NOTHROW(smd.validate());
  CHECK(dof(SystemDescription(smd)) == 1);
  CHECK(name(SystemDescription(arm)) == "two_link");
}

TEST_CASE("invalid links are refused naming the link and the field", "[arm][errors]") {
  refuseLink([](Link& l) { l.mass = -1; }, "link 2 ('forearm'): mass must be finite and >= 0, got -1");
  refuseLink([](Link& l) { l.mass = NAN; }, "link 2 ('forearm'): mass must be finite and >= 0, got nan");
  refuseLink([](Link& l) { l.axis = Vec3::Zero(); }, "link 2 ('forearm'): axis must be finite and non-zero");
  refuseLink([](Link& l) { l.axis = Vec3(0, NAN, 1); }, "link 2 ('forearm'): axis must be finite and non-zero");
  refuseLink([](Link& l) { l.com = Vec3(0.5, NAN, 0); }, "link 2 ('forearm'): com must be finite");
  refuseLink([](Link& l) { l.parentOffset = Vec3(INFINITY, 0, 0); }, "link 2 ('forearm'): parentOffset must be finite");
  refuseLink([](Link& l) { l.parentRotation(0, 0) = 2; }, "link 2 ('forearm'): parentRotation must be a rotation");
  refuseLink([](Link& l) { l.inertia = Vec3(-0.1, 0.1, 0.1).asDiagonal(); },
             "link 2 ('forearm'): inertia must be positive (semi-)definite");
  refuseLink([](Link& l) { l.inertia = Vec3(0.1, 0.1, 0.5).asDiagonal(); },
             "link 2 ('forearm'): inertia violates the triangle inequality");
  refuseLink([](Link& l) { l.inertia(0, 1) = 0.05; }, "link 2 ('forearm'): inertia must be symmetric");
  refuseLink([](Link& l) { l.inertia(2, 2) = NAN; }, "link 2 ('forearm'): inertia must be finite");
  refuseLink([](Link& l) { l.damping = -0.5; }, "link 2 ('forearm'): damping must be finite and >= 0, got -0.5");
  refuseLink([](Link& l) { l.coulombFriction = NAN; }, "link 2 ('forearm'): coulombFriction must be finite and >= 0");
  refuseLink([](Link& l) { l.torqueLimit = 0; }, "link 2 ('forearm'): torqueLimit must be > 0");
  refuseLink([](Link& l) { l.length = -1; }, "link 2 ('forearm'): length must be finite and >= 0, got -1");
  refuseLink([](Link& l) { l.mass = 0; }, "link 2 ('forearm'): inertia must be zero when mass is 0");
  refuseLink([](Link& l) { l.mass = 0; l.inertia.setZero(); }, "link 2 ('forearm'): mass must be > 0 for the last link");
}

TEST_CASE("invalid arms and spring-mass-dampers are refused naming the field", "[arm][errors]") {
  ArmDescription arm = twoLinkArm();
  arm.gravity = Vec3(0, NAN, 0);
  CHECK_THROWS_WITH(arm.validate(), Contains("arm 'two_link': gravity must be finite"));
  arm = twoLinkArm();
  arm.endEffector = Vec3(NAN, 0, 0);
  CHECK_THROWS_WITH(arm.validate(), Contains("arm 'two_link': endEffector must be finite"));
  arm = twoLinkArm();
  arm.poses["bad"] = Vec::Zero(3);
  CHECK_THROWS_WITH(arm.validate(), Contains("pose 'bad' must have 2 joint angles, got 3"));
  arm = twoLinkArm();
  arm.links.clear();
  CHECK_THROWS_WITH(arm.validate(), Contains("needs at least one link"));

  SpringMassDamper smd;
  smd.mass = 0;
  CHECK_THROWS_WITH(smd.validate(), Contains("mass must be finite and > 0, got 0"));
  smd = SpringMassDamper{};
  smd.damping = -1;
  CHECK_THROWS_WITH(smd.validate(), Contains("damping must be finite and >= 0, got -1"));
  smd = SpringMassDamper{};
  smd.cubicStiffness = NAN;
  CHECK_THROWS_WITH(validate(SystemDescription(smd)), Contains("cubicStiffness must be finite"));
  smd = SpringMassDamper{};
  smd.forceLimit = -3;
  CHECK_THROWS_WITH(smd.validate(), Contains("forceLimit must be > 0"));
}

TEST_CASE("a pin about an arbitrary axis turns about that axis", "[arm][model]") {
  // One link, joint axis along x, link along y (parentRotation turns its frame): gravity along
  // -z gives g = dV/dq = m g lc cos(q) with V = m g lc sin(q).
  ArmDescription arm;
  arm.name = "tilted";
  Link l;
  l.name = "only";
  l.axis = Vec3(2, 0, 0);  // not normalised on purpose
  l.mass = 2;
  l.com = Vec3(0, 0.5, 0);
  l.length = 1;
  arm.links = {l};
  arm.gravity = Vec3(0, 0, -9.81);
  arm.endEffector = Vec3(0, 1, 0);
  arm.task = TaskSpace::Position;
  Model model(arm);
  for (double q : {0.0, 0.4, 1.3, -2.0}) {
    model.setState(Vec::Constant(1, q), Vec::Zero(1));
    // Rotation about +x takes +y towards +z.
    CHECK_THAT(Mat(model.endEffectorPosition()),
               test::WithinAbsMatrix(Vec3(0, std::cos(q), std::sin(q)), 1e-12));
    CHECK_THAT(model.gravityTorque()[0], Catch::Matchers::WithinAbs(2 * 9.81 * 0.5 * std::cos(q), 1e-12));
    CHECK_THAT(model.massMatrix()(0, 0), Catch::Matchers::WithinAbs(2 * 0.25, 1e-12));
  }
}
