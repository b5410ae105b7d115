#pragma once
// The upper platen as a Simbody multibody system (the only part of triax that includes Simbody,
// and only in its source file).
//
// Model: a massless carrier on a Translation mobilizer from Ground whose three coordinates are
// prescribed at position level, (x0, y0, z0 - d(u (t - t0))), d the displacement down after a
// travel s (AxialTurns: d = s, or a path between two turning points); on it the platen on a Universal
// mobilizer (tilt about x, then about the new y; no spin about the vertical). Tilt off locks the
// Universal at its angles, so one model serves both. The platen's frame has its origin at the
// centre of its contact face (the tilt pivot and its mass centre) and its z axis along the
// platen's axis; the grains are on its -z side.
//
// Stepping: Simbody's fixed-step semi-explicit Euler, u(t+h) = u(t) + h udot(q(t), u(t)),
// q(t+h) = q(t) + h N u(t+h): the leap-frog of the grains, so the speeds the platen reports after
// a step are the ones that carried it over that step. The load is held for the whole step.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

namespace triax::rigid {

// Where the axial drive turns: it comes down to `high` (displacement down from the start [m]), then
// goes up to `low` and down to `high` again, `cycles` times, and stays there. cycles 0: no turns
// (d = s: down at the axial speed for ever).
struct AxialTurns {
  double low = 0.0, high = 0.0;  // [m]
  int cycles = 0;
  // The displacement down after a travel s [m], and the direction of the motion there (+1 down,
  // -1 up, 0 at rest after the last cycle).
  double displacement(double s) const;
  double direction(double s) const;
  double travel() const { return high + 2.0 * cycles * (high - low); }  // to the end of the last cycle [m]
};

struct PlatenSpec {
  Eigen::Vector3d initial_position = Eigen::Vector3d::Zero();  // centre of the contact face at t0 [m]
  double axial_speed = 0.0;   // u [m/s]: the centre follows z0 - d(u (t - t0))
  AxialTurns turns;           // d (no turns: d(s) = s)
  bool tilt = true;           // free to tilt about horizontal axes; false: locked level
  double tilt_inertia = 1e-7; // about any horizontal axis through the centre [kg m^2] (the paper's)
  // About the axis: the spin is locked, so it never enters the motion; a thin disc's 2 I.
  double spin_inertia = 2e-7;  // [kg m^2]
  double mass = 3.3e-3;        // [kg]: a disc of the sample's radius with the tilt inertia; the
                               // axial motion is prescribed, so it enters only the drive force
  double step = 1e-6;          // fixed step h [s]
  double start_time = 0.0;     // t0 [s]
  Eigen::Vector2d initial_tilt = Eigen::Vector2d::Zero();       // Universal angles at t0 [rad]
  Eigen::Vector2d initial_tilt_rate = Eigen::Vector2d::Zero();  // their rates over the step before t0 [rad/s]
};

struct PlatenState {
  std::int64_t step = 0;
  double time = 0.0;                       // t0 + step h [s]
  Eigen::Vector3d position;                // centre of the contact face [m]
  Eigen::Quaterniond orientation;          // platen frame -> ground
  Eigen::Vector3d velocity;                // of the centre over the last step [m/s]
  Eigen::Vector3d angular_velocity;        // ground frame, over the last step [rad/s]
  Eigen::Vector2d tilt;                    // Universal angles: about x, then about the new y [rad]
  Eigen::Vector3d applied_force;           // load of the last step, at the centre, ground frame [N]
  Eigen::Vector3d applied_torque;          // about the centre, ground frame [N m]
  // What the platen put on its axial drive in the last step, the drive pushing back the opposite
  // to keep it on its path (ground frame [N]): at constant speed, the applied force. Its z is the
  // measured axial load.
  Eigen::Vector3d drive_load;
  // Tilt off: the torque the platen put on its lock about the two Universal axes [N m] (at rest,
  // the applied torque's horizontal part); zero with tilt on.
  Eigen::Vector2d lock_load;
};

// The whole dynamic state, for checkpoints: restore() continues bit for bit.
struct PlatenCheckpoint {
  std::int64_t step = 0;
  std::vector<double> q, u;
  // The axial drive's segment since setAxialSpeed (its first step, the centre's z there [m], the
  // speed [m/s]); empty while the drive follows the spec.
  std::vector<double> drive;
  bool operator==(const PlatenCheckpoint& o) const { return step == o.step && q == o.q && u == o.u && drive == o.drive; }
};

class PlatenSystem {
 public:
  // Throws std::invalid_argument for a spec that is not finite or positive where it must be.
  explicit PlatenSystem(const PlatenSpec& spec);
  ~PlatenSystem();
  PlatenSystem(PlatenSystem&&) noexcept;
  PlatenSystem& operator=(PlatenSystem&&) noexcept;

  // One step of length h under a load at the centre (ground frame), held over the step.
  void step(const Eigen::Vector3d& force, const Eigen::Vector3d& torque);
  // From the next step on the centre comes down at `speed` [m/s] (negative: up) from where it is
  // now: stress control's servo. Not with turns. Throws std::invalid_argument for a speed that
  // is not finite.
  void setAxialSpeed(double speed);
  double axialSpeed() const;  // the drive's speed now [m/s]

  const PlatenState& state() const;
  const PlatenSpec& spec() const;

  PlatenCheckpoint checkpoint() const;
  // Throws std::invalid_argument if the checkpoint does not fit this model.
  void restore(const PlatenCheckpoint& checkpoint);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace triax::rigid
