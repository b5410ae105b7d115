#include "triax/scenarios/Preparation.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <optional>
#include <random>
#include <span>
#include <string>

#include "triax/granular/Error.hpp"
#include "triax/granular/Simulation.hpp"
#include "triax/scenarios/RandomPlacement.hpp"

namespace triax {
namespace {

// Grains in id order, whatever order the simulation keeps them in.
BodyStore grainsById(const BodyStore& bodies) {
  std::vector<std::size_t> order(bodies.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bodies.id[a] < bodies.id[b]; });
  BodyStore sorted;
  for (const std::size_t i : order) sorted.add(bodies.spec(i));
  return sorted;
}

// FIRE, the fast inertial relaxation engine (Bitzek, Koskinen, Gahler, Moseler, Gumbsch, PRL 97,
// 170201, 2006), mass-weighted (coordinates sqrt(m) x, so a heavy platen and light grains share one
// descent). Every step, with P the power of the forces on grains and platen: P > 0: v <- (1 - a) v +
// a (|w| / |g|) F / m, with |w|^2 = sum m v^2 and |g|^2 = sum F^2 / m, and after kDelay such steps
// in a row a <- a kShrink and dt <- min(dt kGrow, dt_max); P <= 0: every velocity 0, a back to
// kStart, dt <- dt kCut (not below the model's).
struct Fire {
  static constexpr double kStart = 0.1, kShrink = 0.99, kGrow = 1.1, kCut = 0.5;
  static constexpr int kDelay = 5;
  double alpha = kStart;
  int downhill = 0;  // steps in a row with P > 0

  void step(Simulation& sim, double power, double platen_force, double& v_platen, double platen_mass, double dt_min,
            double dt_max) {
    if (!(power > 0.0)) {
      v_platen = 0.0;
      sim.scaleVelocities(0.0);
      alpha = kStart;
      downhill = 0;
      sim.setTimeStep(std::max(dt_min, kCut * sim.model().dt));
      return;
    }
    const Simulation::MotionNorms norms = sim.calcMassWeightedNorms();
    const double w2 = norms.velocity2 + platen_mass * v_platen * v_platen;
    const double g2 = norms.force2 + platen_force * platen_force / platen_mass;
    if (g2 > 0.0) {
      const double toward = alpha * std::sqrt(w2 / g2);
      sim.steerVelocities(1.0 - alpha, toward);
      v_platen = (1.0 - alpha) * v_platen + toward * platen_force / platen_mass;
    }
    if (++downhill > kDelay) {
      alpha *= kShrink;
      sim.setTimeStep(std::min(dt_max, kGrow * sim.model().dt));
    }
  }
};

double grainVolume(std::span<const double> radii) {
  double v = 0.0;
  for (const double r : radii) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return v;
}

// The grains' radii in id order, the first draws of the placement's generator.
std::vector<double> drawRadii(const TriaxialConfig& config, std::mt19937_64& rng) {
  const std::vector<double> diameters =
      drawDiameters(config.grains.count, config.grains.diameter_mean, config.grains.diameter_sd, rng);
  std::vector<double> radii(diameters.size());
  std::transform(diameters.begin(), diameters.end(), radii.begin(), [](double d) { return 0.5 * d; });
  return radii;
}

// The grains at random places in the cylinder of height h, moving down at v0 z / h.
BodyStore placeGrains(const TriaxialConfig& config, double h) {
  const PreparationParams& p = config.preparation;
  std::mt19937_64 rng(p.seed);
  const std::vector<double> radii = drawRadii(config, rng);
  const std::vector<Vec3> x = placeInCylinder(radii, config.radius(), h, p.max_overlap, rng);
  BodyStore grains;
  for (std::size_t k = 0; k < x.size(); ++k) {
    SphereSpec s;
    s.id = static_cast<std::int64_t>(k);
    s.position = x[k];
    s.radius = radii[k];
    s.density = config.grains.density;
    s.velocity = {0.0, 0.0, -p.v0 * x[k].z / h};
    grains.add(s);
  }
  return grains;
}

// The compaction's walls: the bottom platen, the top one coming down at v0 from h, the cylinder;
// no gravity; the grains' friction `friction`.
Model compactionModel(const TriaxialConfig& config, double friction, double h) {
  Model model = config.model;
  model.contact.mu = friction;  // the paper's: 0, friction off during the preparation
  model.gravity = {};
  model.planes = {{"bottom", {0, 0, 0}, {0, 0, 1}, {}}, {"top", {0, 0, h}, {0, 0, -1}, {0, 0, -config.preparation.v0}}};
  model.cylinder = CylinderWall{{0, 0, 0}, {0, 0, 1}, config.radius()};
  return model;
}

// FIRE's largest step: with friction also a twelfth of the period of the stiffest tangential
// contact (two of the lightest grains, spring k_t, mobility 7/m): at a fifth of it the tangential
// modes went unstable and FIRE kept restarting (docs/model.md).
double fireLargestStep(const TriaxialConfig& config, const Model& model, const BodyStore& grains) {
  double dt_max = config.preparation.fire_dt_max;
  if (model.contact.mu > 0.0) {
    const double r_min = *std::min_element(grains.radius.begin(), grains.radius.end());
    const double m_min = config.grains.density * 4.0 / 3.0 * std::numbers::pi * r_min * r_min * r_min;
    const double period = 2.0 * std::numbers::pi * std::sqrt(m_min / (7.0 * model.contact.kt));
    dt_max = std::max(model.dt, std::min(dt_max, period / 12.0));
  }
  return dt_max;
}

// Compacting until jammed; then relaxing (FIRE or quench) and free windows of the paper's
// dynamics, which alone can end the preparation.
enum class Phase { Compacting, Relaxing, Free };

// The phase after a check that did not end the preparation; a free window runs at the paper's
// time step dt.
Phase nextPhase(Phase phase, const PreparationParams& p, bool stabilising, double coordination, bool at_rest,
                std::int64_t step, double dt, Simulation& sim, Fire& fire, PreparationReport& report) {
  using Relaxation = PreparationParams::Relaxation;
  if (phase == Phase::Compacting) {
    if (stabilising && p.relaxation != Relaxation::None && coordination >= p.relax_from_coordination) {
      report.relax_from_step = step;
      return Phase::Relaxing;
    }
    return phase;
  }
  if (p.relaxation == Relaxation::Fire) {  // FIRE until at rest; a free window confirms it
    if (phase == Phase::Relaxing && at_rest) {
      sim.setTimeStep(dt);
      ++report.free_windows;
      return Phase::Free;
    }
    if (phase == Phase::Free) fire = {};
    return Phase::Relaxing;
  }
  // quench: windows alternate
  report.free_windows += phase == Phase::Relaxing;
  return phase == Phase::Relaxing ? Phase::Free : Phase::Relaxing;
}

// The prepared grains by id between the platens where they stand, and the packing's numbers
// (on a job of several ranks, rank 0's, on every rank). Collective.
PreparedSample collectSample(Simulation& sim, const TriaxialConfig& config, double grain_volume,
                             PreparationReport& report) {
  const double R = config.radius(), n = static_cast<double>(config.grains.count);
  PreparedSample sample;
  sample.config = config;
  sim.syncBodies();
  const BodyStore all = sim.gatherBodies();
  sample.grains = grainsById(all);
  sample.bottom_z = sim.planes()[kBottomPlaten].point.z;
  sample.top_z = sim.planes()[kTopPlaten].point.z;
  report.height = sample.top_z - sample.bottom_z;
  report.solid_fraction = grain_volume / (std::numbers::pi * R * R * report.height);
  report.mean_coordination = 2.0 * static_cast<double>(sim.pairContactCount()) / n;
  std::array<double, 1> rattlers{0.0};
  for (std::size_t i = 0; i < all.size(); ++i) rattlers[0] += all.contactCount(i) == 0 ? 1.0 : 0.0;
  if (RankLink* link = sim.rankLink()) {
    link->broadcast(rattlers, 0);
    broadcastBodies(*link, sample.grains);
  }
  report.rattler_fraction = rattlers[0] / n;
  return sample;
}

// One preparation with the grains' friction `friction` while they are compacted.
PreparedSample compact(const TriaxialConfig& config, double friction, int threads, RankLink* link,
                       PreparationReport& report, const std::function<void(const PreparationProgress&)>& progress) {
  const PreparationParams& p = config.preparation;
  const double h = p.height_factor * config.sample.height;
  const Model model = compactionModel(config, friction, h);
  const BodyStore placed = placeGrains(config, h);  // every rank places them alike
  const double fire_dt_max = fireLargestStep(config, model, placed), grain_volume = grainVolume(placed.radius);
  Simulation sim = startJob(model, placed, link, threads);

  const double force_s = config.stabilisingForce();
  const double n = static_cast<double>(config.grains.count);
  double v_top = -p.v0;
  bool stabilising = false;
  Phase phase = Phase::Compacting;
  Fire fire;
  double push_sum = 0.0;  // the grains' push on the platen, summed since the last check [N]
  report = {};
  report.initial_height = h;
  report.stabilising_force = force_s;
  const auto start = std::chrono::steady_clock::now();
  for (std::int64_t step = 1;; ++step) {
    sim.advance(1, {}, BodySync::Deferred);  // FIRE reads norms and loads, not the store
    // The upper platen: leap-frog like the grains, v(t + dt/2) = v(t - dt/2) + dt F(t) / M, with
    // F(t) the grains' push at the positions of this step; the plane moves by dt v in the next.
    const double push = sim.planeLoads()[kTopPlaten].force.z;
    const double platen_force = push - (stabilising ? force_s : 0.0);
    push_sum += push;
    v_top += sim.model().dt * platen_force / p.platen_mass;
    if (phase == Phase::Relaxing) {
      const double power = sim.calcContactPower() + platen_force * v_top;
      if (p.relaxation == PreparationParams::Relaxation::Fire) {
        fire.step(sim, power, platen_force, v_top, p.platen_mass, model.dt, fire_dt_max);
      } else if (power < 0.0) {  // quench
        v_top = 0.0;
        sim.scaleVelocities(0.0);
      }
    }
    sim.setPlaneMotion(kTopPlaten, sim.planes()[kTopPlaten].point, {0.0, 0.0, v_top});

    if (step % p.check_every != 0) continue;
    const bool ended_free = phase != Phase::Relaxing;  // the window that ends here ran the paper's dynamics
    if (!stabilising && push_sum / static_cast<double>(p.check_every) >= force_s) {
      stabilising = true;
      report.stabilised_at_step = step;
    }
    push_sum = 0.0;
    const double coordination = 2.0 * static_cast<double>(sim.pairContactCount()) / n;
    const double ke = sim.calcKineticEnergy() / n;
    const bool at_rest = ke < p.kinetic_energy_per_grain && std::abs(v_top) < p.platen_speed;
    const double height = sim.planes()[kTopPlaten].point.z;
    if (stabilising && ended_free && at_rest) {
      report.steps = step;
      report.compaction_friction = friction;
      report.kinetic_energy_per_grain = ke;
      report.platen_speed = std::abs(v_top);
      report.platen_force = push;
      if (progress) progress({step, height, ke, std::abs(v_top), coordination, true, true});
      break;
    }
    phase = nextPhase(phase, p, stabilising, coordination, at_rest, step, model.dt, sim, fire, report);
    if (progress) progress({step, height, ke, std::abs(v_top), coordination, stabilising, phase != Phase::Compacting});
    if (step >= p.max_steps) {
      char why[200];
      std::snprintf(why, sizeof why, " steps (kinetic energy %.3g J per grain, platen speed %.3g m/s)", ke,
                    std::abs(v_top));
      throw InputError("the sample did not settle in preparation.max_steps = " + std::to_string(p.max_steps) + why);
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return collectSample(sim, config, grain_volume, report);
}

}  // namespace

PreparedSample prepareSample(const TriaxialConfig& config, int threads, PreparationReport& report,
                             const std::function<void(const PreparationProgress&)>& progress, RankLink* link) {
  config.validate();
  const PreparationParams& p = config.preparation;
  if (!p.target_height && !p.target_solid_fraction)
    return compact(config, p.compaction_friction, threads, link, report, progress);
  // Density control: the compaction friction that gives the target height, by a search over
  // whole preparations of the same placement (the height grows with the friction): from
  // compaction_friction, halved or doubled until the target is bracketed, then the bracket
  // narrowed by regula falsi (Illinois).
  struct Trial {
    double friction, miss;  // height - target [m]
  };
  std::mt19937_64 rng(p.seed);
  const double grain_volume = grainVolume(drawRadii(config, rng));  // of every trial's grains
  std::vector<Trial> trials;
  std::optional<Trial> low, high;  // the bracket: too dense (miss < 0) and too loose (miss > 0)
  int replaced = 0;                // the end the last trial replaced: -1 low, +1 high
  double friction = p.compaction_friction, steps = 0.0, seconds = 0.0;
  for (int trial = 1;; ++trial) {
    PreparationReport r;
    PreparedSample sample = compact(config, friction, threads, link, r, progress);
    steps += static_cast<double>(r.steps);
    seconds += r.seconds;
    const double target = p.target_height ? *p.target_height
                                          : grain_volume / (std::numbers::pi * sample.radius() * sample.radius() *
                                                            *p.target_solid_fraction);
    const Trial t{friction, r.height - target};
    trials.push_back(t);
    if (std::abs(t.miss) <= p.target_tolerance) {
      report = r;
      report.trials = trial;
      report.steps = static_cast<std::int64_t>(steps);
      report.seconds = seconds;
      return sample;
    }
    if (trial >= p.max_trials) {
      std::string list;
      for (const Trial& x : trials)
        list += " (friction " + std::to_string(x.friction) + ": " + std::to_string(1e3 * x.miss) + " mm)";
      throw InputError("no compaction friction gave the target height within preparation.target_tolerance in " +
                       std::to_string(p.max_trials) + " preparations:" + list);
    }
    // Illinois: an end kept twice in a row has its miss halved, so the bracket closes from both sides.
    const int side = t.miss < 0.0 ? -1 : +1;
    if (side == replaced && (side < 0 ? high : low)) (side < 0 ? high : low)->miss *= 0.5;
    (side < 0 ? low : high) = t;
    replaced = side;
    if (!low) friction *= 0.5;        // too loose, no dense end yet: less friction
    else if (!high) friction *= 2.0;  // too dense, no loose end yet: more friction
    else friction = low->friction + (high->friction - low->friction) * (-low->miss) / (high->miss - low->miss);
  }
}

MembraneSystem withMembrane(const PreparedSample& sample) {
  const TriaxialConfig& c = sample.config;
  MembraneSystem s;
  s.model = c.model;
  s.model.gravity = {};
  s.model.cylinder.reset();
  s.model.plane_friction = c.test.platen_friction;
  s.model.planes = {{"bottom", {0, 0, sample.bottom_z}, {0, 0, 1}, {}}, {"top", {0, 0, sample.top_z}, {0, 0, -1}, {}}};
  s.bodies = sample.grains;
  const std::int64_t first_id = static_cast<std::int64_t>(sample.grains.size());
  CylindricalMembrane m = makeCylindricalMembrane(c.membrane, sample.radius(), sample.bottom_z, sample.top_z, 0.0, 0.0,
                                                  first_id, 0);
  s.carried_by.assign(m.nodes.size(), -1);
  for (std::size_t k = 0; k < m.nodes.size(); ++k) {
    SphereSpec node = m.nodes[k];
    const int ring = static_cast<int>(k) / m.nodes_per_ring;
    if (ring == 0 || ring == m.rings - 1) {
      node.fixed = true;
      s.carried_by[k] = static_cast<int>(ring == 0 ? kBottomPlaten : kTopPlaten);
    }
    s.bodies.add(node);
  }
  s.membrane = std::move(m.membrane);
  s.rings = m.rings;
  s.nodes_per_ring = m.nodes_per_ring;
  s.node_radius = m.node_radius;
  return s;
}

}  // namespace triax
