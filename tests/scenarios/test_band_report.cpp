// A band file read back as written: every geometry's figures, the margin and the rival.
#include <catch2/catch.hpp>

#include "../support/TempDir.hpp"
#include "triax/scenarios/BandReport.hpp"

using namespace triax;
using analysis::BandGeometry;
using analysis::BandType;

TEST_CASE("A band file reads back as it was written", "[scenarios][bands]") {
  BandGeometry g;
  g.type = BandType::Hourglass, g.best = BandType::Hourglass, g.rival = BandType::Planar;
  g.margin = 0.123, g.generator_dip_deg = 51.5;
  g.grains = 9000, g.high_grains = 900, g.mean_diameter = 0.9e-3;
  g.plane.found = true, g.plane.thickness = 3.1e-3, g.plane.explained = 0.41, g.plane.chance = 0.2;
  g.plane.dip_deg = 47.0, g.plane.azimuth_deg = 120.0, g.plane.point = {1e-3, 2e-3, 3e-3}, g.plane.normal = {0.6, 0.0, 0.8};
  g.cone.found = true, g.cone.thickness = 2e-3, g.cone.explained = 0.5, g.cone.chance = 0.25, g.cone.half_angle_deg = 40.0;
  g.cone.axis_x = 1e-4, g.cone.axis_y = -2e-4, g.cone.apex_z = 9e-3, g.cone.nappes = analysis::ConeNappes::Upper;
  g.horizontal.found = true, g.horizontal.thickness = 4e-3, g.horizontal.explained = 0.3, g.horizontal.chance = 0.1;
  g.horizontal.z = 0.0144;
  g.hourglass.found = true, g.hourglass.thickness = 2.7e-3, g.hourglass.explained = 0.8, g.hourglass.chance = 0.3;
  g.hourglass.axis_x = 3e-5, g.hourglass.axis_y = 4e-5, g.hourglass.upper_dip_deg = 50.0, g.hourglass.lower_dip_deg = 53.0;
  g.hourglass.upper_apex_z = 0.022, g.hourglass.lower_apex_z = 0.011;
  GrainAnalysis a;
  a.reference.source = "a.h5", a.current.source = "b.h5";
  test::TempDir dir;
  const std::string path = dir.write("bands.json", formatBandJson(g, a));
  const BandGeometry r = readBandJson(path);
  CHECK(r.type == g.type);
  CHECK(r.best == g.best);
  CHECK(r.rival == g.rival);
  CHECK(r.margin == g.margin);
  CHECK(r.generator_dip_deg == g.generator_dip_deg);
  CHECK(r.horizontal.z == g.horizontal.z);
  CHECK(r.horizontal.explained == g.horizontal.explained);
  CHECK(r.horizontal.thickness == Approx(g.horizontal.thickness));
  CHECK(r.hourglass.upper_dip_deg == g.hourglass.upper_dip_deg);
  CHECK(r.hourglass.lower_dip_deg == g.hourglass.lower_dip_deg);
  CHECK(r.hourglass.upper_apex_z == g.hourglass.upper_apex_z);
  CHECK(r.hourglass.lower_apex_z == g.hourglass.lower_apex_z);
  CHECK(r.hourglass.axis_y == g.hourglass.axis_y);
  CHECK(r.hourglass.chance == g.hourglass.chance);
  CHECK(r.cone.apex_z == g.cone.apex_z);
  CHECK(r.plane.dip_deg == g.plane.dip_deg);
  CHECK(formatBandLine(r).rfind("hourglass: generators dipping 50.0 deg", 0) == 0);
}
