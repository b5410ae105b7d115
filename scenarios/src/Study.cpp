#include "triax/scenarios/Study.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "triax/formats/AtomicFile.hpp"
#include "triax/granular/Error.hpp"
#include "triax/scenarios/BandReport.hpp"
#include "triax/scenarios/Preparation.hpp"
#include "triax/scenarios/RunFiles.hpp"
#include "triax/scenarios/SampleFiles.hpp"
#include "triax/scenarios/StudyResults.hpp"
#include "triax/scenarios/TestRun.hpp"

namespace triax {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// Thrown out of a preparation's progress when a stop is asked for: a preparation has no
// checkpoint, it starts again on the next run of the study.
struct PreparationStopped {};

struct Task {
  enum class Kind { Prepare, Advance, Analyse } kind;
  std::size_t index = 0;  // sample (Prepare) or run (Advance, Analyse)
  double strain = 0.0;    // the stop of an Advance, the strain of an Analyse
  int level = 0;          // an Advance's stage: every Advance of a lower level goes first
  std::vector<std::size_t> after;  // tasks that must be done first
  bool done = false, running = false;
};

// What a worker is doing, for the progress line.
struct WorkerStatus {
  std::string what;
  std::size_t run = static_cast<std::size_t>(-1);  // the run it advances, if any
  double strain = 0.0, ratio = 0.0, steps_per_second = 0.0;
};

std::string runDir(const std::string& dir, const StudyRun& r) { return dir + "/runs/" + r.name; }
std::string sampleDir(const std::string& dir, const StudySample& s) { return dir + "/samples/" + s.name; }

bool sampleReady(const std::string& path) { return fs::exists(path + "/sample.toml"); }

// The run's checkpoint is at `strain` or beyond.
bool runReached(const std::string& path, double strain) {
  return fs::exists(path + "/checkpoint.h5") && fs::exists(path + "/report.txt") &&
         readCheckpointStrain(path + "/checkpoint.h5") >= strain - 1e-9;
}

// Samples and runs already in the folder must be the study's: nothing is prepared or run twice
// under one name with two meanings.
void checkFolder(const StudyPlan& plan, const std::string& dir) {
  for (const StudySample& s : plan.samples) {
    const std::string path = sampleDir(dir, s);
    if (!sampleReady(path)) continue;
    if (writeTriaxialConfigText(readSampleFolder(path).sample.config) != writeTriaxialConfigText(s.config))
      throw InputError("'" + path + "' was prepared with another config than the study's sample '" + s.name +
                       "' (use another folder, or remove it)");
  }
  for (const StudyRun& r : plan.runs) {
    const std::string path = runDir(dir, r);
    if (!fs::exists(path + "/run.toml")) continue;
    TriaxialConfig there = readTriaxialConfigFile(path + "/run.toml"), wanted = r.config;
    there.test.to_strain = wanted.test.to_strain = 0.5;  // a run may be taken further
    if (writeTriaxialConfigText(there) != writeTriaxialConfigText(wanted))
      throw InputError("'" + path + "' is a run of another test than the study's run '" + r.name +
                       "' (use another folder, or remove it)");
  }
}

Task makeTask(Task::Kind kind, std::size_t index, double strain = 0.0, int level = 0) {
  Task t;
  t.kind = kind;
  t.index = index;
  t.strain = strain;
  t.level = level;
  return t;
}

std::vector<Task> makeTasks(const StudyPlan& plan, const std::string& dir) {
  std::vector<Task> tasks;
  // A sample is prepared just before its first run is due (a worker takes the first ready task),
  // so that the first sample's runs do not wait for every sample.
  const std::size_t none = static_cast<std::size_t>(-1);
  std::vector<std::size_t> prepare(plan.samples.size(), none);
  auto prepared = [&](std::size_t s) {
    if (prepare[s] == none) {
      prepare[s] = tasks.size();
      tasks.push_back(makeTask(Task::Kind::Prepare, s));
      tasks.back().done = sampleReady(sampleDir(dir, plan.samples[s]));
    }
    return prepare[s];
  };
  auto levelOf = [&](double stop) {
    return static_cast<int>(std::count_if(plan.stages.begin(), plan.stages.end(), [&](double s) { return s < stop - 1e-12; }));
  };
  // Advances level by level (so that, one worker or many, every run reaches a stage before any
  // goes on), each run's analyses after the advance that reaches them.
  int levels = 0;
  for (const StudyRun& r : plan.runs) levels = std::max(levels, levelOf(r.config.test.to_strain) + 1);
  std::vector<std::size_t> previous(plan.runs.size(), none);  // a run's last advance
  std::vector<double> reached(plan.runs.size(), 0.0);                // the strain it stops at
  for (int level = 0; level < levels; ++level) {
    std::vector<std::size_t> lower;  // the advances of the levels below
    for (std::size_t k = 0; k < tasks.size(); ++k)
      if (tasks[k].kind == Task::Kind::Advance) lower.push_back(k);
    for (std::size_t ri = 0; ri < plan.runs.size(); ++ri) {
      const StudyRun& r = plan.runs[ri];
      for (const double stop : runStops(plan, r)) {
        if (levelOf(stop) != level) continue;
        const std::size_t preparation = prepared(r.sample);
        Task t = makeTask(Task::Kind::Advance, ri, stop, level);
        t.after = lower;
        t.after.push_back(preparation);
        if (previous[ri] != none) t.after.push_back(previous[ri]);
        t.done = runReached(runDir(dir, r), stop);
        previous[ri] = tasks.size();
        tasks.push_back(t);
        for (const double a : plan.analyse_at) {
          if (!(a > reached[ri] + 1e-12 && a <= stop + 1e-12)) continue;
          Task analyse = makeTask(Task::Kind::Analyse, ri, a, level);
          analyse.after = {previous[ri]};
          analyse.done = fs::exists(analysisPath(dir, r, a) + ".csv");
          tasks.push_back(analyse);
        }
        reached[ri] = stop;
      }
    }
  }
  return tasks;
}

class StudyRunner {
 public:
  StudyRunner(const StudyPlan& plan, const std::string& dir, const StudySettings& settings)
      : plan_(plan), dir_(dir), settings_(settings), tasks_(makeTasks(plan, dir)),
        status_(static_cast<std::size_t>(std::max(1, settings.parallel))) {}

  StudyOutcome run() {
    const int workers = std::max(1, std::min(settings_.parallel, static_cast<int>(plan_.runs.size())));
    threads_per_worker_ = std::max(1, settings_.threads / workers);
    start_ = Clock::now();
    std::vector<std::thread> pool;
    for (int w = 0; w < workers; ++w) pool.emplace_back([this, w] { work(static_cast<std::size_t>(w)); });
    {
      std::unique_lock lock(mutex_);
      while (!finished()) {
        changed_.wait_for(lock, std::chrono::seconds(1));
        if (settings_.stop_requested && settings_.stop_requested()) stop_ = true;
        report(lock);
      }
    }
    for (std::thread& t : pool) t.join();
    if (error_) std::rethrow_exception(error_);
    const bool all = std::all_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.done; });
    writeStudyResults(plan_, dir_, settings_.figures, settings_.log);
    return all ? StudyOutcome::Finished : StudyOutcome::Stopped;
  }

 private:
  bool finished() const {
    const bool busy = std::any_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.running; });
    if (busy) return false;
    return stop_ || error_ || std::all_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.done; });
  }

  // The next task whose predecessors are done; nullopt if none is ready now.
  std::optional<std::size_t> next() const {
    for (std::size_t k = 0; k < tasks_.size(); ++k) {
      const Task& t = tasks_[k];
      if (t.done || t.running) continue;
      if (std::all_of(t.after.begin(), t.after.end(), [&](std::size_t a) { return tasks_[a].done; })) return k;
    }
    return std::nullopt;
  }

  void work(std::size_t worker) {
    std::unique_lock lock(mutex_);
    for (;;) {
      if (stop_ || error_ || std::all_of(tasks_.begin(), tasks_.end(), [](const Task& t) { return t.done; })) break;
      const std::optional<std::size_t> k = next();
      if (!k) {
        changed_.wait(lock);
        continue;
      }
      tasks_[*k].running = true;
      const Task task = tasks_[*k];
      lock.unlock();
      bool done = false;
      try {
        done = execute(task, worker);
        if (done) writeStudyResults(plan_, dir_, false, [this](const std::string& l) { log(l); });  // no figures yet
      } catch (const PreparationStopped&) {
        done = false;
      } catch (...) {
        lock.lock();
        if (!error_) error_ = std::current_exception();
        stop_ = true;
        tasks_[*k].running = false;
        changed_.notify_all();
        break;
      }
      lock.lock();
      tasks_[*k].running = false;
      tasks_[*k].done = done;
      if (!done) stop_ = true;
      status_[worker] = {};
      changed_.notify_all();
    }
    changed_.notify_all();
  }

  bool stopAsked() const { return stop_ || (settings_.stop_requested && settings_.stop_requested()); }

  void setStatus(std::size_t worker, WorkerStatus s) {
    std::lock_guard lock(mutex_);
    status_[worker] = std::move(s);
  }

  bool execute(const Task& t, std::size_t worker) {
    switch (t.kind) {
      case Task::Kind::Prepare: return prepare(plan_.samples[t.index], worker);
      case Task::Kind::Advance: return advance(plan_.runs[t.index], t.strain, worker);
      case Task::Kind::Analyse: analyse(plan_.runs[t.index], t.strain, worker); return true;
    }
    return false;
  }

  bool prepare(const StudySample& s, std::size_t worker) {
    const std::string path = sampleDir(dir_, s);
    log("preparing sample " + s.name);
    fs::create_directories(dir_ + "/samples");
    SampleFolder folder;
    if (!s.folder.empty()) {
      folder = readSampleFolder(s.folder);
    } else {
      folder.sample = prepareSample(s.config, threads_per_worker_, folder.report, [&](const PreparationProgress& p) {
        if (stopAsked()) throw PreparationStopped{};
        char what[160];
        std::snprintf(what, sizeof what, "preparing %s: height %.3f mm, %.2f contacts/grain", s.name.c_str(), 1e3 * p.height,
                      p.coordination);
        setStatus(worker, {what});
      });
    }
    writeSampleFolder(path, folder.sample, folder.report, false);
    log("prepared sample " + s.name + ": " + formatReport(folder.sample, folder.report));
    return true;
  }

  bool advance(const StudyRun& r, double stop, std::size_t worker) {
    const std::string path = runDir(dir_, r);
    RunSettings rs;
    rs.dir = path;
    rs.threads = threads_per_worker_;
    rs.kernel = settings_.kernel;
    rs.version = settings_.version;
    rs.checkpoint_seconds = settings_.checkpoint_seconds;
    rs.stop_requested = [this] { return stopAsked(); };
    const std::size_t index = static_cast<std::size_t>(&r - plan_.runs.data());
    rs.progress = [&, index](const TestMeasures& m, double steps_per_second, std::int64_t) {
      setStatus(worker, {r.name, index, m.axial_strain, m.stress_ratio, steps_per_second});
    };
    RunOutcome outcome;
    fs::create_directories(dir_ + "/runs");
    if (fs::exists(path + "/checkpoint.h5")) {
      log("continuing run " + r.name + " to axial strain " + std::to_string(stop));
      outcome = resumeRun(rs, stop);
    } else {
      // Killed before its first checkpoint (or never started): from the start.
      log("starting run " + r.name + " to axial strain " + std::to_string(stop));
      TriaxialConfig config = r.config;
      config.test.to_strain = stop;
      outcome = startRun(readSampleFolder(sampleDir(dir_, plan_.samples[r.sample])), config, rs, true);
    }
    if (outcome == RunOutcome::Finished) log("run " + r.name + " at axial strain " + std::to_string(stop));
    return outcome == RunOutcome::Finished;
  }

  void analyse(const StudyRun& r, double strain, std::size_t worker) {
    setStatus(worker, {"analysing " + r.name + " at " + strainLabel(strain)});
    const std::string run = runDir(dir_, r), out = analysisPath(dir_, r, strain);
    fs::create_directories(fs::path(out).parent_path());
    GrainAnalysis a = analyzeStates(run + "@" + std::to_string(strain - plan_.analysis_interval),
                                    run + "@" + std::to_string(strain));
    addAnalysisToSnapshot(a);
    // The files name the states relative to the study folder, which may then move.
    for (GrainSnapshot* state : {&a.reference, &a.current})
      state->source = fs::path(state->source).lexically_relative(dir_).string();
    // The band fitted to S (strain-<p>.bands.json) and to the maximum shear
    // (strain-<p>.max_shear.bands.json).
    std::string band_line;
    for (const ShearMeasure measure : {ShearMeasure::Intensity, ShearMeasure::MaximumShear}) {
      const std::string path = out + bandSuffix(measure);
      try {
        const analysis::BandGeometry bands = fitBands(a, measure);
        AtomicFile json(path, true);
        json.stream() << formatBandJson(bands, a, measure);
        json.commit();
        band_line += std::string(band_line.empty() ? "" : "; ") + kShearMeasureName[static_cast<int>(measure)] + ": " +
                     formatBandLine(bands);
      } catch (const InputError& e) {  // too few grains with an S: no band geometry, said so
        fs::remove(path);
        band_line = std::string("no band geometry: ") + e.what();
        break;
      }
    }
    writeAnalysisCsv(out + ".csv", a, true);  // last: its presence marks the analysis done
    log("analysed " + r.name + " at " + strainLabel(strain) + ": " + band_line);
  }

  void log(const std::string& line) {
    if (!settings_.log) return;
    std::lock_guard lock(log_mutex_);
    settings_.log(line);
  }

  // The status line: run stops done, what each worker does, the time left overall (the grain-steps
  // left at the grain-steps per second of the runs going now; a preparation counted as 1.5e5 steps).
  void report(std::unique_lock<std::mutex>&) {
    if (!settings_.progress) return;
    std::vector<double> at(plan_.runs.size(), 0.0);  // where each run is
    for (const Task& t : tasks_)
      if (t.kind == Task::Kind::Advance && t.done) at[t.index] = std::max(at[t.index], t.strain);
    double rate = 0.0;
    std::string line;
    char part[240];
    for (const WorkerStatus& w : status_) {
      if (w.what.empty()) continue;
      if (w.run < plan_.runs.size()) {
        at[w.run] = std::max(at[w.run], w.strain);
        rate += w.steps_per_second * static_cast<double>(plan_.runs[w.run].config.grains.count);
        std::snprintf(part, sizeof part, " | %s: strain %.2f %%, sigma/sigma0 %.3f, %.0f steps/s", w.what.c_str(),
                      100 * w.strain, w.ratio, w.steps_per_second);
      } else {
        std::snprintf(part, sizeof part, " | %s", w.what.c_str());
      }
      line += part;
    }
    std::size_t done = 0, total = 0;
    double left = 0.0;  // grain-steps
    for (const Task& t : tasks_) {
      if (t.kind == Task::Kind::Advance) total += 1, done += t.done;
      if (t.done) continue;
      if (t.kind == Task::Kind::Prepare) left += 1.5e5 * static_cast<double>(plan_.samples[t.index].config.grains.count);
      if (t.kind != Task::Kind::Advance) continue;
      const StudyRun& r = plan_.runs[t.index];
      const double strain = std::max(0.0, t.strain - at[t.index]);
      at[t.index] = std::max(at[t.index], t.strain);
      left += static_cast<double>(r.config.grains.count) * strain * r.config.sample.height /
              (r.config.test.velocity * r.config.model.dt);
    }
    if (rate > 0) rate_ = rate;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    std::snprintf(part, sizeof part, "study: %zu/%zu run stops done, %.0f min in", done, total, elapsed / 60.0);
    std::string head = part;
    if (rate_ > 0) {
      std::snprintf(part, sizeof part, ", about %.0f min left", left / rate_ / 60.0);
      head += part;
    }
    settings_.progress(head + line);
  }

  const StudyPlan& plan_;
  std::string dir_;
  const StudySettings& settings_;
  std::vector<Task> tasks_;
  std::vector<WorkerStatus> status_;
  int threads_per_worker_ = 1;
  Clock::time_point start_;
  double rate_ = 0.0;
  std::mutex mutex_, log_mutex_;
  std::condition_variable changed_;
  std::atomic<bool> stop_ = false;  // read by the runs' stop checks without the lock
  std::exception_ptr error_;
};

// What a killed study left half-written: the temporary files and folders of AtomicFile,
// Hdf5Writer and writeSampleFolder ("<name>.tmp.<pid>", "<name>.partial.<pid>").
void removeLeftovers(const std::string& dir) {
  std::vector<fs::path> stale;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    for (const char* mark : {".tmp.", ".partial."}) {
      const auto at = name.rfind(mark);
      if (at == std::string::npos) continue;
      const std::string pid = name.substr(at + std::string(mark).size());
      if (!pid.empty() && std::all_of(pid.begin(), pid.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
        stale.push_back(e.path());
    }
  }
  for (const fs::path& p : stale) fs::remove_all(p);
}

}  // namespace

StudyOutcome runStudy(const StudyPlan& plan, const std::string& study_text, const std::string& dir,
                      const StudySettings& settings) {
  fs::create_directories(dir);
  // One study process per folder: a second would write over the first's files. The lock goes
  // with the process, however it ends.
  const int lock = ::open((dir + "/.lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock < 0 || ::flock(lock, LOCK_EX | LOCK_NB) != 0)
    throw InputError("'" + dir + "' is in use by another triax study (or cannot be locked)");
  struct Unlock {
    int fd;
    ~Unlock() { ::close(fd); }
  } unlock{lock};
  removeLeftovers(dir);
  checkFolder(plan, dir);
  {
    AtomicFile copy(dir + "/study.toml", true);
    copy.stream() << study_text;
    copy.commit();
  }
  return StudyRunner(plan, dir, settings).run();
}

}  // namespace triax
