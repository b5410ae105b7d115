#include "triax/scenarios/StudyPlan.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "triax/formats/ConfigTable.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/SampleFiles.hpp"

namespace triax {
namespace {

namespace fs = std::filesystem;

// The paper's tests: A and B at 10 mm/s, C and D at 20 mm/s; A and C may tilt.
const std::vector<StudyTest> kPaperTests = {{"A", "[test]\nvelocity = 0.01\ntilt = true\n"},
                                            {"B", "[test]\nvelocity = 0.01\ntilt = false\n"},
                                            {"C", "[test]\nvelocity = 0.02\ntilt = true\n"},
                                            {"D", "[test]\nvelocity = 0.02\ntilt = false\n"}};

// The tables of the triaxial config a sample may give (docs/config.md), and those a test may.
const std::vector<std::string> kSampleTables = {"contact", "particles", "time", "neighbor", "sample",
                                                "membrane", "preparation", "test"};
const std::vector<std::string> kTestTables = {"contact", "time"};

void checkName(const std::string& name, const std::string& what, const std::string& source) {
  const bool ok = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.';
  });
  if (!ok) throw InputError(source + ": " + what + " name '" + name + "' must be letters, digits, '-', '_' or '.'");
}

std::vector<double> strains(const toml::table& t, const char* key, const std::string& where) {
  std::vector<double> out;
  const toml::node* node = t.get(key);
  if (!node) return out;
  const toml::array* array = node->as_array();
  if (!array) throw InputError(where + "." + key + " must be an array of strains");
  for (const toml::node& v : *array) {
    const std::optional<double> x = v.value<double>();
    if (!x || !(*x > 0.0 && *x < 1.0)) throw InputError(where + "." + key + ": every strain must lie in (0, 1)");
    out.push_back(*x);
  }
  if (!std::is_sorted(out.begin(), out.end()) || std::adjacent_find(out.begin(), out.end()) != out.end())
    throw InputError(where + "." + key + " must be ascending");
  return out;
}

std::vector<std::string> names(const toml::table& t, const char* key, const std::string& where) {
  std::vector<std::string> out;
  const toml::node* node = t.get(key);
  if (!node) return out;
  const toml::array* array = node->as_array();
  if (!array) throw InputError(where + "." + key + " must be an array of names");
  for (const toml::node& v : *array) {
    const std::optional<std::string> s = v.value<std::string>();
    if (!s) throw InputError(where + "." + key + " must hold names (strings)");
    out.push_back(*s);
  }
  return out;
}

// The subtables of `t` among `allowed`, as TOML text (tables of the triaxial config); every other
// key of `t` must be in `keys`.
std::string tablesText(const toml::table& t, const std::vector<std::string>& allowed, const std::vector<std::string>& keys,
                       const std::string& where) {
  toml::table tables;
  for (auto&& [key, value] : t) {
    const std::string k(key.str());
    if (value.is_table()) {
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end())
        throw InputError(where + ": unknown table '" + k + "'");
      tables.insert(k, *value.as_table());
    } else if (std::find(keys.begin(), keys.end(), k) == keys.end()) {
      throw InputError(where + ": unknown key '" + k + "'");
    }
  }
  std::ostringstream o;
  o << tables;
  return o.str();
}

bool onGrid(double strain, double every) {
  const double k = strain / every;
  return std::abs(k - std::round(k)) < 1e-6;
}

}  // namespace

std::vector<double> runStops(const StudyPlan& plan, const StudyRun& run) {
  std::vector<double> out;
  for (const double s : plan.stages)
    if (s < run.config.test.to_strain - 1e-12) out.push_back(s);
  out.push_back(run.config.test.to_strain);
  return out;
}

namespace {

// [study]: the strains, the analyses, the pool.
void readStudyTable(const toml::table& root, const std::string& source, StudyPlan& plan) {
  const toml::table* study = subTable(root, "study", source);
  const toml::table empty;
  const toml::table& s = study ? *study : empty;
  {
    TableReader r(study, "study", source);
    plan.to_strain = r.positive("to_strain", plan.to_strain);
    plan.analysis_interval = r.positive("analysis_interval", plan.analysis_interval);
    plan.band_at = r.number("band_at", 0.0);
  }
  for (auto&& [key, value] : s) {  // the arrays are read below
    const std::string k(key.str());
    if (k != "to_strain" && k != "analysis_interval" && k != "band_at" && k != "stages" && k != "analyse_at" && k != "pool")
      throw InputError(source + ": unknown key 'study." + k + "'");
  }
  if (!(plan.to_strain < 1.0)) throw InputError(source + ": study.to_strain must lie in (0, 1)");
  plan.stages = strains(s, "stages", source + ": study");
  plan.analyse_at = strains(s, "analyse_at", source + ": study");
  plan.pool = names(s, "pool", source + ": study");
  if (!plan.analyse_at.empty() && !(plan.analysis_interval <= plan.analyse_at.front() + 1e-12))
    throw InputError(source + ": study.analysis_interval must not exceed the first of study.analyse_at");
  if (plan.band_at == 0.0 && !plan.analyse_at.empty()) plan.band_at = plan.analyse_at.back();
  if (plan.band_at != 0.0 &&
      std::none_of(plan.analyse_at.begin(), plan.analyse_at.end(), [&](double a) { return std::abs(a - plan.band_at) < 1e-12; }))
    throw InputError(source + ": study.band_at must be one of study.analyse_at");
}

// The tests: the paper's, then those of [[test]].
void readTests(const toml::table& root, const std::string& source, StudyPlan& plan) {
  plan.tests = kPaperTests;
  if (const toml::node* node = root.get("test")) {
    const toml::array* array = node->as_array();
    if (!array) throw InputError(source + ": [[test]] must be an array of tables");
    for (const toml::node& entry : *array) {
      const toml::table* t = entry.as_table();
      if (!t) throw InputError(source + ": [[test]] must be an array of tables");
      TableReader r(t, "test", source);
      StudyTest test;
      test.name = r.text("name", "");
      checkName(test.name, "test", source);
      const std::string where = source + ": test '" + test.name + "'";
      for (const StudyTest& other : plan.tests)
        if (other.name == test.name) throw InputError(where + ": a test of this name exists already (A-D are the paper's)");
      // Every key but the name is a [test] key; [test.contact] and [test.time] replace the sample's.
      toml::table keys, tables;
      for (auto&& [key, value] : *t) {
        const std::string k(key.str());
        if (k == "name") continue;
        if (const toml::table* sub = value.as_table()) {
          if (std::find(kTestTables.begin(), kTestTables.end(), k) == kTestTables.end())
            throw InputError(where + ": unknown table '" + k + "' (a test may give [test.contact] and [test.time])");
          tables.insert(k, *sub);
        } else {
          keys.insert(k, value);
        }
      }
      tables.insert("test", keys);
      std::ostringstream written;
      written << tables;
      test.tables = written.str();
      applyTriaxialConfigKeys(TriaxialConfig{}, test.tables, where);  // every key must exist
      plan.tests.push_back(test);
    }
  }
}

// [[sample]]: each from a folder, or a config to prepare.
void readSamples(const toml::table& root, const std::string& source, const std::string& base_dir, StudyPlan& plan) {
  const toml::node* node = root.get("sample");
  if (!node) throw InputError(source + ": no [[sample]]: a study needs at least one sample");
  const toml::array* array = node->as_array();
  if (!array) throw InputError(source + ": [[sample]] must be an array of tables");
  for (const toml::node& entry : *array) {
    const toml::table* t = entry.as_table();
    if (!t) throw InputError(source + ": [[sample]] must be an array of tables");
    StudySample sample;
    TableReader r(t, "sample", source);
    sample.name = r.text("name", "");
    checkName(sample.name, "sample", source);
    const std::string where = source + ": sample '" + sample.name + "'";
    for (const StudySample& other : plan.samples)
      if (other.name == sample.name) throw InputError(where + ": two samples of this name");
    const std::string folder = r.text("folder", ""), config = r.text("config", "");
    const bool has_grains = r.has("grains"), has_seed = r.has("seed");
    const std::int64_t grains = r.integer("grains", 0), seed = r.integer("seed", 0);
    sample.tests = names(*t, "tests", where);
    if (r.has("to_strain")) {
      sample.to_strain = r.positive("to_strain", 0.0);
      if (!(*sample.to_strain < 1.0)) throw InputError(where + ": to_strain must lie in (0, 1)");
    }
    const std::string tables =
        tablesText(*t, kSampleTables, {"name", "folder", "config", "grains", "seed", "tests", "to_strain"}, where);
    if (sample.tests.empty()) throw InputError(where + ": 'tests' must name at least one test");
    if (!folder.empty()) {
      if (!config.empty() || has_grains || has_seed || !tables.empty())
        throw InputError(where + ": a sample from a folder takes no config, grains, seed or tables");
      sample.folder = (fs::path(base_dir) / folder).lexically_normal().string();
      sample.config = readSampleFolder(sample.folder).sample.config;
    } else {
      TriaxialConfig c = config.empty() ? TriaxialConfig{} : readTriaxialConfigFile((fs::path(base_dir) / config).string());
      if (!tables.empty()) c = applyTriaxialConfigKeys(c, tables, where);
      if (has_grains) c = withGrainCount(c, grains);
      if (has_seed) {
        if (seed < 0) throw InputError(where + ": seed must be zero or positive");
        c.preparation.seed = static_cast<std::uint64_t>(seed);
      }
      c.validate();
      sample.config = c;
    }
    plan.samples.push_back(sample);
  }
}

// The runs: each sample with each of its tests, their snapshots on the analyses' strains.
void planRuns(const std::string& source, StudyPlan& plan) {
  for (std::size_t si = 0; si < plan.samples.size(); ++si) {
    const StudySample& sample = plan.samples[si];
    for (const std::string& test_name : sample.tests) {
      const auto found = std::find_if(plan.tests.begin(), plan.tests.end(), [&](const StudyTest& t) { return t.name == test_name; });
      if (found == plan.tests.end())
        throw InputError(source + ": sample '" + sample.name + "' names test '" + test_name + "', which is not defined");
      StudyRun run;
      run.name = sample.name + "-" + test_name;
      run.sample = si;
      run.test = static_cast<std::size_t>(found - plan.tests.begin());
      TriaxialConfig c = sample.config;
      c.test.to_strain = sample.to_strain.value_or(plan.to_strain);
      run.config = applyTriaxialConfigKeys(c, found->tables, source + ": test '" + test_name + "'");
      const TestParams& p = run.config.test;
      for (const double a : plan.analyse_at) {
        if (a > p.to_strain + 1e-12) continue;
        if (!onGrid(a, p.snapshot_every) || !onGrid(a - plan.analysis_interval, p.snapshot_every))
          throw InputError(source + ": run '" + run.name + "' takes snapshots every " + std::to_string(p.snapshot_every) +
                           " of strain: the analysis at " + std::to_string(a) + " needs snapshots at it and " +
                           std::to_string(plan.analysis_interval) + " before it");
      }
      for (const StudyRun& other : plan.runs)
        if (other.name == run.name) throw InputError(source + ": two runs named '" + run.name + "'");
      plan.runs.push_back(run);
    }
  }
}

}  // namespace

StudyPlan readStudyText(const std::string& text, const std::string& source, const std::string& base_dir) {
  const toml::table root = parseTomlText(text, source);
  rejectUnknownKeys(root, {"study", "sample", "test"}, source);
  StudyPlan plan;
  plan.source = source;
  readStudyTable(root, source, plan);
  readTests(root, source, plan);
  readSamples(root, source, base_dir, plan);
  planRuns(source, plan);
  for (const std::string& name : plan.pool)
    if (std::none_of(plan.samples.begin(), plan.samples.end(), [&](const StudySample& x) { return x.name == name; }) &&
        std::none_of(plan.runs.begin(), plan.runs.end(), [&](const StudyRun& x) { return x.name == name; }))
      throw InputError(source + ": study.pool names '" + name + "', which is neither a sample nor a run");
  return plan;
}

bool StudyPlan::pools(const StudyRun& run) const {
  const auto named = [&](const std::string& name) { return std::find(pool.begin(), pool.end(), name) != pool.end(); };
  return pool.empty() || named(run.name) || named(samples[run.sample].name);
}

StudyPlan readStudyFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": no such study file");
  std::ostringstream text;
  text << in.rdbuf();
  return readStudyText(text.str(), path, fs::path(path).parent_path().string());
}

}  // namespace triax
