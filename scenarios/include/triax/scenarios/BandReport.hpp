#pragma once
// The band geometry of an analysis in its files (docs/formats.md, "Band geometry"): a JSON
// object (the classified band's figures at the top level, both fits in full below) and one line
// of text for a reader.
#include <string>

#include "triax/analysis/BandGeometry.hpp"
#include "triax/scenarios/GrainAnalysis.hpp"

namespace triax {

// The band geometry of an analysis: the reference state's positions, S where it is defined.
analysis::BandGeometry fitBands(const GrainAnalysis& a, const analysis::BandOptions& options = {});

std::string formatBandJson(const analysis::BandGeometry& g, const GrainAnalysis& a);
std::string formatBandLine(const analysis::BandGeometry& g);
// Throws InputError naming the file if it is not a band file of triax.
analysis::BandGeometry readBandJson(const std::string& path);

}  // namespace triax
