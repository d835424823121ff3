// Trajectories: analytic velocity and acceleration against central differences of the analytic
// position, boundary conditions, the quintic's known peaks (theory.md), and parameter errors.
#include <catch2/catch.hpp>
#include <cmath>

#include "engine/trajectory.hpp"
#include "support/matchers.hpp"

using namespace osclab;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

Vec v2(double a, double b) { return (Vec(2) << a, b).finished(); }
Vec v3(double a, double b, double c) { return (Vec(3) << a, b, c).finished(); }

struct Named {
  const char* name;
  TrajectoryPtr trajectory;
};

std::vector<Named> allKinds() {
  return {
      {"set point", setPoint(TrajectorySpace::Joint, v2(0.3, -0.2))},
      {"quintic", quintic(TrajectorySpace::Joint, v2(0, 1), v2(1, -2), 2.0, 0.5)},
      {"straight line", straightLine(v3(1, 0, 0.2), v3(1.5, 0.5, 0.1), 1.5)},
      // Away from their corners (t = 0 and 1.5; trapezoidal also 0.375 and 1.125).
      {"straight line, constant speed",
       straightLine(v3(1, 0, 0.2), v3(1.5, 0.5, 0.1), 1.5, 0, {LineTiming::Kind::ConstantSpeed})},
      {"straight line, trapezoidal",
       straightLine(v3(1, 0, 0.2), v3(1.5, 0.5, 0.1), 1.5, 0, {LineTiming::Kind::Trapezoidal, 0.25})},
      {"circle", circle(v2(1.0, 0.5), 0.3, 2.0, 0.4)},
      {"circle 3-D", circle(v3(1.0, 0.5, 0.7), 0.3, 2.0)},
      {"figure-eight", figureEight(v2(1.2, 0.0), 0.6, 0.4, 3.0)},
      {"via points", viaPoints(TrajectorySpace::Task, {v2(0, 0), v2(1, 0.5), v2(1.5, 0.2), v2(0.5, 1)},
                               {0.0, 1.0, 1.7, 3.0})},
  };
}

}  // namespace

TEST_CASE("velocity and acceleration are the time derivatives of position", "[trajectory]") {
  // Central differences with h = 1e-5 s: truncation h^2/6 |p'''| ~ 1e-9 for these |p'''| < 100,
  // rounding eps |p| / h ~ 1e-11; 1e-7 leaves a margin and still catches any wrong factor.
  const double h = 1e-5;
  for (const Named& k : allKinds()) {
    INFO(k.name << ": " << k.trajectory->describe());
    for (double t : {0.13, 0.61, 1.02, 1.35, 1.66, 2.21, 2.9}) {
      INFO("t = " << t);
      const TrajectoryPoint p = k.trajectory->at(t);
      const TrajectoryPoint before = k.trajectory->at(t - h), after = k.trajectory->at(t + h);
      REQUIRE(p.position.size() == k.trajectory->dim());
      REQUIRE(p.velocity.size() == k.trajectory->dim());
      REQUIRE(p.acceleration.size() == k.trajectory->dim());
      CHECK_THAT(Mat(p.velocity), WithinAbsMatrix((after.position - before.position) / (2 * h), 1e-7));
      CHECK_THAT(Mat(p.acceleration),
                 WithinAbsMatrix((after.velocity - before.velocity) / (2 * h), 1e-6));
    }
  }
}

TEST_CASE("quintic: boundary conditions and the peaks of theory.md", "[trajectory]") {
  const double T = 2.0, t0 = 0.5;
  const Vec from = v2(0, 1), to = v2(1, -2);
  const TrajectoryPtr q = quintic(TrajectorySpace::Joint, from, to, T, t0);
  CHECK(q->space() == TrajectorySpace::Joint);
  CHECK(q->duration() == t0 + T);
  for (double t : {-1.0, 0.0, t0}) {
    const TrajectoryPoint p = q->at(t);
    CHECK_THAT(Mat(p.position), WithinAbsMatrix(from, 0));
    CHECK_THAT(Mat(p.velocity), WithinAbsMatrix(Vec::Zero(2), 0));
    CHECK_THAT(Mat(p.acceleration), WithinAbsMatrix(Vec::Zero(2), 0));
  }
  for (double t : {t0 + T, t0 + T + 3}) {
    const TrajectoryPoint p = q->at(t);
    CHECK_THAT(Mat(p.position), WithinAbsMatrix(to, 1e-15));
    CHECK_THAT(Mat(p.velocity), WithinAbsMatrix(Vec::Zero(2), 0));
  }
  // Midway: s = 1/2, peak sdot = 1.875 / T (theory.md).
  const TrajectoryPoint mid = q->at(t0 + T / 2);
  CHECK_THAT(Mat(mid.position), WithinAbsMatrix((from + to) / 2, 1e-15));
  CHECK_THAT(mid.velocity[0], WithinRel(1.875 / T, 1e-14));
  // Peak |sddot| = 10 / sqrt(3) / T^2 = 5.7735 / T^2 at tau = 1/2 -+ sqrt(3)/6; sampled finely.
  double peak = 0;
  for (int i = 0; i <= 200000; ++i) peak = std::max(peak, std::abs(q->at(t0 + T * i / 200000.0).acceleration[0]));
  CHECK_THAT(peak, WithinRel(10 / std::sqrt(3.0) / (T * T), 1e-8));
  CHECK_THAT(peak * T * T, WithinAbs(5.77, 0.005));
  CHECK_THAT(q->describe(), Contains("quintic") && Contains("2 s"));
}

TEST_CASE("straight-line timings: constant speed and trapezoidal against their closed forms", "[trajectory][line]") {
  // A line of length L = 0.5 along (0.6, 0.8) from (1, 0.2), T = 2 s.
  const Vec from = v2(1, 0.2), u = v2(0.6, 0.8), to = from + 0.5 * u;
  const double L = 0.5, T = 2;
  SECTION("constant speed: x = from + (L / T) t u, speed L / T, no acceleration inside") {
    const TrajectoryPtr line = straightLine(from, to, T, 0, {LineTiming::Kind::ConstantSpeed});
    for (double t : {0.1, 0.5, 1.0, 1.7, 1.99}) {
      const TrajectoryPoint p = line->at(t);
      CHECK_THAT(Mat(p.position), WithinAbsMatrix(from + L / T * t * u, 1e-15));
      CHECK_THAT(Mat(p.velocity), WithinAbsMatrix(L / T * u, 1e-15));
      CHECK(p.acceleration.isZero(0));
    }
    CHECK_THAT(Mat(line->at(2.5).position), WithinAbsMatrix(to, 1e-15));
    CHECK(line->at(2.5).velocity.isZero(0));
    CHECK_THAT(line->describe(), Contains("constant speed"));
  }
  SECTION("trapezoidal with blends of b T: a, then the peak speed V = L / (T (1 - b)), then -a") {
    for (double b : {0.1, 0.25, 0.5}) {
      INFO("b = " << b);
      const TrajectoryPtr line = straightLine(from, to, T, 0, {LineTiming::Kind::Trapezoidal, b});
      const double V = L / (T * (1 - b)), a = V / (b * T), tb = b * T;
      for (double t : {0.3 * tb, 0.9 * tb, T / 2, T - 0.5 * tb}) {
        INFO("t = " << t);
        const TrajectoryPoint p = line->at(t);
        // Distance along the line: a t^2 / 2 in the first blend, then V (t - tb / 2), symmetric at the end.
        const double d = t < tb ? a * t * t / 2 : t <= T - tb ? V * (t - tb / 2) : L - a * (T - t) * (T - t) / 2;
        const double v = t < tb ? a * t : t <= T - tb ? V : a * (T - t);
        const double acc = t < tb ? a : t <= T - tb ? 0 : -a;
        CHECK_THAT(Mat(p.position), WithinAbsMatrix(from + d * u, 1e-14));
        CHECK_THAT(Mat(p.velocity), WithinAbsMatrix(v * u, 1e-14));
        CHECK_THAT(Mat(p.acceleration), WithinAbsMatrix(acc * u, 1e-13));
      }
      CHECK_THAT(Mat(line->at(T / 2).position), WithinAbsMatrix(from + L / 2 * u, 1e-15));  // symmetric
    }
  }
  SECTION("trapezoidal from an acceleration: the blend that reaches the end in T at that acceleration") {
    for (double a : {4 * L / (T * T), 1.0, 5.0}) {
      INFO("a = " << a);
      const double b = trapezoidalBlend(L, T, a);
      const TrajectoryPtr line = straightLine(from, to, T, 0, {LineTiming::Kind::Trapezoidal, b});
      CHECK_THAT(line->at(0.5 * b * T).acceleration.norm(), WithinRel(a, 1e-12));
      CHECK_THAT(Mat(line->at(T).position), WithinAbsMatrix(to, 1e-15));
      CHECK_THAT((line->at(T * (1 - b)).position - to).norm(), WithinRel(a * (b * T) * (b * T) / 2, 1e-9));
    }
    CHECK_THROWS_WITH(trapezoidalBlend(L, T, 0.4), Contains("too small to cover 0.5 in 2 s") &&
                                                         Contains("needs at least 4 L / T^2 = 0.5"));
  }
}

TEST_CASE("circle and figure-eight keep their geometry", "[trajectory]") {
  const TrajectoryPtr c = circle(v3(1.0, 0.5, 0.7), 0.3, 2.0, 0.4);
  CHECK(c->space() == TrajectorySpace::Task);
  CHECK(c->duration() == 2.0);
  for (double t : {0.0, 0.3, 1.1, 1.9}) {
    const TrajectoryPoint p = c->at(t);
    const Vec r = p.position - v3(1.0, 0.5, 0.7);
    CHECK_THAT(r.norm(), WithinAbs(0.3, 1e-15));
    CHECK(r[2] == 0);
    CHECK_THAT(p.velocity.norm(), WithinRel(0.3 * M_PI, 1e-14));  // r w, w = 2 pi / 2 s
    CHECK_THAT(Mat(c->at(t + 2.0).position), WithinAbsMatrix(p.position, 1e-14));
  }
  CHECK_THAT(Mat(c->at(0).position), WithinAbsMatrix(v3(1.0 + 0.3 * std::cos(0.4), 0.5 + 0.3 * std::sin(0.4), 0.7), 1e-15));

  // x spans the width, y the height; it passes through the centre twice per period.
  const TrajectoryPtr f = figureEight(v2(1.2, 0.0), 0.6, 0.4, 3.0);
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (int i = 0; i <= 3000; ++i) {
    const Vec p = f->at(3.0 * i / 3000).position;
    xmin = std::min(xmin, p[0]), xmax = std::max(xmax, p[0]);
    ymin = std::min(ymin, p[1]), ymax = std::max(ymax, p[1]);
  }
  CHECK_THAT(xmax - xmin, WithinAbs(0.6, 1e-12));
  CHECK_THAT(ymax - ymin, WithinAbs(0.4, 1e-5));
  CHECK_THAT(Mat(f->at(1.5).position), WithinAbsMatrix(v2(1.2, 0.0), 1e-15));
}

TEST_CASE("via points: through every point, continuous velocity and acceleration", "[trajectory]") {
  const std::vector<Vec> pts = {v2(0, 0), v2(1, 0.5), v2(1.5, 0.2), v2(0.5, 1)};
  const std::vector<double> times = {0.0, 1.0, 1.7, 3.0};
  const TrajectoryPtr v = viaPoints(TrajectorySpace::Task, pts, times);
  CHECK(v->duration() == 3.0);
  for (std::size_t i = 0; i < pts.size(); ++i)
    CHECK_THAT(Mat(v->at(times[i]).position), WithinAbsMatrix(pts[i], 1e-14));
  CHECK_THAT(Mat(v->at(0).velocity), WithinAbsMatrix(Vec::Zero(2), 0));
  CHECK_THAT(Mat(v->at(3.0 - 1e-12).velocity), WithinAbsMatrix(Vec::Zero(2), 1e-9));
  CHECK_THAT(Mat(v->at(3.0 - 1e-12).acceleration), WithinAbsMatrix(Vec::Zero(2), 1e-9));
  // Left and right limits at the vias agree (to the O(eps) a 1e-12 step moves them).
  for (double tv : {1.0, 1.7}) {
    INFO("via at t = " << tv);
    const TrajectoryPoint l = v->at(tv - 1e-12), r = v->at(tv + 1e-12);
    CHECK_THAT(Mat(l.velocity), WithinAbsMatrix(r.velocity, 1e-9));
    CHECK_THAT(Mat(l.acceleration), WithinAbsMatrix(r.acceleration, 1e-9));
  }
  // y rises to 0.5 at t = 1 then falls: an extremum, so the via velocity is zero there.
  CHECK_THAT(v->at(1.0).velocity[1], WithinAbs(0, 1e-14));
  // x rises through 1 at t = 1: the mean chord slope (1/1 + 0.5/0.7) / 2.
  CHECK_THAT(v->at(1.0).velocity[0], WithinRel(0.5 * (1.0 + 0.5 / 0.7), 1e-13));
}

TEST_CASE("set point holds its target with zero derivatives", "[trajectory]") {
  const TrajectoryPtr s = setPoint(TrajectorySpace::Task, v2(1.5, 0.5));
  CHECK(s->duration() == 0);
  CHECK(s->dim() == 2);
  for (double t : {0.0, 10.0}) {
    CHECK_THAT(Mat(s->at(t).position), WithinAbsMatrix(v2(1.5, 0.5), 0));
    CHECK(s->at(t).velocity.isZero(0));
    CHECK(s->at(t).acceleration.isZero(0));
  }
}

TEST_CASE("bad trajectory parameters are clear errors", "[trajectory]") {
  const Vec a = v2(0, 0), b = v2(1, 1);
  CHECK_THROWS_WITH(quintic(TrajectorySpace::Joint, a, b, 0.0),
                    "quintic: 'duration' must be finite and > 0, got 0");
  CHECK_THROWS_WITH(quintic(TrajectorySpace::Joint, a, b, -1.0),
                    "quintic: 'duration' must be finite and > 0, got -1");
  CHECK_THROWS_WITH(quintic(TrajectorySpace::Joint, a, v3(1, 1, 1), 1.0),
                    "quintic: 'from' has 2 values but 'to' has 3; they must match");
  CHECK_THROWS_WITH(straightLine(a, b, std::nan("")), Contains("'duration' must be finite"));
  CHECK_THROWS_WITH(circle(a, 0.0, 1.0), "circle: 'radius' must be finite and > 0, got 0");
  CHECK_THROWS_WITH(circle(a, -0.2, 1.0), "circle: 'radius' must be finite and > 0, got -0.2");
  CHECK_THROWS_WITH(circle(a, 0.2, 0.0), "circle: 'period' must be finite and > 0, got 0");
  CHECK_THROWS_WITH(circle(Vec::Ones(1), 0.2, 1.0), Contains("at least 2 values"));
  CHECK_THROWS_WITH(figureEight(a, 0.0, 0.2, 1.0), "figureEight: 'width' must be finite and > 0, got 0");
  CHECK_THROWS_WITH(setPoint(TrajectorySpace::Joint, Vec()), Contains("'target' must have at least 1 value"));
  CHECK_THROWS_WITH(setPoint(TrajectorySpace::Joint, v2(0, INFINITY)),
                    "setPoint: 'target' must be finite, got inf at index 2");
  CHECK_THROWS_WITH(viaPoints(TrajectorySpace::Task, {a}, {0.0}), Contains("at least 2 points, got 1"));
  CHECK_THROWS_WITH(viaPoints(TrajectorySpace::Task, {a, b}, {0.0}),
                    "viaPoints: 'times' has 1 values but 'points' has 2; they must match");
  CHECK_THROWS_WITH(viaPoints(TrajectorySpace::Task, {a, b, a}, {0.0, 1.0, 1.0}),
                    "viaPoints: times must increase strictly, got 1 then 1 at point 3");
  CHECK_THROWS_WITH(viaPoints(TrajectorySpace::Task, {a, v3(1, 1, 1)}, {0.0, 1.0}),
                    "viaPoints: point 2 has 3 values but point 1 has 2");
}
