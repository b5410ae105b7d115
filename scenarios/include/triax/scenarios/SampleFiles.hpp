#pragma once
// A prepared sample on disk (docs/formats.md, "Sample folder"): a folder holding
//   config.toml   the whole configuration it was made with, every key written out;
//   sample.toml   [sample] what the grains file does not say (platen planes), [report] figures;
//   grains.csv    the grains (particle CSV with a density column, 17 significant digits);
//   report.txt    the report for a reader.
// The membrane is not stored: withMembrane() builds it from config.toml and the platens, the
// same every time. The folder is written under a temporary name and renamed into place.
#include <string>

#include "triax/scenarios/Preparation.hpp"

namespace triax {

std::string formatReport(const PreparedSample& sample, const PreparationReport& report);

// Throws InputError if dir exists and overwrite is false.
void writeSampleFolder(const std::string& dir, const PreparedSample& sample, const PreparationReport& report,
                       bool overwrite);

struct SampleFolder {
  PreparedSample sample;
  PreparationReport report;
};
// Throws InputError naming the file and the problem (missing file, wrong format, grains that
// do not match the config).
SampleFolder readSampleFolder(const std::string& dir);

}  // namespace triax
