// The study file's plan: which runs the correlation pools.
#include <catch2/catch.hpp>

#include "triax/granular/Error.hpp"
#include "triax/scenarios/StudyPlan.hpp"

using namespace triax;

namespace {

const char* const kTwoSamples = R"(
[study]
to_strain = 0.02
analyse_at = [0.02]
[[sample]]
name = "one"
grains = 400
tests = ["A", "B", "lubricated"]
[[sample]]
name = "two"
grains = 400
seed = 2
tests = ["A", "B"]
to_strain = 0.01
[[test]]
name = "lubricated"
platen_friction = 0
)";

std::vector<std::string> pooled(const std::string& pool) {
  std::string text = kTwoSamples;
  text.replace(text.find("to_strain = 0.01"), 16, "");
  text.replace(text.find("[study]\n"), 8, "[study]\npool = " + pool + "\n");
  const StudyPlan with_pool = readStudyText(text, "pool.toml", ".");
  std::vector<std::string> names;
  for (const StudyRun& r : with_pool.runs)
    if (with_pool.pools(r)) names.push_back(r.name);
  return names;
}

}  // namespace

TEST_CASE("The correlation pools the runs of the samples and the runs the pool names", "[study]") {
  using V = std::vector<std::string>;
  CHECK(pooled("[]") == V{"one-A", "one-B", "one-lubricated", "two-A", "two-B"});
  CHECK(pooled("[\"two\"]") == V{"two-A", "two-B"});
  CHECK(pooled("[\"one-A\", \"one-B\", \"two\"]") == V{"one-A", "one-B", "two-A", "two-B"});
  CHECK_THROWS_WITH(pooled("[\"three\"]"), Catch::Contains("pool.toml") && Catch::Contains("'three'") &&
                                                Catch::Contains("neither a sample nor a run"));
}

TEST_CASE("A run ends where its test says, else its sample, else the study", "[study]") {
  std::string text = kTwoSamples;
  text.replace(text.find("platen_friction = 0"), 19, "platen_friction = 0\nto_strain = 0.015");
  const StudyPlan plan = readStudyText(text, "ends.toml", ".");
  std::vector<std::pair<std::string, double>> ends;
  for (const StudyRun& r : plan.runs) ends.emplace_back(r.name, r.config.test.to_strain);
  CHECK(ends == std::vector<std::pair<std::string, double>>{
                    {"one-A", 0.02}, {"one-B", 0.02}, {"one-lubricated", 0.015}, {"two-A", 0.01}, {"two-B", 0.01}});
  CHECK(plan.runs[2].config.test.platen_friction == 0.0);
  text.replace(text.find("to_strain = 0.01\n"), 17, "to_strain = 1.5\n");
  CHECK_THROWS_WITH(readStudyText(text, "ends.toml", "."), Catch::Contains("sample 'two'") && Catch::Contains("to_strain"));
}
