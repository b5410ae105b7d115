// The Simbody platen alone, against its analytic dynamics: tilt under a constant torque, the
// prescribed axial path, the locked tilt and its reaction, the drive's load, checkpoints.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "triax/rigid/PlatenSystem.hpp"

using namespace triax::rigid;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

PlatenSpec paperPlaten(bool tilt) {
  PlatenSpec s;
  s.initial_position = {1e-4, -2e-4, 46e-3};
  s.axial_speed = 0.01;  // test A's 10 mm/s
  s.tilt = tilt;
  return s;
}

}  // namespace

TEST_CASE("Tilt under a constant torque: theta = tau t^2 / (2 I)", "[platen]") {
  // At rest at t = 0 in the leap-frog sense: the rate over the step before t = 0 is -tau h / (2 I),
  // so that the rate at t = 0 (the mean of the two half steps) is zero.
  const double tau = 2e-6;  // [N m]: 0.02 rad after 2000 steps
  for (int axis = 0; axis < 2; ++axis) {
    DYNAMIC_SECTION("about " << (axis == 0 ? "x" : "y")) {
      PlatenSpec spec = paperPlaten(true);
      spec.initial_tilt_rate[axis] = -tau * spec.step / (2 * spec.tilt_inertia);
      PlatenSystem platen(spec);
      Vector3d torque = Vector3d::Zero();
      torque[axis] = tau;
      double worst = 0.0;
      for (int n = 1; n <= 2000; ++n) {
        platen.step(Vector3d::Zero(), torque);
        const double t = platen.state().time - spec.start_time;
        const double exact = tau * t * t / (2 * spec.tilt_inertia);
        worst = std::max(worst, std::abs(platen.state().tilt[axis] / exact - 1.0));
        REQUIRE(platen.state().tilt[1 - axis] == 0.0);
      }
      CHECK(worst < 1e-6);
      INFO("worst relative error " << worst);
      CHECK(worst < 1e-10);  // the leap-frog is exact for a constant torque, to round-off
      // The body turned about the axis by that angle: its angular velocity is the rate.
      const PlatenState& s = platen.state();
      CHECK(s.angular_velocity[axis] ==
            Approx(tau * (s.time - spec.start_time - 0.5 * spec.step) / spec.tilt_inertia).epsilon(1e-10));
      const Eigen::AngleAxisd turn(s.orientation);
      CHECK(turn.angle() == Approx(std::abs(s.tilt[axis])).epsilon(1e-12));
      CHECK(std::abs(turn.axis()[axis]) == Approx(1.0).epsilon(1e-12));
    }
  }
}

TEST_CASE("The prescribed axial path is followed exactly, and the drive carries the applied force", "[platen]") {
  for (const bool tilt : {true, false}) {
    DYNAMIC_SECTION("tilt " << (tilt ? "on" : "off")) {
      const PlatenSpec spec = paperPlaten(tilt);
      PlatenSystem platen(spec);
      std::mt19937_64 random(7);
      std::uniform_real_distribution<double> load(-1.0, 1.0);
      for (int n = 1; n <= 1000; ++n) {
        const Vector3d force{load(random), load(random), 50 * load(random)};
        const Vector3d torque{1e-6 * load(random), 1e-6 * load(random), 0.0};
        platen.step(force, torque);
        const PlatenState& s = platen.state();
        REQUIRE(s.step == n);
        REQUIRE(s.time == spec.start_time + n * spec.step);
        REQUIRE(s.position.x() == spec.initial_position.x());
        REQUIRE(s.position.y() == spec.initial_position.y());
        REQUIRE(s.position.z() == spec.initial_position.z() - spec.axial_speed * (s.time - spec.start_time));
        REQUIRE(s.velocity == Vector3d(0, 0, -spec.axial_speed));
        // Constant speed: the drive pushes back exactly what is applied (the pivot is the mass
        // centre, so tilting asks nothing of it).
        REQUIRE((s.drive_load - force).norm() <= 1e-12 * force.norm());
        REQUIRE(s.applied_force == force);
        REQUIRE(s.applied_torque == torque);
      }
    }
  }
}

TEST_CASE("With turns the drive goes between its turning points at the axial speed, then rests", "[platen]") {
  // 1e-8 m a step: down 100 steps to high = 1 um, then up 60 steps to low = 0.4 um and down
  // again, twice, then at rest at high. A walker that moves one step's travel a step and turns
  // at the points is the path's oracle.
  PlatenSpec spec = paperPlaten(true);
  spec.turns = {0.4e-6, 1e-6, 2};
  CHECK(spec.turns.travel() == Approx(3.4e-6).epsilon(1e-15));
  PlatenSystem platen(spec);
  const double per_step = spec.axial_speed * spec.step;  // [m]
  int walker = 0, direction = 1, turns = 0;               // in steps of travel
  bool resting = false;
  for (int n = 1; n <= 400; ++n) {
    platen.step(Vector3d(0, 0, 5.0), Vector3d::Zero());
    if (!resting) walker += direction;
    const bool arrived = turns == 4 && walker == 100;  // high after two cycles: the end
    const bool turning = !arrived && ((direction == 1 && walker == 100) || (direction == -1 && walker == 40));
    if (turning) direction = -direction, ++turns;
    const PlatenState& s = platen.state();
    INFO("step " << n);
    REQUIRE(std::abs(s.position.z() - (spec.initial_position.z() - walker * per_step)) < 1e-14);
    if (!turning && !arrived) REQUIRE(s.velocity.z() == (resting ? 0.0 : -direction * spec.axial_speed));
    resting = resting || arrived;
    REQUIRE(s.drive_load.z() == Approx(5.0).epsilon(1e-12));
  }
  CHECK(turns == 4);
  CHECK(resting);
  spec.turns = {1e-6, 1e-6, 1};
  CHECK_THROWS_WITH(PlatenSystem(spec), Catch::Contains("0 <= low < high"));
}

TEST_CASE("Tilt off: the platen stays level under any torque and the lock carries it", "[platen]") {
  const PlatenSpec spec = paperPlaten(false);
  PlatenSystem platen(spec);
  std::mt19937_64 random(11);
  std::uniform_real_distribution<double> load(-1e-3, 1e-3);
  for (int n = 0; n < 1000; ++n) {
    const Vector3d torque{load(random), load(random), load(random)};
    platen.step(Vector3d(0, 0, -10.0), torque);
    const PlatenState& s = platen.state();
    REQUIRE(s.tilt == Vector2d::Zero());
    REQUIRE(s.orientation.w() == 1.0);
    REQUIRE(s.orientation.vec() == Vector3d::Zero());
    REQUIRE(s.angular_velocity == Vector3d::Zero());
    // The lock's load about the horizontal axes is the applied torque.
    REQUIRE(std::abs(s.lock_load.x() - torque.x()) <= 1e-12 * torque.norm());
    REQUIRE(std::abs(s.lock_load.y() - torque.y()) <= 1e-12 * torque.norm());
  }
  // With tilt on, the same torque leaves the lock idle and tilts the platen.
  PlatenSystem free_platen(paperPlaten(true));
  free_platen.step(Vector3d::Zero(), Vector3d(1e-6, 0, 0));
  CHECK(free_platen.state().lock_load == Vector2d::Zero());
  CHECK(free_platen.state().tilt.x() > 0.0);
}

TEST_CASE("A restored checkpoint continues bit for bit", "[platen]") {
  const PlatenSpec spec = paperPlaten(true);
  auto loadAt = [](int n) {
    return std::pair{Vector3d(0, 0, -1.0 - 1e-3 * n), Vector3d(1e-7 * std::sin(0.01 * n), 2e-7 * std::cos(0.013 * n), 0)};
  };
  PlatenSystem straight(spec);
  for (int n = 0; n < 500; ++n) straight.step(loadAt(n).first, loadAt(n).second);
  const PlatenCheckpoint saved = straight.checkpoint();
  for (int n = 500; n < 1000; ++n) straight.step(loadAt(n).first, loadAt(n).second);

  PlatenSystem resumed(spec);
  resumed.restore(saved);
  CHECK(resumed.state().step == 500);
  for (int n = 500; n < 1000; ++n) resumed.step(loadAt(n).first, loadAt(n).second);
  const PlatenState &a = straight.state(), &b = resumed.state();
  CHECK(a.step == b.step);
  CHECK(a.time == b.time);
  CHECK(a.position == b.position);
  CHECK(a.tilt == b.tilt);
  CHECK(a.angular_velocity == b.angular_velocity);
  CHECK(a.orientation.coeffs() == b.orientation.coeffs());
  CHECK(a.tilt.x() != 0.0);

  PlatenCheckpoint wrong = saved;
  wrong.q.pop_back();
  CHECK_THROWS_WITH(resumed.restore(wrong), Catch::Contains("does not fit"));
}

TEST_CASE("A servo's speeds: the centre moves at each from where it is, and a checkpoint keeps the segment",
          "[platen]") {
  // Speeds changed every 37 steps between -0.01 and 0.02 m/s: the centre's z is the sum of speed
  // times step over the steps (to round-off), its velocity the speed of the step.
  const PlatenSpec spec = paperPlaten(true);
  PlatenSystem platen(spec), resumed(spec);
  double z = spec.initial_position.z(), speed = spec.axial_speed;
  PlatenCheckpoint saved;
  for (int n = 1; n <= 400; ++n) {
    if (n % 37 == 0) {
      speed = 0.02 * std::sin(0.1 * n) + 0.005;
      platen.setAxialSpeed(speed);
    }
    if (n == 200) saved = platen.checkpoint();
    platen.step(Vector3d(0, 0, 1.0), Vector3d::Zero());
    z -= speed * spec.step;
    INFO("step " << n);
    REQUIRE(platen.state().position.z() == Approx(z).margin(1e-15));
    REQUIRE(platen.state().velocity.z() == -speed);
    REQUIRE(platen.axialSpeed() == speed);
  }
  REQUIRE(saved.drive.size() == 3);
  resumed.restore(saved);
  for (int n = 200; n <= 400; ++n) {
    if (n % 37 == 0 && n != 200) resumed.setAxialSpeed(0.02 * std::sin(0.1 * n) + 0.005);
    resumed.step(Vector3d(0, 0, 1.0), Vector3d::Zero());
  }
  CHECK(resumed.state().position == platen.state().position);
  CHECK(resumed.checkpoint() == platen.checkpoint());
  // The spec's drive saves no segment, and a drive with turns takes no speed.
  CHECK(PlatenSystem(spec).checkpoint().drive.empty());
  PlatenSpec turning = spec;
  turning.turns = {1e-6, 2e-6, 1};
  PlatenSystem cyclic(turning);
  CHECK_THROWS_WITH(cyclic.setAxialSpeed(0.01), Catch::Contains("turns"));
  CHECK_THROWS_WITH(platen.setAxialSpeed(std::nan("")), Catch::Contains("finite"));
}

TEST_CASE("Bad platen input is refused with the problem named", "[platen]") {
  PlatenSpec spec = paperPlaten(true);
  spec.tilt_inertia = -1e-7;
  CHECK_THROWS_WITH(PlatenSystem(spec), Catch::Contains("tilt inertia must be positive"));
  spec = paperPlaten(true);
  spec.step = 0.0;
  CHECK_THROWS_WITH(PlatenSystem(spec), Catch::Contains("step must be positive"));
  spec = paperPlaten(true);
  spec.axial_speed = std::nan("");
  CHECK_THROWS_WITH(PlatenSystem(spec), Catch::Contains("axial speed must be finite"));
  PlatenSystem platen(paperPlaten(true));
  CHECK_THROWS_WITH(platen.step(Vector3d(0, 0, std::nan("")), Vector3d::Zero()), Catch::Contains("not finite"));
}
