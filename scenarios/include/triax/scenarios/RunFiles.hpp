#pragma once
// The files of a run folder (docs/formats.md, "Run folder"): series.csv, the HDF5 snapshots and
// the XDMF index ParaView opens, and the checkpoint. Every file but series.csv is written under
// a temporary name and renamed into place; series.csv grows by whole lines.
#include <cstdint>
#include <string>
#include <vector>

#include "triax/scenarios/TriaxialTest.hpp"

namespace triax {

// The column names of series.csv, and one line of it (with the run's speed in steps/s).
std::string seriesHeader();
std::string seriesLine(const TestMeasures& m, double steps_per_second);

// What a snapshot holds, for the XDMF index.
struct SnapshotEntry {
  std::string file;  // relative to the run folder
  double time = 0.0, axial_strain = 0.0;
  std::size_t grains = 0, nodes = 0, triangles = 0;
};

// Grains by id (position, radius, velocity, angular velocity, orientation, contacts), membrane
// nodes and triangles, the platen's pose, with time, strain, config and program version.
SnapshotEntry writeSnapshot(const std::string& run_dir, const std::string& file, const TriaxialTest& test,
                            const std::string& config_text, const std::string& version);
// The snapshots' own analysis datasets (triax analyze) become attributes too.
void writeXdmf(const std::string& path, const std::vector<SnapshotEntry>& snapshots);
// The snapshots of a run folder as its files say, in order.
std::vector<SnapshotEntry> listSnapshots(const std::string& run_dir);

// Where the run is besides the test's state.
struct RunBookkeeping {
  std::vector<SnapshotEntry> snapshots;
  std::uint64_t series_bytes = 0;  // length of series.csv at the checkpoint
  double axial_strain = 0.0;       // of the checkpoint, for a reader that wants to know where it is
};

void writeCheckpoint(const std::string& path, const TestState& state, const RunBookkeeping& run,
                     const std::string& config_text);
// `model` gives what the file does not hold (plane names). Throws InputError naming the problem.
void readCheckpoint(const std::string& path, const Model& model, TestState& state, RunBookkeeping& run);
// The axial strain a checkpoint was written at (without reading its state).
double readCheckpointStrain(const std::string& path);

}  // namespace triax
