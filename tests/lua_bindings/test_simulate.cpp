// The Lua API against the engine called directly from C++: the same runs, the same dynamics,
// the same descriptions; and Lua controllers that reproduce built-in ones to round-off.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "engine/controllers/controllers.hpp"
#include "engine/simulation.hpp"
#include "lua_fixture.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::LuaFixture;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;

namespace {

/// Channel `name` of the Lua global result `res` as a matrix (a vector channel as one column).
Mat luaChannel(LuaFixture& lua, const std::string& res, const std::string& name) {
  return lua.boolean("vec.is_vector(" + res + ":channel('" + name + "'))")
             ? Mat(lua.vector(res + ":channel('" + name + "')"))
             : lua.matrix(res + ":channel('" + name + "')");
}

const char* kLuaComputedTorque = R"(
  function lua_computed_torque(ctx)
    local kp, kv = ctx.gains.kp, ctx.gains.kv
    return ctx.M * (ctx.qdd_d + kv * (ctx.qd_d - ctx.qd) + kp * (ctx.q_d - ctx.q)) + ctx.Cqd + ctx.g
  end
)";

}  // namespace

TEST_CASE("simulate with a built-in controller is the engine's run", "[lua][simulate]") {
  LuaFixture lua;
  lua.run(R"(
    res = osclab.simulate{
      plant = osclab.two_link_arm(), controller = osclab.computed_torque{ kp = {100, 80}, kv = {20, 18} },
      trajectory = osclab.quintic{ from = {0, 0}, to = {1, -0.5}, duration = 0.8 },
      q0 = {0.05, -0.02}, duration = 1, rate = 500, torque_limit = {30, 20},
      noise = { q_std = 1e-4, qd_std = 1e-3, seed = 3 }, delay = true,
      disturbance = { force = {0, -4}, start = 0.3, stop = 0.4 } }
  )");
  ComputedTorqueGains gains{(Vec(2) << 100, 80).finished(), (Vec(2) << 20, 18).finished()};
  auto controller = makeComputedTorque(gains);
  SimulationOptions opt;
  opt.q0 = (Vec(2) << 0.05, -0.02).finished();
  opt.duration = 1;
  opt.controlRate = 500;
  opt.torqueLimit = (Vec(2) << 30, 20).finished();
  opt.noise.qStd = 1e-4, opt.noise.qdStd = 1e-3, opt.noise.seed = 3;
  opt.computationDelay = true;
  opt.disturbances.push_back(Disturbance{Vec3(0, -4, 0), 0.3, 0.4});
  opt.trajectory = quintic(TrajectorySpace::Joint, Vec::Zero(2), (Vec(2) << 1, -0.5).finished(), 0.8);
  ArmDescription arm = twoLinkArm();
  SimulationResult direct = simulate(arm, *controller, arm, opt);

  CHECK(lua.string("res.status") == "completed");
  CHECK(lua.number("res.samples") == direct.recording.rows());
  for (const std::string& name : direct.recording.channelNames()) {
    INFO("channel " << name);
    CHECK_THAT(luaChannel(lua, "res", name), WithinAbsMatrix(direct.recording.matrix(name), 1e-12));
  }
  CHECK_THAT(lua.number("res.final_error"), WithinAbs(direct.metrics.finalError, 1e-15));
  CHECK_THAT(lua.number("res.metrics.peak_torque"), WithinAbs(direct.metrics.peakTorque, 1e-15));
  CHECK(lua.number("res.saturated_samples") == direct.saturatedSamples);
  CHECK(lua.number("#res.events") == double(direct.events.size()));
}

TEST_CASE("a channel is copied once: every read is the same vector, equal to the engine's recording", "[lua][simulate]") {
  LuaFixture lua;
  lua.run(R"(
    res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.computed_torque{ kp = 100, kv = 20 },
                           trajectory = osclab.set_point{ q = {0.4, 0.2} }, duration = 0.2, rate = 500 }
    -- The loop of the docs: one copy for the whole loop, however many reads.
    sum = 0
    for k = 1, #res.t do sum = sum + res.t[k] end
  )");
  CHECK(lua.number("(rawequal(res.t, res.t) and rawequal(res.q, res:channel('q'))) and 1 or 0") == 1);
  // t_k = k h: the sum of 0, h, ..., 100 h at h = 2 ms is 2 ms * 100 * 101 / 2.
  CHECK_THAT(lua.number("sum"), WithinAbs(0.002 * 100 * 101 / 2, 1e-12));
  CHECK(lua.number("#res.t") == 101);
  CHECK(lua.number("res.q[#res.t][1] == res.final_q[1] and 1 or 0") == 1);
}

TEST_CASE("a Lua computed torque reproduces makeComputedTorque to 1e-12", "[lua][simulate][controllers]") {
  // Same plant and gains; the plant may carry a payload the model does not know about, so the
  // runs are not trivial (the error does not vanish).
  const double payload = GENERATE(0.0, 0.4);
  const bool isSetPoint = GENERATE(false, true);
  LuaFixture lua;
  lua.run(kLuaComputedTorque);
  lua.run(cat("arm = osclab.two_link_arm(); plant = arm:with{ payload = ", payload, " }\n",
              "traj = ", isSetPoint ? "osclab.set_point{ q = {0.6, -0.4} }"
                                  : "osclab.quintic{ from = {0, 0}, to = {1.2, 0.6}, duration = 1 }",
              "\nres = osclab.simulate{ plant = plant, model = arm, controller = lua_computed_torque,\n",
              "  gains = { kp = 100, kv = 20 }, trajectory = traj, duration = 1.5 }"));
  ComputedTorqueGains gains{Vec::Constant(1, 100), Vec::Constant(1, 20)};
  auto controller = makeComputedTorque(gains);
  SimulationOptions opt;
  opt.duration = 1.5;
  opt.trajectory = isSetPoint ? setPoint(TrajectorySpace::Joint, (Vec(2) << 0.6, -0.4).finished())
                            : quintic(TrajectorySpace::Joint, Vec::Zero(2), (Vec(2) << 1.2, 0.6).finished(), 1);
  ArmDescription arm = twoLinkArm();
  SimulationResult direct = simulate(withPayload(arm, payload), *controller, arm, opt);
  REQUIRE(lua.string("res.status") == "completed");
  CHECK(lua.string("res.label") == "lua_computed_torque");
  for (const char* name : {"q", "qd", "tau"}) {
    INFO("channel " << name);
    CHECK_THAT(luaChannel(lua, "res", name), WithinAbsMatrix(direct.recording.matrix(name), 1e-12));
  }
  // The unknown payload leaves a steady-state error at the set point; none without it.
  if (isSetPoint && payload > 0) CHECK(lua.number("res.final_error") > 1e-3);
  if (payload == 0) CHECK(lua.number("res.final_error") < 1e-4);
}

TEST_CASE("a Lua Jacobian transpose reproduces makeJacobianTranspose to 1e-12", "[lua][simulate][controllers]") {
  LuaFixture lua;
  lua.run(R"(
    local function jt(ctx)
      local k = ctx.gains
      local F = k.stiffness:cmul(ctx.x_d - ctx.x) - k.damping:cmul(ctx.xdot)
      return ctx.J:transpose() * F - k.joint_damping:cmul(ctx.qd) + ctx.g
    end
    res = osclab.simulate{ plant = osclab.two_link_arm(), q0 = "elbow_up", duration = 1,
      controller = { name = "my_jt", torque = jt },
      gains = { stiffness = vec{300, 200}, damping = vec{30, 25}, joint_damping = vec{0.5, 0.5} },
      trajectory = osclab.straight_line{ from = {0.4, 1.2}, to = {1.0, 0.8}, duration = 0.7 } }
  )");
  JacobianTransposeGains gains{(Vec(2) << 300, 200).finished(), (Vec(2) << 30, 25).finished(),
                               Vec::Constant(2, 0.5), true};
  auto controller = makeJacobianTranspose(gains);
  ArmDescription arm = twoLinkArm();
  SimulationOptions opt;
  opt.duration = 1;
  opt.q0 = arm.poses.at("elbow_up");
  opt.trajectory = straightLine((Vec(2) << 0.4, 1.2).finished(), (Vec(2) << 1.0, 0.8).finished(), 0.7);
  SimulationResult direct = simulate(arm, *controller, arm, opt);
  CHECK(lua.string("res.label") == "my_jt");
  for (const char* name : {"q", "tau", "x"}) {
    INFO("channel " << name);
    CHECK_THAT(luaChannel(lua, "res", name), WithinAbsMatrix(direct.recording.matrix(name), 1e-12));
  }
}

TEST_CASE("the context holds the sample and the model's queries", "[lua][context]") {
  // A controller that records what it sees; compared with a C++ Model at the same states.
  LuaFixture lua;
  lua.run(R"(
    seen = {}
    local arm = osclab.two_link_arm()
    res = osclab.simulate{ plant = arm, model = arm:with{ link = 1, mass_scale = 1.3 }, duration = 0.01, rate = 200,
      q0 = {0.3, 0.9}, qd0 = {0.5, -0.7}, gains = { kp = 5, nested = { a = {1, 2} } },
      trajectory = osclab.quintic{ from = {0.3, 0.9}, to = {0.5, 0.2}, duration = 1 },
      controller = function(ctx)
        seen[#seen + 1] = { t = ctx.t, dt = ctx.dt, q = ctx.q, qd = ctx.qd, q_d = ctx.q_d, qd_d = ctx.qd_d, qdd_d = ctx.qdd_d,
          x_d = ctx.x_d, M = ctx.M, M2 = ctx.M, Cqd = ctx.Cqd, g = ctx.g, J = ctx.J, Jdqd = ctx.Jdqd,
          x = ctx.x, xdot = ctx.xdot, Lambda = ctx.Lambda, w = ctx.manipulability, c = ctx.condition,
          dof = ctx.dof, kp = ctx.gains.kp, a2 = ctx.gains.nested.a[2],
          id = ctx:inverse_dynamics(vec{1, 2}), jd_ad = ctx:jdot_qd("auto_diff") }
        return vec{0, 0}
      end }
  )");
  REQUIRE(lua.number("#seen") == 3);  // t = 0, 0.005, 0.01
  ArmDescription arm = twoLinkArm();
  ModelError err;
  err.links.push_back(LinkError{1, 1.3});
  Model model(perturbed(arm, err));
  auto traj = quintic(TrajectorySpace::Joint, (Vec(2) << 0.3, 0.9).finished(), (Vec(2) << 0.5, 0.2).finished(), 1);
  for (int k = 1; k <= 3; ++k) {
    std::string s = cat("seen[", k, "].");
    double t = lua.number(s + "t");
    CHECK_THAT(t, WithinAbs((k - 1) * 0.005, 1e-15));
    CHECK(lua.number(s + "dt") == 1.0 / 200);  // the sample period, 1 / rate
    Vec q = lua.vector(s + "q"), qd = lua.vector(s + "qd");
    model.setState(q, qd);
    TrajectoryPoint p = traj->at(t);
    CHECK_THAT(Mat(lua.vector(s + "q_d")), WithinAbsMatrix(p.position, 0));
    CHECK_THAT(Mat(lua.vector(s + "qd_d")), WithinAbsMatrix(p.velocity, 0));
    CHECK_THAT(Mat(lua.vector(s + "qdd_d")), WithinAbsMatrix(p.acceleration, 0));
    CHECK(lua.boolean(s + "x_d == nil"));
    CHECK_THAT(lua.matrix(s + "M"), WithinAbsMatrix(model.massMatrix(), 0));
    CHECK_THAT(lua.matrix(s + "M2"), WithinAbsMatrix(model.massMatrix(), 0));
    CHECK_THAT(Mat(lua.vector(s + "Cqd")), WithinAbsMatrix(model.coriolisTimesQdot(), 0));
    CHECK_THAT(Mat(lua.vector(s + "g")), WithinAbsMatrix(model.gravityTorque(), 0));
    CHECK_THAT(lua.matrix(s + "J"), WithinAbsMatrix(model.jacobian(), 0));
    CHECK_THAT(Mat(lua.vector(s + "Jdqd")), WithinAbsMatrix(model.jacobianDotTimesQdot(), 0));
    CHECK_THAT(Mat(lua.vector(s + "jd_ad")), WithinAbsMatrix(model.jacobianDotTimesQdot(), 1e-12));
    CHECK_THAT(Mat(lua.vector(s + "x")), WithinAbsMatrix(model.taskPosition(), 0));
    CHECK_THAT(Mat(lua.vector(s + "xdot")), WithinAbsMatrix(model.taskVelocity(), 0));
    CHECK_THAT(lua.matrix(s + "Lambda"), WithinAbsMatrix(model.taskInertia(), 0));
    CHECK(lua.number(s + "w") == model.manipulability());
    CHECK(lua.number(s + "c") == model.conditionNumber());
    CHECK(lua.number(s + "dof") == 2);
    CHECK(lua.number(s + "kp") == 5);
    CHECK(lua.number(s + "a2") == 2);
    CHECK_THAT(Mat(lua.vector(s + "id")), WithinAbsMatrix(model.inverseDynamics((Vec(2) << 1, 2).finished()), 0));
  }
}

TEST_CASE("model queries from a script match the closed forms of the two-link arm", "[lua][model]") {
  // theory.md: uniform rods l = 1, m = 1: lc = 0.5, I = 1/12.
  LuaFixture lua;
  const double q1 = GENERATE(0.0, 0.4, -1.1), q2 = GENERATE(0.0, 0.9, 2.5);
  const double qd1 = 0.7, qd2 = -1.3, l1 = 1, l2 = 1, m2 = 1, lc1 = 0.5, lc2 = 0.5, I = 1.0 / 12, g0 = 9.81;
  lua.run(cat("m = osclab.two_link_arm():model({", q1, ", ", q2, "}, {", qd1, ", ", qd2, "})"));
  const double c1 = std::cos(q1), c2 = std::cos(q2), s2 = std::sin(q2), c12 = std::cos(q1 + q2),
               s1 = std::sin(q1), s12 = std::sin(q1 + q2);
  Mat M(2, 2);
  M << lc1 * lc1 + I + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I, m2 * (lc2 * lc2 + l1 * lc2 * c2) + I,
      m2 * (lc2 * lc2 + l1 * lc2 * c2) + I, m2 * lc2 * lc2 + I;
  Vec Cqd(2);
  Cqd << -m2 * l1 * lc2 * s2 * (2 * qd1 * qd2 + qd2 * qd2), m2 * l1 * lc2 * s2 * qd1 * qd1;
  Vec g(2);
  g << (lc1 + l1) * g0 * c1 + lc2 * g0 * c12, lc2 * g0 * c12;
  Mat J(2, 2);
  J << -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12;
  Vec Jdqd(2);
  Jdqd << -(l1 * c1 * qd1 * qd1 + l2 * c12 * (qd1 + qd2) * (qd1 + qd2)),
      -(l1 * s1 * qd1 * qd1 + l2 * s12 * (qd1 + qd2) * (qd1 + qd2));
  CHECK_THAT(lua.matrix("m.M"), WithinAbsMatrix(M, 1e-12));
  CHECK_THAT(Mat(lua.vector("m.Cqd")), WithinAbsMatrix(Cqd, 1e-12));
  CHECK_THAT(Mat(lua.vector("m.g")), WithinAbsMatrix(g, 1e-12));
  CHECK_THAT(lua.matrix("m.J"), WithinAbsMatrix(J, 1e-12));
  CHECK_THAT(Mat(lua.vector("m.Jdqd")), WithinAbsMatrix(Jdqd, 1e-12));
  // The three sources of the Cartesian computed-torque law: Simbody's bias term and automatic
  // differentiation to round-off; central differences with h = 1e-6 s to O(h^2) |qd|^3.
  CHECK_THAT(Mat(lua.vector("m:jdot_qd()")), WithinAbsMatrix(Jdqd, 1e-12));
  CHECK_THAT(Mat(lua.vector("m:jdot_qd('simbody')")), WithinAbsMatrix(Jdqd, 1e-12));
  CHECK_THAT(Mat(lua.vector("m:jdot_qd('auto_diff')")), WithinAbsMatrix(Jdqd, 1e-12));
  CHECK_THAT(Mat(lua.vector("m:jdot_qd('finite_difference')")), WithinAbsMatrix(Jdqd, 1e-6));
  CHECK_THROWS_WITH(lua.run("m:jdot_qd('analytic')"),
                    Contains("unknown Jdot qd source 'analytic'; expected one of: simbody, finite_difference, auto_diff"));
  CHECK_THROWS_WITH(lua.run("m:jdot_qd(1)"), Contains("a Jdot qd source expected"));
  CHECK_THAT(Mat(lua.vector("m.x")), WithinAbsMatrix((Vec(2) << l1 * c1 + l2 * c12, l1 * s1 + l2 * s12).finished(), 1e-12));
  CHECK_THAT(lua.number("m.manipulability"), WithinAbs(l1 * l2 * std::abs(s2), 1e-12));
  CHECK_THAT(lua.number("#m.joint_positions"), WithinAbs(3, 0));
}

TEST_CASE("arm constructors and :with build the engine's descriptions", "[lua][arm]") {
  LuaFixture lua;
  auto same = [&](const std::string& expr, const ArmDescription& expected) {
    INFO(expr);
    lua.run("a = " + expr);
    REQUIRE(lua.number("a.dof") == expected.dof());
    for (int i = 0; i < expected.dof(); ++i) {
      const Link& l = expected.links[i];
      std::string s = cat("a.links[", i + 1, "].");
      CHECK(lua.number(s + "length") == l.length);
      CHECK(lua.number(s + "mass") == l.mass);
      CHECK_THAT(Mat(lua.vector(s + "com")), WithinAbsMatrix(l.com, 0));
      CHECK_THAT(lua.matrix(s + "inertia"), WithinAbsMatrix(l.inertia, 0));
      CHECK_THAT(Mat(lua.vector(s + "offset")), WithinAbsMatrix(l.parentOffset, 0));
      CHECK(lua.number(s + "damping") == l.damping);
      CHECK(lua.number(s + "torque_limit") == l.torqueLimit);
    }
    CHECK_THAT(Mat(lua.vector("a.gravity")), WithinAbsMatrix(expected.gravity, 0));
    CHECK_THAT(Mat(lua.vector("a.end_effector")), WithinAbsMatrix(expected.endEffector, 0));
  };
  same("osclab.two_link_arm()", twoLinkArm());
  same("osclab.two_link_arm{ masses = 'point_masses', l1 = 0.7, l2 = 0.5, m1 = 2, m2 = 1.5 }",
       twoLinkArm(TwoLinkMass::PointMasses, 0.7, 0.5, 2, 1.5));
  same("osclab.three_link_arm()", threeLinkPlanarArm());
  same("osclab.spatial_arm()", spatialArm());
  ArmDescription damped = twoLinkArm();
  damped.links[0].damping = 0.1, damped.links[1].damping = 0.2;
  damped.links[0].torqueLimit = damped.links[1].torqueLimit = 50;
  same("osclab.two_link_arm{ damping = {0.1, 0.2}, torque_limit = 50 }", damped);
  ModelError err;
  err.links.push_back(LinkError{2, 1.2, 1.0, 0.05});
  same("osclab.two_link_arm():with{ link = 2, mass_scale = 1.2, length_error = 0.05 }", perturbed(twoLinkArm(), err));
  same("osclab.two_link_arm():with{ payload = 0.5 }", withPayload(twoLinkArm(), 0.5));
  ModelError two;
  two.links.push_back(LinkError{1, 1.1});
  two.links.push_back(LinkError{2, 1.0, 1.5});
  same("osclab.two_link_arm():with{ links = { { link = 1, mass_scale = 1.1 }, { link = 2, inertia_scale = 1.5 } } }",
       perturbed(twoLinkArm(), two));
  // A general chain with the defaults is the uniform-rod two-link arm.
  same("osclab.arm{ links = { { length = 1, mass = 1 }, { length = 1, mass = 1 } } }", twoLinkArm());
  CHECK(lua.boolean("osclab.two_link_arm().poses.elbow_up == osclab.two_link_arm():pose('elbow_up')"));
}

TEST_CASE("trajectories from Lua are the engine's", "[lua][trajectory]") {
  LuaFixture lua;
  lua.run(R"(
    q = osclab.quintic{ from = {0, 1}, to = {1, -1}, duration = 2, start_time = 0.5 }
    c = osclab.circle{ centre = {1, 0.5}, radius = 0.3, period = 2, phase = 0.1 }
    e = osclab.figure_eight{ center = {1, 0}, width = 0.4, height = 0.2, period = 3 }
    vp = osclab.via_points{ points = { {0, 0}, {1, 0.5}, {0.5, 1} }, times = {0, 1, 2.5}, space = "task" }
  )");
  std::vector<std::pair<std::string, TrajectoryPtr>> cases = {
      {"q", quintic(TrajectorySpace::Joint, (Vec(2) << 0, 1).finished(), (Vec(2) << 1, -1).finished(), 2, 0.5)},
      {"c", circle((Vec(2) << 1, 0.5).finished(), 0.3, 2, 0.1)},
      {"e", figureEight((Vec(2) << 1, 0).finished(), 0.4, 0.2, 3)},
      {"vp", viaPoints(TrajectorySpace::Task, {Vec::Zero(2), (Vec(2) << 1, 0.5).finished(), (Vec(2) << 0.5, 1).finished()},
                      {0, 1, 2.5})}};
  for (auto& [name, traj] : cases) {
    for (double t : {0.0, 0.3, 1.1, 2.7}) {
      INFO(name << " at t = " << t);
      lua.run(cat("pos, vel, acc = ", name, ":at(", t, ")"));
      TrajectoryPoint p = traj->at(t);
      CHECK_THAT(Mat(lua.vector("pos")), WithinAbsMatrix(p.position, 0));
      CHECK_THAT(Mat(lua.vector("vel")), WithinAbsMatrix(p.velocity, 0));
      CHECK_THAT(Mat(lua.vector("acc")), WithinAbsMatrix(p.acceleration, 0));
    }
    CHECK(lua.number(name + ".duration") == traj->duration());
    CHECK(lua.string(name + ".description") == traj->describe());
  }
  // The quintic's peak speed: 1.875 |p1 - p0| / T at mid-time (theory.md).
  CHECK_THAT(lua.number("select(2, q:at(1.5))[2]"), WithinAbs(-1.875 * 2 / 2, 1e-12));
}

TEST_CASE("results: channels, metrics, summary and a CSV in the output folder", "[lua][result]") {
  LuaFixture lua;
  lua.run(R"(
    res = osclab.simulate{ plant = osclab.two_link_arm(), controller = osclab.computed_torque{ kp = 100, kv = 20 },
      trajectory = osclab.set_point{ q = {0.4, 0.2} }, duration = 0.5, label = "ct" }
    path = res:csv("results/ct.csv")
    s = res:summary()
  )");
  std::string path = lua.string("path");
  CHECK(path == std::string(OSCLAB_TEST_OUT) + "/results/ct.csv");
  std::ifstream csv(path);
  REQUIRE(csv.good());
  std::string header;
  std::getline(csv, header);
  CHECK_THAT(header, Contains("t [s]") && Contains("q1 [rad]"));
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  CHECK(lines == lua.number("res.samples"));
  CHECK(lua.number("res.samples") == 501);
  CHECK(lua.string("s.label") == "ct");
  CHECK(lua.boolean("s.final_error == res.final_error and s.max_error == res.metrics.max_error"));
  CHECK(lua.boolean("s.final_q == res.final_q and s.final_x == res.x:row(res.samples)"));
  CHECK(lua.boolean("res.final_x == res.x:row(res.samples) and res.final_x == s.final_x"));
  CHECK(lua.boolean("s.status == 'completed' and s.reason == '' and type(s.events) == 'table'"));
  // e = q_d - q from the recorded channels.
  CHECK_THAT(lua.matrix("res.e - (res.q_d - res.q)"), WithinAbsMatrix(Mat::Zero(501, 2), 0));
  // Computed torque with Kp = 100, Kv = 20 from rest, sampled at 1 kHz with zero-order hold:
  // on the exactly linearised double integrator, e'' = u_k held over each period, the sampled
  // error follows the recursion below (theory.md); the continuous e0 (1 + 10 t) exp(-10 t)
  // differs from it by O(wn h) (7e-4 here). What remains is the nonlinearity of M, C, g within a
  // period: 4.2e-5 measured for this 0.4 rad step.
  Vec e = (Vec(2) << 0.4, 0.2).finished(), ed = Vec::Zero(2);
  const double h = 1e-3;
  double worst = 0;
  for (int k = 1; k <= 500; ++k) {
    Vec u = -100 * e - 20 * ed;
    e += h * ed + h * h / 2 * u;
    ed += h * u;
    if (k % 50 == 0) {
      Vec seen = lua.vector(cat("res.e:row(", k + 1, ")"));
      worst = std::max(worst, (seen - e).cwiseAbs().maxCoeff());
      CHECK_THAT(Mat(seen), WithinAbsMatrix(e, 1e-4));
    }
  }
  WARN("largest deviation of the sampled error from the ZOH recursion: " << worst);
}

TEST_CASE("a trajectory written in Lua is the built-in one to round-off in a closed-loop run", "[lua][simulate][trajectory]") {
  LuaFixture lua;
  lua.run(R"(
    -- The minimum-jerk quintic, written out: p = p0 + (p1 - p0) s(t / T).
    function quintic_in_lua(from, to, T)
      from, to = vec(from), vec(to)
      local step, zero = to - from, 0 * from
      return function(t)
        if t <= 0 then return from, zero, zero end
        if t >= T then return to, zero, zero end
        local u = t / T
        return from + u^3 * (10 - 15 * u + 6 * u^2) * step, 30 * u^2 * (1 - 2 * u + u^2) / T * step,
               60 * u * (1 - 3 * u + 2 * u^2) / T^2 * step
      end
    end
    arm = osclab.two_link_arm()
    ct = osclab.computed_torque{ kp = 100, kv = 20 }
    local run = function(trajectory)
      return osclab.simulate{ plant = arm, controller = ct, trajectory = trajectory, q0 = {0.1, 0.3}, duration = 1.2 }
    end
    builtin = run(osclab.quintic{ from = {0.1, 0.3}, to = {0.9, -0.4}, duration = 0.8 })
    bare = run(quintic_in_lua({0.1, 0.3}, {0.9, -0.4}, 0.8))
    tabled = run(osclab.trajectory{ at = quintic_in_lua({0.1, 0.3}, {0.9, -0.4}, 0.8), dim = 2, space = "joint",
                                    duration = 0.8 })
    -- A task-space one for the Cartesian controller, from the controller's space.
    cct = osclab.cartesian_computed_torque{ kp = 150, kv = 25 }
    local q0 = {0.3, 1.2}
    local x0 = arm:model(q0).x
    line = osclab.simulate{ plant = arm, controller = cct, q0 = q0, duration = 1.2,
                            trajectory = osclab.straight_line{ from = x0, to = {1.2, 0.9}, duration = 0.8 } }
    line_lua = osclab.simulate{ plant = arm, controller = cct, q0 = q0, duration = 1.2,
                                trajectory = quintic_in_lua(x0, {1.2, 0.9}, 0.8) }
  )");
  // The polynomial evaluated in another order: round-off of 1e-16 per sample, carried through a
  // stable closed loop.
  for (const char* name : {"q", "qd", "q_d", "qd_d", "e", "tau"}) {
    INFO(name);
    CHECK_THAT(luaChannel(lua, "bare", name), WithinAbsMatrix(luaChannel(lua, "builtin", name), 1e-12));
    CHECK_THAT(luaChannel(lua, "tabled", name), WithinAbsMatrix(luaChannel(lua, "builtin", name), 1e-12));
  }
  for (const char* name : {"q", "x", "x_d", "xd_d", "e"}) {
    INFO(name);
    CHECK_THAT(luaChannel(lua, "line_lua", name), WithinAbsMatrix(luaChannel(lua, "line", name), 1e-12));
  }
  CHECK_THAT(lua.string("tostring(osclab.trajectory{ at = quintic_in_lua({0}, {1}, 1), dim = 1 })"),
             Contains("joint trajectory written in Lua (snippet:"));
}

TEST_CASE("a trajectory written in Lua that returns the wrong thing names its file:line and t", "[lua][simulate][trajectory]") {
  LuaFixture lua;
  lua.run("arm = osclab.two_link_arm(); ct = osclab.computed_torque{ kp = 100, kv = 20 }\n"
          "function run(f) return osclab.simulate{ plant = arm, controller = ct, trajectory = f, duration = 0.1 } end\n");
  // Each function is defined on line 1 of its snippet.
  CHECK_THROWS_WITH(lua.run("run(function(t) return vec{ 0, 0 }, vec{ 0, 0 } end)"),
                    Contains("trajectory function (snippet:1) at t = 0 s returned 2 values; expected 3: position, "
                             "velocity and acceleration, each a vector of 2"));
  CHECK_THROWS_WITH(lua.run("run(function(t) return vec{ 0, 0, 0 }, vec{ 0, 0 }, vec{ 0, 0 } end)"),
                    Contains("trajectory function (snippet:1) at t = 0 s returned a position of 3 entries; expected 3: "
                             "position, velocity and acceleration, each a vector of 2 (the trajectory's dim)"));
  CHECK_THROWS_WITH(lua.run("run(function(t) return vec{ 0, 0 }, vec{ 0, t > 0.05 and 0/0 or 0 }, vec{ 0, 0 } end)"),
                    Contains("trajectory function (snippet:1) at t = 0.051 s returned a non-finite velocity (entry 2 = "));
  CHECK_THROWS_WITH(lua.run("run(function(t) return vec{ 0, 0 }, nil, vec{ 0, 0 } end)"),
                    Contains("returned a velocity that is not a vector (nil)"));
  CHECK_THROWS_WITH(lua.run("run(function(t) return vec{ 0, 0 }, vec{ 0, 0 }, t.x end)"),
                    Contains("trajectory function (snippet:1) raised an error at t = 0 s: snippet:1: attempt to index a "
                             "number value (local 't')"));
  CHECK_THROWS_WITH(lua.run("osclab.simulate{ plant = arm, controller = function(ctx) return ctx.g end, duration = 0.1,\n"
                            "                 trajectory = function(t) return vec{ 0, 0 }, vec{ 0, 0 }, vec{ 0, 0 } end }"),
                    Contains("a function of t with a Lua controller: say which space it is in with osclab.trajectory{"));
  CHECK_THROWS_WITH(lua.run("osclab.trajectory{ at = function(t) end }"), Contains("missing option 'dim'"));
  CHECK_THROWS_WITH(lua.run("osclab.trajectory{ at = 3, dim = 2 }"),
                    Contains("option 'at': function(t) returning position, velocity, acceleration expected, got number"));
  // A table with the wrong dim against the plant: simulate's own check.
  CHECK_THROWS_WITH(lua.run("run(osclab.trajectory{ at = function(t) return vec{0}, vec{0}, vec{0} end, dim = 1 })"),
                    Contains("has dimension 1, the plant's joint space has 2"));
}

TEST_CASE("straight_line's timing options and their errors", "[lua][trajectory]") {
  LuaFixture lua;
  lua.run(R"(
    c = osclab.straight_line{ from = {0, 0}, to = {0.6, 0.8}, duration = 2, timing = "constant_speed" }
    tz = osclab.straight_line{ from = {0, 0}, to = {0.6, 0.8}, duration = 2, timing = "trapezoidal", blend = 0.25 }
    ta = osclab.straight_line{ from = {0, 0}, to = {0.6, 0.8}, duration = 2, timing = "trapezoidal", acceleration = 2 }
  )");
  // |to - from| = 1, T = 2: constant speed 0.5; trapezoidal with b = 1/4: V = 1 / (2 * 0.75).
  CHECK_THAT(lua.number("select(2, c:at(0.7)):norm()"), WithinAbs(0.5, 1e-15));
  CHECK_THAT(lua.number("select(2, tz:at(1.0)):norm()"), WithinAbs(1 / 1.5, 1e-15));
  CHECK_THAT(lua.number("select(3, ta:at(0.1)):norm()"), WithinAbs(2, 1e-12));
  CHECK_THAT(lua.number("select(1, ta:at(2)):norm()"), WithinAbs(1, 1e-15));
  CHECK_THROWS_WITH(lua.run("osclab.straight_line{ from = {0, 0}, to = {1, 0}, duration = 1, timing = 'trapezoid' }"),
                    Contains("'trapezoid'") && Contains("trapezoidal"));
  CHECK_THROWS_WITH(lua.run("osclab.straight_line{ from = {0, 0}, to = {1, 0}, duration = 1, blend = 0.2 }"),
                    Contains("option 'blend': only for timing = \"trapezoidal\", not \"quintic\""));
  CHECK_THROWS_WITH(lua.run("osclab.straight_line{ from = {0, 0}, to = {1, 0}, duration = 1, timing = 'trapezoidal', blend = 0.7 }"),
                    Contains("option 'blend': the fraction of the duration spent accelerating must be in (0, 0.5], got 0.7"));
  CHECK_THROWS_WITH(lua.run("osclab.straight_line{ from = {0, 0}, to = {1, 0}, duration = 1, timing = 'trapezoidal', acceleration = 3 }"),
                    Contains("option 'acceleration': 3 is too small to cover 1 in 1 s: a trapezoidal profile needs at "
                             "least 4 L / T^2 = 4"));
}
