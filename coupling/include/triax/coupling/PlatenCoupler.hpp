#pragma once
// The fixed-step coupler between the granular core and the Simbody platen: the only code that
// knows both. One coupled step, from the state at time t (grains at x(t) with v(t - h/2), the
// platen at q(t) with u(t - h/2), and the grains' load on the platen L(t) from the last force
// pass):
//   1. hand L(t), plus any extra load, to Simbody (force at the platen's centre, torque about it);
//   2. Simbody advances the platen one step h: u(t + h/2) = u + h udot(L(t)), q(t + h) = q + h u;
//   3. hand the pose q(t + h) and the speeds u(t + h/2) to the granular core as the contact plane
//      of the coming step (Simulation::setPlanePose);
//   4. the granular core advances one step: grains to x(t + h) with v(t + h/2), the plane already
//      at its pose of t + h, and sums the new load L(t + h) about the plane's point (the centre).
// Grains and platen thus share one leap-frog: both move from t to t + h under the forces of t.
// Steps 1-3 of the next step run while the granular core ends this one (its membrane forces
// still being added to the nodes on the other threads), as soon as L(t + h) is complete.
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>

#include "triax/granular/Simulation.hpp"
#include "triax/rigid/PlatenSystem.hpp"

namespace triax::coupling {

// A load on the platen: force at its centre and torque about it, ground frame.
struct PlatenLoad {
  Vec3 force;   // [N]
  Vec3 torque;  // [N m]
};

// A load on the platen besides the grains' (a test's spring, an applied moment), from the
// platen's state at the start of the step.
using ExtraLoad = std::function<PlatenLoad(const rigid::PlatenState&)>;

// A servo on the platen's axial speed: from the grains' state after a step and the platen's, the
// speed of the next step [m/s, down] (rigid::PlatenSystem::setAxialSpeed), or none to keep it.
// Rank 0 alone runs it, where the platen steps.
using SpeedControl = std::function<std::optional<double>(const Simulation&, const rigid::PlatenState&)>;

class PlatenCoupler {
 public:
  // Plane `plane` of `sim` becomes the platen's contact face. The platen must start where the
  // plane is (its centre on the plane's point, its -z axis along the plane's normal) at the
  // simulation's time, with the simulation's time step. Throws InputError otherwise.
  PlatenCoupler(Simulation sim, std::size_t plane, rigid::PlatenSystem platen);

  void advance(std::int64_t steps = 1);
  void setExtraLoad(ExtraLoad load) { extra_ = std::move(load); }
  void setSpeedControl(SpeedControl control) { speed_control_ = std::move(control); }

  Simulation& granular() { return sim_; }
  const Simulation& granular() const { return sim_; }
  const rigid::PlatenSystem& platen() const { return platen_; }
  rigid::PlatenSystem& platen() { return platen_; }
  std::size_t plane() const { return plane_; }

  // The load handed to Simbody in the last step.
  const PlatenLoad& lastLoad() const { return last_load_; }
  // Wall-clock seconds spent in steps 1-3 (Simbody and the exchange) since construction.
  double couplingSeconds() const { return coupling_seconds_; }

 private:
  void stepPlaten();  // steps 1-3

  Simulation sim_;
  std::size_t plane_;
  rigid::PlatenSystem platen_;
  ExtraLoad extra_;
  SpeedControl speed_control_;
  PlatenLoad last_load_;
  double coupling_seconds_ = 0.0;
};

// The pose of the platen's contact face as the granular core takes it.
PlanePose planePoseOf(const rigid::PlatenState& platen);

}  // namespace triax::coupling
