// Triaxial test runs on a small prepared sample (tests/data/sample-400): the run folder end to
// end, strain control, the tilt lock, the files read back, resume against an uninterrupted run,
// the escape check; and the membrane's enclosed volume against exact answers.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <sstream>

#include "../support/TempDir.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Hdf5File.hpp"
#include "triax/scenarios/RunFiles.hpp"
#include "triax/scenarios/RunSummary.hpp"
#include "triax/scenarios/TestRun.hpp"

using namespace triax;
namespace fs = std::filesystem;

namespace {

SampleFolder smallSample() { return readSampleFolder(std::string(TRIAX_TEST_DATA) + "/sample-400"); }

// A short test: 300 steps of settling, then about 600 steps of compression at 20 mm/s.
TestParams shortTest(bool tilt) {
  TestParams t;
  t.velocity = 0.02;
  t.tilt = tilt;
  t.settle_steps = 300;
  t.to_strain = 1e-3;  // 11.7 um of 11.7 mm: 584 steps
  t.snapshot_every = 4e-4;
  t.series_every = 50;
  t.checkpoint_every = 200;
  return t;
}

// A servo's test on the settled sample (5000 steps of settling), a line every 100 steps.
TestParams servoTest(TestParams::Control control) {
  TestParams t = shortTest(false);
  t.control = control;
  t.settle_steps = 5000;
  t.series_every = 100;
  t.checkpoint_every = 50000;
  return t;
}

RunSettings quietRun(const std::string& dir) {
  RunSettings s;
  s.dir = dir;
  s.threads = 1;
  s.version = "test";
  return s;
}

std::vector<std::vector<std::string>> readCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cut(line);
    for (std::string cell; std::getline(cut, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A run of `params` on `sample` into `dir` to its end, and its series.
Series runToEnd(const SampleFolder& sample, const TestParams& params, const std::string& dir) {
  REQUIRE(startRun(sample, params, quietRun(dir), false) == RunOutcome::Finished);
  return readSeries(dir + "/series.csv");
}

// The run stopped and resumed in `resumed` ended as the one in `straight`: every field of the
// state, and series.csv in every column but the speed.
void checkResumedAsStraight(const SampleFolder& sample, const std::string& straight, const std::string& resumed) {
  const Model model = withMembrane(sample.sample).model;
  TestState a, b;
  RunBookkeeping ra, rb;
  readCheckpoint(straight + "/checkpoint.h5", model, a, ra);
  readCheckpoint(resumed + "/checkpoint.h5", model, b, rb);
  CHECK(a.granular.step == b.granular.step);
  CHECK(a == b);  // every field of the state
  auto withoutSpeed = [](std::vector<std::vector<std::string>> rows) {
    for (auto& r : rows) r.pop_back();
    return rows;
  };
  CHECK(withoutSpeed(readCsv(straight + "/series.csv")) == withoutSpeed(readCsv(resumed + "/series.csv")));
  CHECK(ra.snapshots.size() == rb.snapshots.size());
}

}  // namespace

TEST_CASE("A short test run end to end: series, snapshots, XDMF, checkpoint", "[run]") {
  test::TempDir tmp;
  const std::string dir = tmp.file("run");
  const SampleFolder sample = smallSample();
  const TestParams params = shortTest(true);
  REQUIRE(startRun(sample, params, quietRun(dir), false) == RunOutcome::Finished);

  // series.csv: a line at t0 and every 50 steps, strain exactly as the platen's prescribed path.
  const auto rows = readCsv(dir + "/series.csv");
  REQUIRE(rows.size() > 10);
  CHECK(rows[0][0] == "step");
  CHECK(rows[0][2] == "axial_strain");
  const double h0 = sample.sample.top_z - sample.sample.bottom_z;
  const std::int64_t first = std::stoll(rows[1][0]);
  CHECK(first == params.settle_steps);
  CHECK(std::stod(rows[1][4]) == 1.0);  // sigma / sigma0 at t0
  CHECK(std::stod(rows[1][3]) > 0.0);   // the grains push the platen up
  for (std::size_t r = 1; r < rows.size(); ++r) {
    REQUIRE(rows[r].size() == rows[0].size());
    const double t = static_cast<double>(std::stoll(rows[r][0]) - first) * 1e-6;
    REQUIRE(std::stod(rows[r][1]) == Approx(t).margin(1e-15));
    REQUIRE(std::stod(rows[r][2]) == Approx(params.velocity * t / h0).epsilon(1e-8).margin(1e-15));
    REQUIRE(rows[r][12] == "0");  // no grain outside
  }
  CHECK(std::stod(rows.back()[2]) >= params.to_strain);
  CHECK(std::stod(rows.back()[2]) < params.to_strain + params.velocity * 1e-6 / h0 + 1e-12);

  // Snapshots at strain 0, 4e-4, 8e-4 and the end; the XDMF names each with its datasets.
  const std::string xdmf = readText(dir + "/snapshots.xdmf");
  for (int k = 0; k < 4; ++k) {
    const std::string file = "snapshots/snapshot-000" + std::to_string(k) + ".h5";
    REQUIRE(fs::exists(dir + "/" + file));
    CHECK(xdmf.find(file + ":/grains/position") != std::string::npos);
    CHECK(xdmf.find(file + ":/membrane/triangles") != std::string::npos);
  }
  CHECK(!fs::exists(dir + "/snapshots/snapshot-0004.h5"));
  const std::regex dims("Dimensions=\"400 3\"");
  CHECK(std::distance(std::sregex_iterator(xdmf.begin(), xdmf.end(), dims), std::sregex_iterator()) == 4 * 3);
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    CHECK(entry.path().string().find(".partial") == std::string::npos);

  // The last snapshot holds the state of the checkpoint, grains by id: every field.
  const Hdf5Reader snap(dir + "/snapshots/snapshot-0003.h5");
  const auto ids = snap.integers("grains/id");
  REQUIRE(ids.size() == 400);
  for (std::size_t k = 0; k < ids.size(); ++k) REQUIRE(ids[k] == static_cast<std::int64_t>(k));
  using Shape = std::vector<std::size_t>;
  CHECK(snap.shape("grains/position") == Shape{400, 3});
  CHECK(snap.shape("grains/velocity") == Shape{400, 3});
  CHECK(snap.shape("grains/angular_velocity") == Shape{400, 3});
  CHECK(snap.shape("grains/orientation") == Shape{400, 4});
  CHECK(snap.shape("grains/radius") == Shape{400});
  CHECK(snap.shape("grains/contacts") == Shape{400});
  const std::size_t nodes = snap.shape("membrane/position")[0];
  CHECK(snap.shape("membrane/id") == Shape{nodes});
  CHECK(snap.shape("membrane/position") == Shape{nodes, 3});
  const auto triangles = snap.integers("membrane/triangles", 3);
  CHECK(!triangles.empty());
  CHECK(*std::max_element(triangles.begin(), triangles.end()) == static_cast<std::int64_t>(nodes) - 1);
  CHECK(*std::min_element(triangles.begin(), triangles.end()) == 0);
  CHECK(snap.shape("platen/position") == Shape{3});
  CHECK(snap.shape("platen/orientation") == Shape{4});
  CHECK(snap.shape("platen/tilt") == Shape{2});
  CHECK(snap.numberAttribute("/", "axial_strain") == Approx(std::stod(rows.back()[2])).epsilon(1e-8));
  CHECK(snap.numberAttribute("/", "time_s") == Approx(std::stod(rows.back()[1])).epsilon(1e-8));
  CHECK(snap.integerAttribute("/", "step") == std::stoll(rows.back()[0]));
  CHECK(snap.numberAttribute("/", "sigma_Pa") == Approx(std::stod(rows.back()[3])).epsilon(1e-8));
  CHECK(snap.numberAttribute("/", "sigma_over_sigma0") == Approx(std::stod(rows.back()[4])).epsilon(1e-8));
  CHECK(snap.textAttribute("/", "program_version") == "test");
  const TriaxialConfig stored = readTriaxialConfigText(snap.textAttribute("/", "config"), "snapshot config");
  CHECK(stored.test.velocity == params.velocity);
  CHECK(writeTriaxialConfigText(stored) == readText(dir + "/run.toml").substr(readText(dir + "/run.toml").find('\n') + 1));
  TestState state;
  RunBookkeeping run;
  readCheckpoint(dir + "/checkpoint.h5", withMembrane(sample.sample).model, state, run);
  const std::vector<double> position = snap.doubles("grains/position", 3), velocity = snap.doubles("grains/velocity", 3),
                            spin = snap.doubles("grains/angular_velocity", 3), radius = snap.doubles("grains/radius"),
                            orientation = snap.doubles("grains/orientation", 4);
  const std::vector<std::int64_t> contacts = snap.integers("grains/contacts");
  auto row = [](const std::vector<double>& v, std::int64_t id) { return Vec3{v[3 * id], v[3 * id + 1], v[3 * id + 2]}; };
  const BodyStore& b = state.granular.bodies;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const std::int64_t id = b.id[i];
    if (id >= 400) continue;
    REQUIRE(row(position, id) == b.position[i]);
    REQUIRE(row(velocity, id) == b.velocity[i]);
    REQUIRE(row(spin, id) == b.angular_velocity[i]);
    REQUIRE(radius[id] == b.radius[i]);
    REQUIRE(orientation[4 * id] == b.orientation[i].w);
    REQUIRE(orientation[4 * id + 3] == b.orientation[i].z);
    REQUIRE(contacts[id] == b.contactCount(i));
  }
  const std::vector<double> membrane = snap.doubles("membrane/position", 3);
  const std::vector<std::int64_t> node_ids = snap.integers("membrane/id");
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (b.id[i] < 400) continue;
    const std::size_t k = static_cast<std::size_t>(b.id[i] - 400);  // nodes follow the grains, in membrane order
    REQUIRE(node_ids[k] == b.id[i]);
    REQUIRE(Vec3{membrane[3 * k], membrane[3 * k + 1], membrane[3 * k + 2]} == b.position[i]);
  }
  CHECK(run.snapshots.size() == 4);
  CHECK(run.series_bytes == fs::file_size(dir + "/series.csv"));

  // The folder is never overwritten without being asked to.
  CHECK_THROWS_WITH(startRun(sample, params, quietRun(dir), false), Catch::Contains("exists"));
}

TEST_CASE("Tilt off keeps the platen level, tilt on lets it turn", "[run]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  for (const bool tilt : {false, true}) {
    const std::string dir = tmp.file(tilt ? "on" : "off");
    REQUIRE(startRun(sample, shortTest(tilt), quietRun(dir), false) == RunOutcome::Finished);
    const auto rows = readCsv(dir + "/series.csv");
    double largest = 0.0;
    for (std::size_t r = 1; r < rows.size(); ++r)
      largest = std::max({largest, std::abs(std::stod(rows[r][8])), std::abs(std::stod(rows[r][9]))});
    if (tilt)
      CHECK(largest > 0.0);
    else
      CHECK(largest == 0.0);
  }
}

TEST_CASE("A stopped and resumed run ends bit for bit as the uninterrupted one", "[run]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  TestParams params = shortTest(true);
  // The ends as the paper's, and lubricated: frictionless platens, the membrane sliding on them.
  if (GENERATE(false, true)) {
    params.platen_friction = 0.0;
    params.membrane_ends = TestParams::MembraneEnds::Sliding;
  }
  INFO("membrane ends " << (params.membrane_ends == TestParams::MembraneEnds::Sliding ? "sliding" : "fixed"));
  const std::string straight = tmp.file("straight"), stopped = tmp.file("stopped");
  REQUIRE(startRun(sample, params, quietRun(straight), false) == RunOutcome::Finished);

  // Stop after the chunk that ends at step settle + 350 (not a checkpoint step: those are every 200).
  RunSettings s = quietRun(stopped);
  int polls = 0;
  s.stop_requested = [&] { return ++polls == 8; };
  REQUIRE(startRun(sample, params, s, false) == RunOutcome::Stopped);
  REQUIRE(!fs::exists(stopped + "/report.txt"));
  REQUIRE(resumeRun(quietRun(stopped), std::nullopt) == RunOutcome::Finished);

  checkResumedAsStraight(sample, straight, stopped);

  // A run folder whose series.csv has another version's columns is refused.
  const std::string other = tmp.file("other");
  fs::copy(stopped, other, fs::copy_options::recursive);
  std::string text = readText(other + "/series.csv");
  text.replace(text.find(",p_Pa,q_Pa"), 10, ",p_kP,q_kP");  // as long: another header
  std::ofstream(other + "/series.csv") << text;
  CHECK_THROWS_WITH(resumeRun(quietRun(other), 1.2e-3), Catch::Contains("another version of triax"));

  // Resuming a finished run to the same strain is refused; a later strain extends it.
  CHECK_THROWS_WITH(resumeRun(quietRun(stopped), std::nullopt), Catch::Contains("cannot be reached"));
  REQUIRE(resumeRun(quietRun(stopped), 1.2e-3) == RunOutcome::Finished);
  CHECK(readTriaxialConfigFile(stopped + "/run.toml").test.to_strain == 1.2e-3);
}

namespace {

// A cyclic test on the 400-grain sample (H0 = 11.7 mm) at 20 mm/s: down to 0.2 % (1170 steps),
// up to 0.1 % and down again (585 steps each way), twice: 3510 steps.
TestParams cyclicTest() {
  TestParams t = shortTest(true);
  t.control = TestParams::Control::Cyclic;
  t.strain_min = 1e-3;
  t.strain_max = 2e-3;
  t.cycles = 2;
  t.series_every = 10;
  t.snapshot_every = 1e-3;
  t.checkpoint_every = 1000;
  return t;
}

}  // namespace

TEST_CASE("A cyclic test turns at its strains, ends at strain_max after its cycles, and each cycle dissipates",
          "[run][cyclic]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  const TestParams params = cyclicTest();
  const std::string dir = tmp.file("cyclic");
  const Series series = runToEnd(sample, params, dir);
  const std::vector<double>& strain = series["axial_strain"];
  const std::vector<double>& sigma = series["sigma_Pa"];
  const double per_line = params.velocity * 10 * 1e-6 / (sample.sample.top_z - sample.sample.bottom_z);
  // The turning lines: where the strain's direction changes.
  std::vector<std::size_t> turns;
  for (std::size_t k = 1; k + 1 < strain.size(); ++k)
    if ((strain[k] - strain[k - 1]) * (strain[k + 1] - strain[k]) < 0.0) turns.push_back(k);
  REQUIRE(turns.size() == 4);
  for (std::size_t t = 0; t < turns.size(); ++t) {
    INFO("turn " << t << " at strain " << strain[turns[t]]);
    CHECK(std::abs(strain[turns[t]] - (t % 2 == 0 ? params.strain_max : params.strain_min)) < 1.5 * per_line);
  }
  CHECK(std::abs(strain.back() - params.strain_max) < 1.5 * per_line);
  CHECK(readText(dir + "/report.txt").find("after 2 cycles between 0.00100 and 0.00200") != std::string::npos);
  // Unloading the sample relieves it, and a closed cycle (strain_max, strain_min, strain_max)
  // takes work: the loop of sigma over the strain encloses a positive area [J/m^3].
  for (const std::size_t first : {turns[0], turns[2]}) {
    const std::size_t mid = first == turns[0] ? turns[1] : turns[3], last = first == turns[0] ? turns[2] : strain.size() - 1;
    CHECK(sigma[mid] < sigma[first]);
    double work = 0.0;
    for (std::size_t k = first + 1; k <= last; ++k) work += 0.5 * (sigma[k] + sigma[k - 1]) * (strain[k] - strain[k - 1]);
    INFO("cycle from line " << first << ": work " << work << " J/m^3, sigma " << sigma[first] << " Pa");
    CHECK(work > 0.0);
  }
}

TEST_CASE("A cyclic test stopped mid-cycle and resumed ends bit for bit as the uninterrupted one", "[run][cyclic]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  const TestParams params = cyclicTest();
  const std::string straight = tmp.file("straight"), stopped = tmp.file("stopped");
  REQUIRE(startRun(sample, params, quietRun(straight), false) == RunOutcome::Finished);
  RunSettings s = quietRun(stopped);
  int polls = 0;
  s.stop_requested = [&] { return ++polls == 150; };  // near step settle + 1500, on the way up
  REQUIRE(startRun(sample, params, s, false) == RunOutcome::Stopped);
  CHECK_THROWS_WITH(resumeRun(quietRun(stopped), 0.01), Catch::Contains("ends with its last cycle"));
  REQUIRE(resumeRun(quietRun(stopped), std::nullopt) == RunOutcome::Finished);
  checkResumedAsStraight(sample, straight, stopped);
  CHECK_THROWS_WITH(resumeRun(quietRun(stopped), std::nullopt), Catch::Contains("has ended"));
}

namespace {

// Stress control on the settled 400-grain sample: sigma from sigma0 (847 Pa) to 1100 Pa at
// 2e4 Pa/s (12.6 ms), then held for 60 ms, the servo at most at 20 mm/s. The servo's time
// constant here is about 8 ms (StressServo.hpp): it lags the ramp and comes in without overshoot.
TestParams stressTest() {
  TestParams t = servoTest(TestParams::Control::Stress);
  t.axial_stress = 1100.0;
  t.stress_rate = 2e4;
  t.hold_time = 0.06;
  t.to_strain = 0.05;  // the servo's stop
  return t;
}

}  // namespace

TEST_CASE("A stress-controlled test comes to its target without overshoot and holds it within 1 %",
          "[run][stress-control]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  const TestParams params = stressTest();
  const Series series = runToEnd(sample, params, tmp.file("stress"));
  const std::vector<double>& time = series["time_s"];
  const std::vector<double>& sigma = series["sigma_Pa"];
  const double sigma0 = sigma.front(), reached = (params.axial_stress - sigma0) / params.stress_rate;
  // Reached (within 0.5 %, the approach being from below), then always within 1 %; never past
  // 2 %.
  std::size_t within = time.size();
  double highest = 0.0, worst_after = 0.0;
  for (std::size_t k = 0; k < time.size(); ++k) {
    highest = std::max(highest, sigma[k]);
    const double off = std::abs(sigma[k] / params.axial_stress - 1.0);
    if (within == time.size() && off <= 0.005) within = k;
    if (k >= within) worst_after = std::max(worst_after, off);
  }
  REQUIRE(within < time.size());
  INFO("sigma0 " << sigma0 << " Pa; within 0.5 % from t = " << time[within] << " s (the ramp's end " << reached
                 << " s), then within " << 100 * worst_after << " %; highest " << highest << " Pa");
  CHECK(time.back() == Approx(reached + params.hold_time).margin(2e-4));
  CHECK(worst_after <= 0.01);
  CHECK(highest <= 1.02 * params.axial_stress);
  CHECK(time[within] < reached + 0.5 * params.hold_time);
  CHECK(std::abs(sigma.back() / params.axial_stress - 1.0) < 1e-3);  // the hold's end
}

TEST_CASE("A stress-controlled test stopped and resumed ends bit for bit, and a target the sample cannot carry stops it",
          "[run][stress-control]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  TestParams params = stressTest();
  params.hold_time = 0.03;  // 42.6 ms in all, the target reached at 37 ms
  const std::string straight = tmp.file("straight"), stopped = tmp.file("stopped");
  REQUIRE(startRun(sample, params, quietRun(straight), false) == RunOutcome::Finished);
  CHECK(readText(straight + "/report.txt").find("under stress control: sigma to 1100 Pa") != std::string::npos);
  RunSettings s = quietRun(stopped);
  int polls = 0;
  s.stop_requested = [&] { return ++polls == 90; };  // on the ramp's lag, the servo moving
  REQUIRE(startRun(sample, params, s, false) == RunOutcome::Stopped);
  REQUIRE(resumeRun(quietRun(stopped), std::nullopt) == RunOutcome::Finished);
  checkResumedAsStraight(sample, straight, stopped);
  TestState saved;
  RunBookkeeping run;
  readCheckpoint(stopped + "/checkpoint.h5", withMembrane(sample.sample).model, saved, run);
  CHECK(saved.platen.drive.size() == 3);  // the servo's last segment

  // A hold of 1 ms, far shorter than the servo's approach: the run ends with an error.
  params.hold_time = 1e-3;
  const std::string short_hold = tmp.file("short");
  CHECK_THROWS_WITH(startRun(sample, params, quietRun(short_hold), false), Catch::Contains("did not reach its target 1100"));
  CHECK(fs::exists(short_hold + "/checkpoint.h5"));
  CHECK(!fs::exists(short_hold + "/report.txt"));
  // 5 kPa, past the sample's peak (about 3 sigma0): the servo drives the platen on to to_strain.
  params.axial_stress = 5000.0;
  params.stress_rate = 1e6;
  params.hold_time = 0.05;
  params.to_strain = 0.01;
  const std::string failed = tmp.file("failed");
  CHECK_THROWS_WITH(startRun(sample, params, quietRun(failed), false), Catch::Contains("does not carry 5000"));
  CHECK(fs::exists(failed + "/checkpoint.h5"));
}

namespace {

// Constant volume on the settled 400-grain sample: 1.5 % of axial strain at 10 mm/s (17 600
// steps). The sample dilates: the servo lets sigma_c fall at first, and its eps_v carries the
// sample's own noise (400 grains), some 1e-4.
TestParams constantVolumeTest() {
  TestParams t = servoTest(TestParams::Control::ConstantVolume);
  t.velocity = 0.01;
  t.to_strain = 0.015;
  return t;
}

}  // namespace

TEST_CASE("A constant-volume test holds the volume while the confinement moves, and resumes bit for bit",
          "[run][volume-control]") {
  test::TempDir tmp;
  const SampleFolder sample = smallSample();
  const TestParams params = constantVolumeTest();
  const std::string straight = tmp.file("straight"), stopped = tmp.file("stopped");
  const Series series = runToEnd(sample, params, straight);
  const std::vector<double>& ev = series["volumetric_strain"];
  const std::vector<double>& pressure = series["confining_pressure_Pa"];
  double worst = 0.0, worst_late = 0.0;
  for (std::size_t k = 0; k < ev.size(); ++k) {
    worst = std::max(worst, std::abs(ev[k]));
    if (series["time_s"][k] > 3e-3) worst_late = std::max(worst_late, std::abs(ev[k]));
  }
  INFO("|eps_v| at most " << worst << ", after 3 ms " << worst_late << "; sigma_c from " << pressure.front() << " to "
                          << pressure.back() << " Pa");
  CHECK(series["axial_strain"].back() == Approx(params.to_strain).margin(1e-4));
  CHECK(worst <= 3e-4);
  CHECK(worst_late <= 2e-4);
  CHECK(std::abs(pressure.back() - pressure.front()) > 50.0);  // the servo worked
  CHECK(readText(straight + "/report.txt").find("at constant volume") != std::string::npos);

  RunSettings s = quietRun(stopped);
  int polls = 0;
  s.stop_requested = [&] { return ++polls == 60; };
  REQUIRE(startRun(sample, params, s, false) == RunOutcome::Stopped);
  REQUIRE(resumeRun(quietRun(stopped), std::nullopt) == RunOutcome::Finished);
  checkResumedAsStraight(sample, straight, stopped);
}

TEST_CASE("The servo's pressure step measures the lateral modulus two settled samples give, below its Voigt bound",
          "[run][volume-control]") {
  // Independent of the servo's code: the same sample settled (platens held) 20 ms under 500 and
  // under 550 Pa; K_r = 50 Pa over the difference of their volumetric strains.
  PreparedSample sample = smallSample().sample;
  sample.config.test.settle_steps = 20000;
  const TriaxialTest at500(sample, 1);
  sample.config.membrane.pressure = 550.0;
  const TriaxialTest at550(sample, 1);
  const double settled = 50.0 / ((at500.initialVolume() - at550.initialVolume()) / at500.initialVolume());  // [Pa]
  // The servo's own step on a constant-volume test at t0.
  sample.config.test = constantVolumeTest();
  sample.config.membrane.pressure = 500.0;
  const TriaxialTest test(sample, 1);
  const TestState state = test.save();
  std::vector<std::pair<std::int64_t, std::int64_t>> pairs;
  for (const auto& pair : test.granular().calcTouchingPairs())
    if (pair.second < test.grainCount()) pairs.push_back(pair);
  const double voigt = voigtLateralModulus(test.granular().bodies(), pairs, withMembrane(sample).model.contact,
                                           test.initialVolume());
  INFO("K_r: the servo's step " << state.servo_modulus << " Pa, two settled samples " << settled << " Pa, Voigt bound "
                                << voigt << " Pa; G " << state.servo_gain << " Pa/s, w180 " << state.servo_crossover);
  CHECK(state.servo_modulus == Approx(settled).epsilon(0.2));
  CHECK(voigt > 5.0 * state.servo_modulus);
  CHECK(state.servo_gain > 0.0);
  CHECK(state.membrane_pressure == 500.0);
}

TEST_CASE("A grain outside the membrane stops the run", "[run]") {
  test::TempDir tmp;
  SampleFolder sample = smallSample();
  sample.sample.grains.position[7] = {0.0, 3 * sample.sample.radius(), sample.sample.grains.position[7].z};
  TestParams params = shortTest(true);
  params.settle_steps = 0;
  CHECK_THROWS_WITH(startRun(sample, params, quietRun(tmp.file("run")), false),
                    Catch::Contains("left the membrane"));
  CHECK(fs::exists(tmp.file("run/checkpoint.h5")));
}

TEST_CASE("A strain the sample cannot reach is refused before the run starts", "[run]") {
  test::TempDir tmp;
  TestParams params = shortTest(true);
  params.to_strain = 0.9;
  CHECK_THROWS_WITH(startRun(smallSample(), params, quietRun(tmp.file("run")), false),
                    Catch::Contains("cannot be reached"));
  CHECK(!fs::exists(tmp.file("run")));
  CHECK_THROWS_WITH(resumeRun(quietRun(tmp.file("none")), std::nullopt), Catch::Contains("not a run folder"));
}

TEST_CASE("The membrane's enclosed volume: exact under affine maps, the cylinder's otherwise", "[run][volume]") {
  MembraneParams params;
  const double radius = 4e-3, height = 10e-3;
  const CylindricalMembrane c = makeCylindricalMembrane(params, radius, 0.0, height, 0.0, 0.0, 0, 0);
  std::vector<Vec3> x;
  for (const auto& n : c.nodes) x.push_back(n.position);
  const double v = enclosedVolume(c.membrane, x, c.rings, c.nodes_per_ring);
  // Between two rings, each turned by half a spacing, the lattice is an antiprism band: by the
  // prismatoid rule its volume is h (A_ring + 2 A_mid) / 3, A_ring the M-gon of the node circle,
  // A_mid the 2M-gon through the midpoints of the slanted edges (radius rho cos(pi / 2M)).
  const double m = c.nodes_per_ring, rho = c.node_radius;
  const double ring = 0.5 * m * rho * rho * std::sin(2 * std::numbers::pi / m);
  const double mid_radius = rho * std::cos(std::numbers::pi / (2 * m));
  const double mid = m * mid_radius * mid_radius * std::sin(std::numbers::pi / m);
  CHECK(v == Approx(height * (ring + 2 * mid) / 3).epsilon(1e-12));
  CHECK(v == Approx(std::numbers::pi * rho * rho * height).epsilon(3e-3));  // the node-centre cylinder
  // x -> A x + b multiplies every volume by det A (here 1.3 * 0.8 * 1.1, with a shear).
  std::vector<Vec3> y;
  for (const Vec3& p : x) y.push_back({1.3 * p.x + 0.2 * p.z + 1e-3, 0.8 * p.y - 2e-3, 1.1 * p.z + 0.1 * p.x});
  const double det = 1.3 * 0.8 * 1.1 - 0.2 * 0.8 * 0.1;
  CHECK(enclosedVolume(c.membrane, y, c.rings, c.nodes_per_ring) == Approx(det * v).epsilon(1e-12));
}

TEST_CASE("sigma is the grains' push on the platen over the sample's cross-section, and at t0 the membrane's confinement",
          "[run][stress]") {
  // After the settling the grains are at rest between held platens, squeezed by the membrane with
  // the confining pressure plus its hoop tension sqrt(3) k_s / R_nodes (docs/model.md, "The
  // membrane"). A packing at rest under that carries an axial stress of the same order: 7 to 10 %
  // above it on the 400-, 1000- and 27 000-grain samples; 15 % is allowed here.
  PreparedSample sample = smallSample().sample;
  sample.config.test.tilt = false;
  const TriaxialTest test(sample, 1);
  const double radius = 0.5 * sample.config.sample.diameter;  // [m]
  const double push = test.granular().planeContactLoads()[1].force.z;  // [N]
  REQUIRE(push > 0.0);
  CHECK(test.axialStress() == Approx(push / (std::numbers::pi * radius * radius)).epsilon(1e-12));
  const MembraneParams& m = sample.config.membrane;
  const double confinement = m.pressure + std::sqrt(3.0) * m.spring_stiffness / (radius + 0.5 * m.node_diameter);  // [Pa]
  INFO("sigma0 " << test.initialStress() << " Pa, the membrane's confinement " << confinement << " Pa");
  CHECK(test.initialStress() == Approx(confinement).epsilon(0.15));
  CHECK(test.measure().stress_ratio == 1.0);
}

TEST_CASE("The lateral stress the grains feel: the membrane's pressure carried in to them and its hoop tension",
          "[run][stress]") {
  // After the settling the light nodes rest on the grains: the grains' radial push on them
  // balances the pressure on the node surface (radius R_n) and the lattice's hoop tension
  // sqrt(3) k_s per unit length, so over the grains' surface (radius R_g = R_n - d_m / 2) the
  // confinement is (sigma_c R_n + sqrt(3) k_s) / R_g. The end rings are held: the platens take
  // their half rows, one ring spacing of the height H. The lattice is a cylinder only roughly (a
  // polygon of 40 nodes a ring here, dipping between the grains), hence the margin.
  PreparedSample sample = smallSample().sample;
  sample.config.test.tilt = false;
  const TriaxialTest test(sample, 1);
  const MembraneParams& m = sample.config.membrane;
  const MembraneSystem layout = withMembrane(sample);
  const double r_g = 0.5 * sample.config.sample.diameter, r_n = r_g + 0.5 * m.node_diameter;  // [m]
  const double h = sample.top_z - sample.bottom_z, held = h / (layout.rings - 1);               // [m]
  const double expected = (m.pressure * r_n + std::sqrt(3.0) * m.spring_stiffness) / r_g * (h - held) / h;  // [Pa]
  const TestMeasures measures = test.measure();
  INFO("lateral stress " << measures.lateral_stress << " Pa against " << expected << " Pa");
  CHECK(measures.lateral_stress == Approx(expected).epsilon(0.04));
  CHECK(measures.lateral_friction_angle_deg ==
        Approx(std::asin((measures.stress - measures.lateral_stress) / (measures.stress + measures.lateral_stress)) * 180 /
               std::numbers::pi)
            .epsilon(1e-12));
}

TEST_CASE("At t0 the grains are confined alike on all sides: q is near zero and p near the confinement",
          "[run][stress]") {
  // The axial stress at rest is within 15 % of the membrane's confinement (above) and the lateral
  // stress within 4 % of it: q = s1 - s3 is at most a fifth of p = (s1 + 2 s3) / 3, where a
  // shear test reaches q / p of 1 and more. Both stresses over the grains' own radius R_g.
  PreparedSample sample = smallSample().sample;
  sample.config.test.tilt = false;
  const TriaxialTest test(sample, 1);
  const TestMeasures m = test.measure();
  INFO("p " << m.mean_stress << " Pa, q " << m.deviator_stress << " Pa, sigma_c " << m.confining_pressure << " Pa");
  CHECK(m.confining_pressure == sample.config.membrane.pressure);
  CHECK(3.0 * m.mean_stress - m.deviator_stress == Approx(3.0 * m.lateral_stress).epsilon(1e-12));  // 3 s3
  // s1 = p + 2 q / 3: the grains' force over pi R_g^2, R_g within a few percent of the prepared R.
  CHECK(m.mean_stress + 2.0 * m.deviator_stress / 3.0 == Approx(m.stress).epsilon(0.1));
  CHECK(std::abs(m.deviator_stress) < 0.2 * m.mean_stress);
  CHECK(m.mean_stress > m.confining_pressure);  // the hoop tension adds to it
}

TEST_CASE("Under a constant confinement the stress path rises with dq/dp = 3", "[run][stress]") {
  // sigma3 held, sigma1 rising: dq = d sigma1 and dp = d sigma1 / 3. The membrane holds the
  // confinement only roughly (the lateral stress the grains feel moves by a few percent while
  // the axial stress doubles), hence the margin.
  test::TempDir tmp;
  TestParams params = shortTest(false);
  params.settle_steps = 5000;  // the membrane on the grains (the default)
  params.series_every = 10;
  const Series series = runToEnd(smallSample(), params, tmp.file("run"));
  const std::vector<double>& p = series["p_Pa"];
  const std::vector<double>& q = series["q_Pa"];
  double mp = 0.0, mq = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) mp += p[k], mq += q[k];
  mp /= static_cast<double>(p.size()), mq /= static_cast<double>(p.size());
  double pq = 0.0, pp = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) pq += (p[k] - mp) * (q[k] - mq), pp += (p[k] - mp) * (p[k] - mp);
  INFO("q from " << q.front() << " to " << q.back() << " Pa over " << p.size() << " lines");
  REQUIRE(q.back() - q.front() > 0.5 * p.front());  // the path has risen
  CHECK(pq / pp == Approx(3.0).epsilon(0.1));
}

TEST_CASE("A sample whose membrane is drawn in has compacted: a positive volumetric strain", "[run][stress]") {
  // The membrane's free nodes moved 1 % towards the axis (the end rings stay on their platens):
  // the enclosed volume falls by 1 - 0.99^2 over all but about half the two end bands of rings.
  const PreparedSample& sample = smallSample().sample;
  const TriaxialTest test(sample, 1);
  TestState state = test.save();
  double low = 1.0, high = -1.0;
  for (std::size_t i = 0; i < state.granular.bodies.size(); ++i)
    if (state.granular.bodies.id[i] >= test.grainCount())
      low = std::min(low, state.granular.bodies.position[i].z), high = std::max(high, state.granular.bodies.position[i].z);
  const double s = 0.99;
  for (std::size_t i = 0; i < state.granular.bodies.size(); ++i) {
    Vec3& x = state.granular.bodies.position[i];
    if (state.granular.bodies.id[i] >= test.grainCount() && x.z > low + 1e-9 && x.z < high - 1e-9) x.x *= s, x.y *= s;
  }
  const TriaxialTest drawn_in(sample, state, 1);
  const double expected = 1.0 - s * s;
  const double rings = static_cast<double>(withMembrane(sample).rings);
  const TestMeasures after = drawn_in.measure();
  INFO("volumetric strain " << after.volumetric_strain << " of " << expected);
  CHECK(after.volumetric_strain > expected * (1.0 - 1.0 / (rings - 1.0)) - 1e-4);
  CHECK(after.volumetric_strain < expected);
}

TEST_CASE("Every field of a test's state survives the checkpoint", "[run][checkpoint]") {
  // The state of a tilting test after 150 steps under stress control (the servo has set the
  // drive's segment): grains, membrane, platen, lists.
  test::TempDir tmp;
  PreparedSample sample = smallSample().sample;
  TestParams& p = sample.config.test;
  p.control = TestParams::Control::Stress;
  p.axial_stress = 1000.0, p.stress_rate = 1e5, p.hold_time = 1e-3;
  TriaxialTest test(sample, 1);
  test.advance(150);
  TestState saved = test.save();
  saved.servo_feedforward = {-1.5, -3.0};  // constant volume's, set by hand: a stress test has none
  // Every array holds something, so that each is carried through the file (one empty array
  // would round-trip whatever the reader did with it).
  forEachStateField(saved, [](const std::string& name, const auto& value) {
    if constexpr (requires { value.size(); }) {
      INFO(name);
      CHECK(value.size() > 0);
    }
  });
  const RunBookkeeping run{{{"snapshots/snapshot-0000.h5", 1e-3, 2e-4, 400, 700, 1300}}, 12345, 2e-4};
  const std::string path = tmp.file("checkpoint.h5");
  writeCheckpoint(path, saved, run, "# config\n");

  TestState read;
  RunBookkeeping read_run;
  readCheckpoint(path, withMembrane(sample).model, read, read_run);
  CHECK(read == saved);  // the compiler's member-wise comparison, independent of the field lists
  CHECK(read_run.series_bytes == run.series_bytes);
  CHECK(read_run.axial_strain == run.axial_strain);
  REQUIRE(read_run.snapshots.size() == 1);
  CHECK(read_run.snapshots[0].file == run.snapshots[0].file);
  CHECK(read_run.snapshots[0].triangles == 1300);
  CHECK(readCheckpointStrain(path) == run.axial_strain);

  // The field lists name every member: the paths below are the checkpoint's datasets.
  Hdf5Reader h5(path);
  for (const char* name : {"state/simulation/bodies/wrench", "state/simulation/neighbors/listed_position",
                           "state/simulation/plane_histories/1", "state/platen/q", "state/initial_volume_m3",
                           "state/platen/drive", "state/servo_modulus_Pa", "state/membrane_pressure_Pa",
                           "state/servo_feedforward_Pa", "state/servo_pressure_Pa"})
    CHECK(h5.has(name));
  CHECK(h5.shape("state/simulation/bodies/wrench")[1] == 7);
  CHECK(h5.shape("state/simulation/planes")[1] == 12);
}

TEST_CASE("A checkpoint that does not fit the test is refused with its dataset named", "[run][checkpoint]") {
  test::TempDir tmp;
  const PreparedSample& sample = smallSample().sample;
  const TriaxialTest test(sample, 1);
  const std::string path = tmp.file("checkpoint.h5");
  writeCheckpoint(path, test.save(), RunBookkeeping{}, "");
  Model model = withMembrane(sample).model;
  TestState state;
  RunBookkeeping run;
  model.planes.pop_back();  // a sample with one plane less
  CHECK_THROWS_WITH(readCheckpoint(path, model, state, run), Catch::Contains("state/simulation/planes"));
  {
    Hdf5Writer damaged(path, Hdf5Writer::Update{});
    damaged.write("state/simulation/bodies/position", std::vector<double>(10, 0.0), 2);
    damaged.commit();
  }
  CHECK_THROWS_WITH(readCheckpoint(path, withMembrane(sample).model, state, run),
                    Catch::Contains("state/simulation/bodies/position"));
  {
    Hdf5Writer old(path, true);
    old.write("bodies/id", std::vector<std::int64_t>{0});
    old.commit();
  }
  CHECK_THROWS_WITH(readCheckpoint(path, withMembrane(sample).model, state, run), Catch::Contains("older triax"));
}

TEST_CASE("The field lists' member count follows the structs", "[checkpoint]") {
  struct Probe {
    std::vector<double> a;
    WallLoad b;  // an aggregate member counts once
    double c = 0.0;
  };
  STATIC_REQUIRE(detail::aggregateMemberCount<Probe>() == 3);
  STATIC_REQUIRE(detail::aggregateMemberCount<BodyStore>() == 15);
  STATIC_REQUIRE(detail::aggregateMemberCount<SimulationState>() == 13);
  STATIC_REQUIRE(detail::aggregateMemberCount<TestState>() == 12);
}
