#include "triax/rigid/PlatenSystem.hpp"

#include <Simbody.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace triax::rigid {
namespace {

// A stretch of the axial drive at one speed: from time `time`, where the centre was at `z` [m].
struct DriveSegment {
  std::int64_t step = 0;
  double time = 0.0, z = 0.0, speed = 0.0;
};

// The carrier's coordinates (x0, y0, z - d(u (t - t_s))) over the drive's segment s: strain
// control of the platen's centre (one segment, from t0 and z0), or a servo's (a segment from
// every change of speed).
class AxialDrive : public SimTK::Motion::Custom::Implementation {
 public:
  AxialDrive(const Eigen::Vector3d& start, std::shared_ptr<const DriveSegment> segment, const AxialTurns& turns)
      : start_(start), segment_(std::move(segment)), turns_(turns) {}
  Implementation* clone() const override { return new AxialDrive(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override { return SimTK::Motion::Position; }
  void calcPrescribedPosition(const SimTK::State& s, int, SimTK::Real* q) const override {
    q[0] = start_.x();
    q[1] = start_.y();
    const double travel = segment_->speed * (s.getTime() - segment_->time);
    q[2] = segment_->z - (turns_.cycles == 0 ? travel : turns_.displacement(travel));
  }
  void calcPrescribedPositionDot(const SimTK::State& s, int, SimTK::Real* qdot) const override {
    qdot[0] = 0.0;
    qdot[1] = 0.0;
    const double u = segment_->speed;
    qdot[2] = turns_.cycles == 0 ? -u : -u * turns_.direction(u * (s.getTime() - segment_->time));
  }
  void calcPrescribedPositionDotDot(const SimTK::State&, int, SimTK::Real* qdotdot) const override {
    qdotdot[0] = qdotdot[1] = qdotdot[2] = 0.0;
  }

 private:
  Eigen::Vector3d start_;
  std::shared_ptr<const DriveSegment> segment_;  // the platen's, which setAxialSpeed changes
  AxialTurns turns_;
};

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("platen: " + what);
}

void validate(const PlatenSpec& s) {
  require(s.initial_position.allFinite(), "the initial position must be finite");
  require(std::isfinite(s.axial_speed), "the axial speed must be finite");
  require(std::isfinite(s.tilt_inertia) && s.tilt_inertia > 0, "the tilt inertia must be positive");
  require(std::isfinite(s.spin_inertia) && s.spin_inertia > 0 && s.spin_inertia <= 2 * s.tilt_inertia,
          "the spin inertia must be positive and at most twice the tilt inertia (a rigid body's inertia)");
  require(std::isfinite(s.mass) && s.mass > 0, "the mass must be positive");
  require(std::isfinite(s.step) && s.step > 0, "the step must be positive");
  require(std::isfinite(s.start_time), "the start time must be finite");
  require(s.initial_tilt.allFinite() && s.initial_tilt_rate.allFinite(), "the initial tilt must be finite");
  const AxialTurns& t = s.turns;
  require(t.cycles >= 0, "the cycles must be zero or more");
  require(t.cycles == 0 || (std::isfinite(t.low) && std::isfinite(t.high) && t.low >= 0.0 && t.high > t.low),
          "the turning points must be finite, with 0 <= low < high");
}

Eigen::Vector3d toEigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }
SimTK::Vec3 toSimTK(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

double AxialTurns::displacement(double s) const {
  if (cycles == 0 || s <= high) return s;
  const double span = high - low, after = s - high;  // travelled since the first turn
  if (after >= 2.0 * cycles * span) return high;     // the last cycle is over
  const double phase = std::fmod(after, 2.0 * span);
  return phase < span ? high - phase : low + (phase - span);
}

double AxialTurns::direction(double s) const {
  if (cycles == 0 || s < high) return 1.0;
  const double span = high - low, after = s - high;
  if (after >= 2.0 * cycles * span) return 0.0;
  return std::fmod(after, 2.0 * span) < span ? -1.0 : 1.0;
}

class PlatenSystem::Impl {
 public:
  explicit Impl(const PlatenSpec& spec)
      : spec_(spec),
        matter_(system_),
        forces_(system_),
        load_(forces_, matter_),
        carrier_(matter_.Ground(), SimTK::Transform(), SimTK::Body::Massless(), SimTK::Transform()),
        platen_(carrier_, SimTK::Transform(),
                SimTK::Body::Rigid(SimTK::MassProperties(
                    spec.mass, SimTK::Vec3(0),
                    SimTK::Inertia(spec.tilt_inertia, spec.tilt_inertia, spec.spin_inertia))),
                SimTK::Transform()) {
    *segment_ = specSegment();
    SimTK::Motion::Custom(carrier_, new AxialDrive(spec.initial_position, segment_, spec.turns));
    system_.realizeTopology();
    SimTK::State s = system_.getDefaultState();
    for (int k = 0; k < 2; ++k) {
      platen_.setOneQ(s, k, spec.initial_tilt[k]);
      platen_.setOneU(s, k, spec.initial_tilt_rate[k]);
    }
    start(s, 0);
  }

  // Takes the state as the one at step `step` (construction and restore): its prescribed
  // coordinates and speeds put where the drive (and the lock) say.
  void start(SimTK::State& s, std::int64_t step) {
    step_ = step;
    s.setTime(timeOf(step));
    if (!spec_.tilt) platen_.lock(s, SimTK::Motion::Position);
    state_s_ = s;
    system_.realize(state_s_, SimTK::Stage::Time);
    system_.prescribeQ(state_s_);
    system_.realize(state_s_, SimTK::Stage::Position);
    system_.prescribeU(state_s_);
    system_.realize(state_s_, SimTK::Stage::Velocity);
    report(state_s_);
    state_.applied_force.setZero();
    state_.applied_torque.setZero();
    state_.drive_load.setZero();
    state_.lock_load.setZero();
  }

  // One step of Simbody's semi-explicit Euler, as its SemiExplicitEulerIntegrator takes it for a
  // system without constraints (whose projections then change nothing): u1 = u0 + h udot(t0),
  // q1 = q0 + h N(q0) u1, the prescribed coordinates from the drive. Written out because the
  // integrator's event handling and its extra realizations cost more than the step itself.
  void step(const Eigen::Vector3d& force, const Eigen::Vector3d& torque) {
    require(force.allFinite() && torque.allFinite(), "the load at step " + std::to_string(step_) + " is not finite");
    SimTK::State& s = state_s_;
    load_.setOneBodyForce(s, platen_, SimTK::SpatialVec(toSimTK(torque), toSimTK(force)));
    system_.realize(s, SimTK::Stage::Acceleration);
    // What the drive and the lock carry under this load, at the start of the step.
    SimTK::Vector motion_forces;
    matter_.findMotionForces(s, motion_forces);
    const int cu = carrier_.getFirstUIndex(s), pu = platen_.getFirstUIndex(s);
    const Eigen::Vector3d drive{motion_forces[cu], motion_forces[cu + 1], motion_forces[cu + 2]};
    const Eigen::Vector2d lock{motion_forces[pu], motion_forces[pu + 1]};
    const double t0 = s.getTime(), t1 = timeOf(step_ + 1), h = t1 - t0;
    const SimTK::Vector q0 = s.getQ(), u0 = s.getU(), udot0 = s.getUDot();
    s.updU() = u0 + h * udot0;
    s.updTime() = t1;
    system_.realize(s, SimTK::Stage::Position);  // old q, new t
    system_.prescribeU(s);
    SimTK::Vector qdot(s.getNQ());
    system_.multiplyByN(s, s.getU(), qdot);
    s.updQ() = q0 + h * qdot;
    system_.prescribeQ(s);
    system_.realize(s, SimTK::Stage::Position);
    system_.prescribeU(s);
    system_.realize(s, SimTK::Stage::Velocity);
    ++step_;
    report(s);
    state_.applied_force = force;
    state_.applied_torque = torque;
    state_.drive_load = drive;
    state_.lock_load = lock;
  }

  void setAxialSpeed(double speed) {
    require(std::isfinite(speed), "the axial speed must be finite");
    require(spec_.turns.cycles == 0, "a drive with turns has its speed from the spec");
    // The centre's z now, on the segment that brought it here (what the state holds).
    *segment_ = {step_, timeOf(step_), state_.position.z(), speed};
    driven_ = true;
  }
  double axialSpeed() const { return segment_->speed; }

  PlatenCheckpoint checkpoint() const {
    const SimTK::State& s = state_s_;
    PlatenCheckpoint c;
    c.step = step_;
    c.q.assign(&s.getQ()[0], &s.getQ()[0] + s.getNQ());
    c.u.assign(&s.getU()[0], &s.getU()[0] + s.getNU());
    if (driven_) c.drive = {static_cast<double>(segment_->step), segment_->z, segment_->speed};
    return c;
  }

  void restore(const PlatenCheckpoint& c) {
    SimTK::State s = system_.getDefaultState();
    require(c.q.size() == static_cast<std::size_t>(s.getNQ()) && c.u.size() == static_cast<std::size_t>(s.getNU()),
            "the checkpoint does not fit this platen model");
    require(c.drive.empty() || (c.drive.size() == 3 && spec_.turns.cycles == 0),
            "the checkpoint's drive does not fit this platen model");
    driven_ = !c.drive.empty();
    if (driven_) {
      const auto first = static_cast<std::int64_t>(c.drive[0]);
      *segment_ = {first, timeOf(first), c.drive[1], c.drive[2]};
    } else {
      *segment_ = specSegment();
    }
    for (int k = 0; k < s.getNQ(); ++k) s.updQ()[k] = c.q[static_cast<std::size_t>(k)];
    for (int k = 0; k < s.getNU(); ++k) s.updU()[k] = c.u[static_cast<std::size_t>(k)];
    start(s, c.step);
  }

  const PlatenState& state() const { return state_; }
  const PlatenSpec& spec() const { return spec_; }

 private:
  // Times are computed from the step count, never accumulated: the prescribed z is then exact.
  double timeOf(std::int64_t step) const { return spec_.start_time + static_cast<double>(step) * spec_.step; }
  // The drive as the spec gives it: from t0 and z0 at the axial speed.
  DriveSegment specSegment() const { return {0, spec_.start_time, spec_.initial_position.z(), spec_.axial_speed}; }

  void report(const SimTK::State& s) {
    system_.realize(s, SimTK::Stage::Velocity);
    state_.step = step_;
    state_.time = s.getTime();
    state_.position = toEigen(platen_.getBodyOriginLocation(s));
    const SimTK::Quaternion q = platen_.getBodyRotation(s).convertRotationToQuaternion();
    state_.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    state_.velocity = toEigen(platen_.getBodyOriginVelocity(s));
    state_.angular_velocity = toEigen(platen_.getBodyAngularVelocity(s));
    state_.tilt = {platen_.getOneQ(s, 0), platen_.getOneQ(s, 1)};
  }

  PlatenSpec spec_;
  SimTK::MultibodySystem system_;
  SimTK::SimbodyMatterSubsystem matter_;
  SimTK::GeneralForceSubsystem forces_;
  SimTK::Force::DiscreteForces load_;
  SimTK::MobilizedBody::Translation carrier_;
  SimTK::MobilizedBody::Universal platen_;
  SimTK::State state_s_;  // at step_
  std::int64_t step_ = 0;
  PlatenState state_;
  std::shared_ptr<DriveSegment> segment_ = std::make_shared<DriveSegment>();  // the axial drive's
  bool driven_ = false;  // setAxialSpeed has set the segment
};

PlatenSystem::PlatenSystem(const PlatenSpec& spec) {
  validate(spec);
  impl_ = std::make_unique<Impl>(spec);
}
PlatenSystem::~PlatenSystem() = default;
PlatenSystem::PlatenSystem(PlatenSystem&&) noexcept = default;
PlatenSystem& PlatenSystem::operator=(PlatenSystem&&) noexcept = default;

void PlatenSystem::step(const Eigen::Vector3d& force, const Eigen::Vector3d& torque) { impl_->step(force, torque); }
void PlatenSystem::setAxialSpeed(double speed) { impl_->setAxialSpeed(speed); }
double PlatenSystem::axialSpeed() const { return impl_->axialSpeed(); }
const PlatenState& PlatenSystem::state() const { return impl_->state(); }
const PlatenSpec& PlatenSystem::spec() const { return impl_->spec(); }
PlatenCheckpoint PlatenSystem::checkpoint() const { return impl_->checkpoint(); }
void PlatenSystem::restore(const PlatenCheckpoint& c) { impl_->restore(c); }

}  // namespace triax::rigid
