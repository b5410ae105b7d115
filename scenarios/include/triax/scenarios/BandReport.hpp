#pragma once
// The band geometry of an analysis in its files (docs/formats.md, "Band geometry"): a JSON
// object (the classified band's figures at the top level, both fits in full below) and one line
// of text for a reader.
#include <string>

#include "triax/analysis/BandGeometry.hpp"
#include "triax/scenarios/GrainAnalysis.hpp"

namespace triax {

// The per-grain field a band is fitted to: the paper's shear intensity S, or the maximum shear
// (eps1 - eps3) / 2 of the same local strain (docs/model.md, "The analysis").
enum class ShearMeasure { Intensity, MaximumShear };
inline constexpr const char* kShearMeasureName[2] = {"S", "max_shear"};

// The band geometry of an analysis: the reference state's positions, the measure where S is
// defined.
analysis::BandGeometry fitBands(const GrainAnalysis& a, ShearMeasure measure = ShearMeasure::Intensity,
                                const analysis::BandOptions& options = {});

std::string formatBandJson(const analysis::BandGeometry& g, const GrainAnalysis& a,
                           ShearMeasure measure = ShearMeasure::Intensity);
std::string formatBandLine(const analysis::BandGeometry& g);
// A study analysis's band file, after its path stem: ".bands.json" for S, ".max_shear.bands.json".
inline std::string bandSuffix(ShearMeasure measure) {
  return measure == ShearMeasure::Intensity ? ".bands.json" : ".max_shear.bands.json";
}
// Throws InputError naming the file if it is not a band file of triax.
analysis::BandGeometry readBandJson(const std::string& path);

}  // namespace triax
