// triax study: many runs, one reproducible result (docs/study.md). Samples are prepared, the
// tests run on them, analysed and pooled into one folder; the same command again continues.
#include <omp.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "Commands.hpp"
#include "TriaxVersion.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/Study.hpp"

namespace triax::cli {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void requestStudyStop(int) { g_stop = 1; }

}  // namespace

Runner addStudyCommand(CLI::App& app) {
  struct Options {
    std::string file, out, kernel = "auto";
    int threads = 0, parallel = 1;
    double checkpoint_minutes = 10.0;
    bool no_figures = false, quiet = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "study", "Prepare samples, run tests on them, analyse and pool the results in one folder; run again to continue");
  cmd->add_option("STUDY", o->file, "Study file (TOML, docs/study.md), e.g. studies/small.toml")->required();
  cmd->add_option("--out", o->out, "Study folder (made if new; an existing one is continued)")->required();
  cmd->add_option("--parallel", o->parallel, "Runs at once, sharing the threads (default 1)");
  cmd->add_option("--threads", o->threads, "OpenMP threads in all (default: all cores)");
  cmd->add_option("--kernel", o->kernel, kKernelOptionHelp);
  cmd->add_option("--checkpoint-minutes", o->checkpoint_minutes,
                  "A run's checkpoint at least this often in wall-clock time (default 10)");
  cmd->add_flag("--no-figures", o->no_figures, "No figures (no Python needed)");
  cmd->add_flag("--quiet", o->quiet, "No progress line and no log");
  return [o]() {
    if (o->parallel < 1) throw InputError("--parallel must be at least 1");
    if (!(o->checkpoint_minutes > 0.0)) throw InputError("--checkpoint-minutes must be positive");
    std::ifstream in(o->file);
    if (!in) throw InputError(o->file + ": no such study file");
    std::stringstream text;
    text << in.rdbuf();
    const StudyPlan plan = readStudyText(text.str(), o->file, std::filesystem::path(o->file).parent_path().string());
    StudySettings s;
    s.threads = o->threads > 0 ? o->threads : omp_get_num_procs();
    s.parallel = o->parallel;
    s.kernel = parseKernelTarget(o->kernel);
    s.version = TRIAX_VERSION;
    s.checkpoint_seconds = 60.0 * o->checkpoint_minutes;
    s.figures = !o->no_figures;
    g_stop = 0;
    std::signal(SIGINT, requestStudyStop);
    std::signal(SIGTERM, requestStudyStop);
    s.stop_requested = [] { return g_stop != 0; };
    const bool terminal = ::isatty(2) != 0;
    if (!o->quiet) {
      // A terminal gets one line redrawn every second; a log file a line every minute.
      auto last = std::make_shared<std::chrono::steady_clock::time_point>();
      s.progress = [terminal, last](const std::string& line) {
        const auto now = std::chrono::steady_clock::now();
        if (!terminal && now - *last < std::chrono::minutes(1)) return;
        *last = now;
        std::fprintf(stderr, terminal ? "\r%-150.150s" : "%s\n", line.c_str());
        std::fflush(stderr);
      };
      s.log = [terminal](const std::string& line) {
        std::fprintf(stderr, "%s[study] %s\n", terminal ? "\r\033[K" : "", line.c_str());
        std::fflush(stderr);
      };
      std::fprintf(stderr, "[study] %zu samples, %zu runs into %s (%d threads, %d at once)\n", plan.samples.size(),
                   plan.runs.size(), o->out.c_str(), s.threads, s.parallel);
    }
    const StudyOutcome outcome = runStudy(plan, text.str(), o->out, s);
    if (outcome == StudyOutcome::Stopped) {
      std::fprintf(stderr, "\ntriax: the study stopped; what it did is kept. Continue with the same command:\n  triax study %s --out %s\n",
                   o->file.c_str(), o->out.c_str());
      return 130;
    }
    if (!o->quiet)
      std::fprintf(stderr, "%sresults in %s: summary.csv, bands.csv, correlation/, figures/\n", terminal ? "\n" : "",
                   o->out.c_str());
    return 0;
  };
}

}  // namespace triax::cli
