#include "triax/scenarios/TriaxialTest.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <type_traits>
#include <unordered_map>

#include "triax/granular/Error.hpp"
#include "triax/scenarios/RunSummary.hpp"

namespace triax {
namespace {

rigid::PlatenSpec platenSpec(const MembraneSystem& system, const TestParams& params, double time) {
  rigid::PlatenSpec spec;
  const Vec3 top = system.model.planes[kTopPlaten].point;
  spec.initial_position = {top.x, top.y, top.z};
  spec.axial_speed = params.velocity;
  if (params.control == TestParams::Control::Cyclic) {  // the turning points, from the strains over H0
    const double height = top.z - system.model.planes[kBottomPlaten].point.z;  // [m]
    spec.turns = {params.strain_min * height, params.strain_max * height, params.cycles};
  }
  spec.tilt = params.tilt;
  spec.tilt_inertia = params.tilt_inertia;
  spec.spin_inertia = 2.0 * params.tilt_inertia;
  spec.step = system.model.dt;
  spec.start_time = time;
  return spec;
}

// Signed volume of the tetrahedron (o, a, b, c), positive when (a, b, c) turns counterclockwise
// seen from outside o.
double tetra(const Vec3& o, const Vec3& a, const Vec3& b, const Vec3& c) {
  return dot(a - o, cross(b - o, c - o)) / 6.0;
}

}  // namespace

double enclosedVolume(const Membrane& membrane, std::span<const Vec3> nodes, int rings, int per_ring) {
  Vec3 centre;
  for (const Vec3& x : nodes) centre += x;
  centre = (1.0 / static_cast<double>(nodes.size())) * centre;
  double volume = 0.0;
  for (const auto& t : membrane.triangles()) volume += tetra(centre, nodes[t[0]], nodes[t[1]], nodes[t[2]]);
  // Each end cap is a fan from its ring's centroid, turned to face away from the sample.
  for (const int ring : {0, rings - 1}) {
    const std::size_t first = static_cast<std::size_t>(ring) * static_cast<std::size_t>(per_ring);
    Vec3 mid;
    for (int k = 0; k < per_ring; ++k) mid += nodes[first + k];
    mid = (1.0 / per_ring) * mid;
    double cap = 0.0;
    for (int k = 0; k < per_ring; ++k)
      cap += tetra(centre, mid, nodes[first + k], nodes[first + (k + 1) % per_ring]);
    volume += std::abs(cap);  // a cap seen from inside the sample always adds
  }
  return volume;
}

coupling::PlatenCoupler TriaxialTest::makeCoupler(const MembraneSystem& system, const TestParams& params,
                                                  const TestState* saved, int threads, KernelTarget kernel,
                                                  RankLink* link) {
  if (!saved) {
    Simulation sim = startJob(system.model, system.bodies, link, threads, kernel);
    sim.setCarriedNodesSlide(params.membrane_ends == TestParams::MembraneEnds::Sliding);
    sim.setMembrane(system.membrane, system.carried_by);
    sim.advance(params.settle_steps);  // the platens are still planes that do not move
    rigid::PlatenSystem platen(platenSpec(system, params, sim.time()));
    return coupling::PlatenCoupler(std::move(sim), kTopPlaten, std::move(platen));
  }
  Simulation sim(system.model, saved->granular, system.membrane, threads, kernel, link);
  sim.setCarriedNodesSlide(params.membrane_ends == TestParams::MembraneEnds::Sliding);
  rigid::PlatenSystem platen(platenSpec(system, params, static_cast<double>(saved->first_step) * system.model.dt));
  platen.restore(saved->platen);
  return coupling::PlatenCoupler(std::move(sim), kTopPlaten, std::move(platen));
}

TriaxialTest::TriaxialTest(const PreparedSample& sample, int threads, KernelTarget kernel, RankLink* link)
    : params_(sample.config.test),
      layout_(withMembrane(sample)),
      coupler_(makeCoupler(layout_, params_, nullptr, threads, kernel, link)),
      grain_count_(static_cast<std::int64_t>(sample.grains.size())),
      bottom_z_(sample.bottom_z),
      initial_height_(sample.top_z - sample.bottom_z),
      cross_section_(std::numbers::pi * sample.radius() * sample.radius()),
      confining_pressure_(sample.config.membrane.pressure) {
  first_step_ = coupler_.granular().stepCount();
  initial_stress_ = axialStress();
  initial_volume_ = enclosedVolume();
  if (params_.control == TestParams::Control::Stress) attachServo(axialModulusBound());
  if (params_.control == TestParams::Control::ConstantVolume) {
    const PressureStepAnswer answer = measurePressureStep();
    servo_pressure_ = confining_pressure_;
    const double interval = static_cast<double>(VolumeServo::kEvery) * layout_.model.dt;
    attachVolumeServo(answer, feedforwardOf(answer, interval, measureStartCompaction(startCompactionTime(answer))));
  }
}

TriaxialTest::TriaxialTest(const PreparedSample& sample, const TestState& saved, int threads, KernelTarget kernel,
                           RankLink* link)
    : params_(sample.config.test),
      layout_(withMembrane(sample)),
      coupler_(makeCoupler(layout_, params_, &saved, threads, kernel, link)),
      grain_count_(static_cast<std::int64_t>(sample.grains.size())),
      bottom_z_(sample.bottom_z),
      initial_height_(sample.top_z - sample.bottom_z),
      cross_section_(std::numbers::pi * sample.radius() * sample.radius()),
      confining_pressure_(sample.config.membrane.pressure),
      first_step_(saved.first_step),
      initial_stress_(saved.initial_stress),
      initial_volume_(saved.initial_volume) {
  confining_pressure_ = saved.membrane_pressure;
  coupler_.granular().setMembranePressure(confining_pressure_);
  if (params_.control == TestParams::Control::Stress) attachServo(saved.servo_modulus);
  if (params_.control == TestParams::Control::ConstantVolume) {
    servo_integral_ = saved.servo_integral, servo_pressure_ = saved.servo_pressure;
    attachVolumeServo({saved.servo_modulus, saved.servo_crossover, saved.servo_gain}, saved.servo_feedforward);
  }
}

std::vector<std::pair<std::int64_t, std::int64_t>> TriaxialTest::touchingGrainPairs() const {
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;  // the same on every rank
  for (const auto& pair : coupler_.granular().calcTouchingPairs())
    if (pair.second < grain_count_) pairs.push_back(pair);
  return pairs;
}

double TriaxialTest::axialModulusBound() const {
  const auto pairs = touchingGrainPairs();
  std::array<double, 1> modulus{0.0};
  visitJobBodies([&](const BodyStore& b, std::span<const std::size_t>) {
    modulus[0] = voigtAxialModulus(b, pairs, layout_.model.contact, initial_volume_);
  });
  if (RankLink* link = coupler_.granular().rankLink()) link->broadcast(modulus, 0);
  return modulus[0];
}

double TriaxialTest::grainsMass() const {
  double mass = 0.0;  // [kg], of the sample as prepared: the same at a resume
  for (std::size_t i = 0; i < layout_.bodies.size(); ++i)
    if (layout_.bodies.id[i] < grain_count_) mass += layout_.bodies.mass[i];
  return mass;
}

std::vector<double> TriaxialTest::compactionOnCopy(double pressure, double platen_speed, std::size_t readings) const {
  const Simulation& sim = coupler_.granular();
  std::vector<double> strains(readings + 1);
  SimulationState state = sim.gatherState();
  if (!sim.rankLink() || sim.rankLink()->rank() == 0) {
    Membrane membrane = sim.membrane();
    membrane.setPressure(pressure);
    Simulation copy(layout_.model, std::move(state), std::move(membrane), sim.threads(), sim.kernel());
    copy.setCarriedNodesSlide(params_.membrane_ends == TestParams::MembraneEnds::Sliding);
    // The platen level, held or coming down (as the test starts: its tilt, if free, grows from
    // zero over many milliseconds).
    copy.setPlanePose(kTopPlaten, {copy.planes()[kTopPlaten].point, Quaternion{}, {0.0, 0.0, -platen_speed}, {}});
    for (std::size_t k = 0; k <= readings; ++k) {
      if (k > 0) copy.advance(VolumeServo::kEvery);
      strains[k] = (initial_volume_ - volumeOf(copy.bodies(), copy.membraneNodeIndex())) / initial_volume_;
    }
  }
  if (RankLink* link = sim.rankLink()) link->broadcast(strains, 0);
  return strains;
}

PressureStepAnswer TriaxialTest::measurePressureStep() const {
  const double delta = VolumeServo::kStepFraction * confining_pressure_;            // [Pa]
  const double interval = static_cast<double>(VolumeServo::kEvery) * layout_.model.dt;  // [s]
  const auto readings = static_cast<std::size_t>(std::llround(VolumeServo::kStepTime / interval));
  const std::vector<double> strains = compactionOnCopy(confining_pressure_ + delta, 0.0, readings);
  std::vector<double> times(readings);
  for (std::size_t k = 0; k < readings; ++k)
    times[k] = static_cast<double>(static_cast<std::int64_t>(k + 1) * VolumeServo::kEvery) * layout_.model.dt;
  return pressureStepAnswer(times, std::span(strains).subspan(1), delta, interval);
}

std::vector<double> TriaxialTest::measureStartCompaction(double duration) const {
  const double interval = static_cast<double>(VolumeServo::kEvery) * layout_.model.dt;  // [s]
  std::vector<double> strains =
      compactionOnCopy(confining_pressure_, params_.velocity, static_cast<std::size_t>(std::ceil(duration / interval)));
  strains.pop_back();  // readings 0 .. n - 1, as the servo's
  return strains;
}

void TriaxialTest::attachVolumeServo(const PressureStepAnswer& answer, std::vector<double> feedforward) {
  servo_modulus_ = answer.modulus, servo_gain_ = answer.gain, servo_crossover_ = answer.crossover;
  volume_servo_ = volumeServoFor(answer, static_cast<double>(VolumeServo::kEvery) * layout_.model.dt, std::move(feedforward));
}

void TriaxialTest::holdVolume() {
  const double strain = (initial_volume_ - enclosedVolume()) / initial_volume_;
  const VolumeServo::State next = volume_servo_->next({servo_pressure_, servo_integral_}, strain);
  servo_pressure_ = next.pressure, servo_integral_ = next.integral;
  confining_pressure_ = volume_servo_->pressure(next, (coupler_.granular().stepCount() - first_step_) / VolumeServo::kEvery);
  coupler_.granular().setMembranePressure(confining_pressure_);
}

void TriaxialTest::attachServo(double modulus) {
  servo_modulus_ = modulus;
  const StressServo servo{initial_stress_, params_.axial_stress, params_.stress_rate,
                          stressServoGain(modulus, grainsMass() / initial_volume_), params_.velocity};
  servo_ = servo;
  const double area = cross_section_, start = coupler_.platen().spec().start_time;
  coupler_.setSpeedControl([servo, area, start](const Simulation& sim, const rigid::PlatenState& p) -> std::optional<double> {
    return servo.speed(sim.planeContactLoads()[kTopPlaten].force.z / area, p.time - start);
  });
}

// Under constant volume the servo updates sigma_c before every step whose count since t0 is a
// multiple of kEvery, however the steps are split into calls: a resumed run updates where the
// straight one does.
void TriaxialTest::advance(std::int64_t steps) {
  if (!volume_servo_) return coupler_.advance(steps);
  while (steps > 0) {
    const std::int64_t since = (coupler_.granular().stepCount() - first_step_) % VolumeServo::kEvery;
    if (since == 0) holdVolume();
    const std::int64_t chunk = std::min(steps, VolumeServo::kEvery - since);
    coupler_.advance(chunk);
    steps -= chunk;
  }
}

TestState TriaxialTest::save() const {
  const Simulation& sim = coupler_.granular();
  return {sim.gatherState(), coupler_.platen().checkpoint(), first_step_, initial_stress_,
          initial_volume_,     servo_modulus_,                servo_gain_, servo_crossover_,
          servo_integral_,     servo_pressure_,               volume_servo_ ? volume_servo_->feedforward : std::vector<double>{},
          confining_pressure_};
}

void TriaxialTest::visitJobBodies(const std::function<void(const BodyStore&, std::span<const std::size_t>)>& f) const {
  const Simulation& sim = coupler_.granular();
  if (!sim.rankLink()) return f(sim.bodies(), sim.membraneNodeIndex());
  const BodyStore all = sim.gatherBodies();
  if (sim.rankLink()->rank() != 0) return;
  std::unordered_map<std::int64_t, std::size_t> index_of_id;
  for (std::size_t i = 0; i < all.size(); ++i) index_of_id[all.id[i]] = i;
  std::vector<std::size_t> nodes;
  for (const std::int64_t id : sim.membrane().nodeIds()) nodes.push_back(index_of_id.at(id));
  f(all, nodes);
}

double TriaxialTest::height() const { return coupler_.granular().planes()[kTopPlaten].point.z - bottom_z_; }
double TriaxialTest::axialStrain() const { return (initial_height_ - height()) / initial_height_; }
double TriaxialTest::axialStress() const {
  return coupler_.granular().planeContactLoads()[kTopPlaten].force.z / cross_section_;
}

double TriaxialTest::volumeOf(const BodyStore& b, std::span<const std::size_t> node_index) const {
  std::vector<Vec3> nodes;
  nodes.reserve(node_index.size());
  for (const std::size_t i : node_index) nodes.push_back(b.position[i]);
  return triax::enclosedVolume(coupler_.granular().membrane(), nodes, layout_.rings, layout_.nodes_per_ring);
}

double TriaxialTest::enclosedVolume() const {
  std::array<double, 1> volume{0.0};
  visitJobBodies([&](const BodyStore& b, std::span<const std::size_t> nodes) { volume[0] = volumeOf(b, nodes); });
  if (RankLink* link = coupler_.granular().rankLink()) link->broadcast(volume, 0);
  return volume[0];
}

std::int64_t TriaxialTest::stepAtTravel(double travel) const {
  return first_step_ +
         static_cast<std::int64_t>(std::ceil(travel * initial_height_ / (params_.velocity * layout_.model.dt) - 1e-9));
}

double TriaxialTest::endTravel() const {
  if (params_.control == TestParams::Control::Cyclic)
    return coupler_.platen().spec().turns.travel() / initial_height_;
  if (servo_)  // the time to the end of the hold, as the travel at the test's velocity
    return params_.velocity * (servo_->reachedAt() + params_.hold_time) / initial_height_;
  return params_.to_strain;
}

double TriaxialTest::travel() const {
  return params_.velocity * static_cast<double>(coupler_.granular().stepCount() - first_step_) * layout_.model.dt /
         initial_height_;
}

TestMeasures TriaxialTest::measure() const {
  TestMeasures m;
  visitJobBodies([&](const BodyStore& b, std::span<const std::size_t> nodes) { m = measureBodies(b, nodes); });
  if (RankLink* link = coupler_.granular().rankLink()) {  // rank 0's, bit for bit
    static_assert(std::is_trivially_copyable_v<TestMeasures>);
    std::array<double, (sizeof(TestMeasures) + sizeof(double) - 1) / sizeof(double)> bits{};
    std::memcpy(bits.data(), &m, sizeof m);
    link->broadcast(bits, 0);
    std::memcpy(static_cast<void*>(&m), bits.data(), sizeof m);
  }
  return m;
}

// The grains' contact forces on the membrane's nodes are each node's force less the membrane's
// own (springs, dashpots, pressure: recomputed from the nodes' positions and velocities, as the
// step computed them). Their radial parts, summed, over the grains' lateral surface 2 pi R_g H,
// R_g the nodes' mean distance from the axis less d_m / 2 (where the nodes touch the grains).
TriaxialTest::Confinement TriaxialTest::confinement(const BodyStore& b, std::span<const std::size_t> node_index) const {
  const Membrane& membrane = coupler_.granular().membrane();
  std::vector<Vec3> x, v, own(node_index.size());
  x.reserve(node_index.size());
  v.reserve(node_index.size());
  for (const std::size_t i : node_index) x.push_back(b.position[i]), v.push_back(b.velocity[i]);
  membrane.calcForces(x, v, own);
  double push = 0.0, radius = 0.0;  // [N], [m]
  for (std::size_t k = 0; k < node_index.size(); ++k) {
    const double r = std::hypot(x[k].x, x[k].y);
    const Vec3 contact = b.wrench[node_index[k]].force - own[k];
    push += (contact.x * x[k].x + contact.y * x[k].y) / r;
    radius += r;
  }
  radius = radius / static_cast<double>(node_index.size()) - 0.5 * membrane.params().node_diameter;
  return {push / (2.0 * std::numbers::pi * radius * height()), radius};
}

TestMeasures TriaxialTest::measureBodies(const BodyStore& b, std::span<const std::size_t> node_index) const {
  const Simulation& sim = coupler_.granular();
  TestMeasures m;
  m.step = sim.stepCount();
  m.time = platen().time - coupler_.platen().spec().start_time;
  m.axial_strain = axialStrain();
  m.stress = axialStress();
  m.platen_load = sim.planeLoads()[kTopPlaten].force.z;
  m.stress_ratio = m.stress / initial_stress_;
  m.volume = volumeOf(b, node_index);
  m.volumetric_strain = (initial_volume_ - m.volume) / initial_volume_;
  m.stress_area = m.stress * cross_section_ * height() / m.volume;
  m.friction_angle_deg = frictionAngleDeg(m.stress, confining_pressure_);
  const Confinement c = confinement(b, node_index);
  m.lateral_stress = c.lateral_stress;
  m.lateral_friction_angle_deg = frictionAngleDeg(m.stress, m.lateral_stress);
  m.confining_pressure = confining_pressure_;
  const double axial = m.stress * cross_section_ / (std::numbers::pi * c.grain_radius * c.grain_radius);  // s1 [Pa]
  m.mean_stress = (axial + 2.0 * m.lateral_stress) / 3.0;
  m.deviator_stress = axial - m.lateral_stress;
  m.tilt_x = platen().tilt.x();
  m.tilt_y = platen().tilt.y();
  std::vector<std::size_t> grains;
  grains.reserve(static_cast<std::size_t>(grain_count_));
  double contacts = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (b.id[i] >= grain_count_) continue;
    grains.push_back(i);
    const double inertia = 0.4 * b.mass[i] * b.radius[i] * b.radius[i];
    m.kinetic_energy += 0.5 * b.mass[i] * norm2(b.velocity[i]) + 0.5 * inertia * norm2(b.angular_velocity[i]);
    contacts += b.wrench[i].contacts;
  }
  m.coordination = contacts / static_cast<double>(grains.size());
  m.grains_outside = countGrainsOutside(sim.membrane(), b, grains, node_index, 0.0, 0.0, sim.threads());
  return m;
}

}  // namespace triax
