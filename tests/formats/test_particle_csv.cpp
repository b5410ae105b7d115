// Particle state files (CSV): the writer and reader agree to the last bit, and every problem
// in an input file is an InputError naming the file and the line.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "../support/TempDir.hpp"
#include "triax/granular/BodyStore.hpp"
#include "triax/granular/Error.hpp"
#include "triax/formats/ParticleCsv.hpp"

using namespace triax;
using triax::test::TempDir;
using Catch::Contains;

namespace {


std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

// The rows of a CSV file as maps from column name to field text.
std::vector<std::map<std::string, std::string>> parseCsv(const std::string& text, std::vector<std::string>& header) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  header = split(line, ',');
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    const auto fields = split(line, ',');
    REQUIRE(fields.size() == header.size());
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size(); ++k) row[header[k]] = fields[k];
    rows.push_back(row);
  }
  return rows;
}

// Keeps only the named columns of a CSV text, in that order.
std::string selectColumns(const std::string& text, const std::vector<std::string>& keep) {
  std::vector<std::string> header;
  const auto rows = parseCsv(text, header);
  std::string out;
  for (std::size_t k = 0; k < keep.size(); ++k) out += (k ? "," : "") + keep[k];
  out += "\n";
  for (const auto& row : rows) {
    for (std::size_t k = 0; k < keep.size(); ++k) out += (k ? "," : "") + row.at(keep[k]);
    out += "\n";
  }
  return out;
}

bool sameBits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool sameBits(const Vec3& a, const Vec3& b) { return sameBits(a.x, b.x) && sameBits(a.y, b.y) && sameBits(a.z, b.z); }

// Values that need all 17 significant digits, of both signs and many magnitudes.
BodyStore awkwardBodies() {
  BodyStore b;
  const std::vector<std::int64_t> ids{42, -7, 3, 1000000007, 0};
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const double u = static_cast<double>(k) + 1.0;
    SphereSpec s;
    s.id = ids[k];
    s.position = {0.1 * u, -1.0 / 3.0 * u, std::nextafter(1e-3 * u, 1.0)};
    s.radius = 0.45e-3 * (1.0 + 1.0 / (7.0 * u));
    s.density = 7500.0 + std::numbers::pi * u;
    s.velocity = {-0.0, 1e-300 * u, -std::numbers::e * 1e5 * u};
    s.angular_velocity = {1.0 / u, -0.0, std::sqrt(2.0) * 1e-17};
    s.fixed = k % 2 == 1;
    b.add(s);
  }
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double u = static_cast<double>(i) + 1.0;
    b.wrench[i].force = {1.0 / (3.0 * u), -2.0e-9 / u, 0.7};
    b.wrench[i].torque = {std::numbers::ln2 * 1e-12, 0.0, -1.0 / u};
    b.wrench[i].contacts = static_cast<std::int32_t>(i * 3);
  }
  return b;
}

std::size_t indexOfId(const BodyStore& b, std::int64_t id) {
  for (std::size_t i = 0; i < b.size(); ++i)
    if (b.id[i] == id) return i;
  FAIL("id " << id << " not found");
  return 0;
}

const std::string kHeader = "id,x,y,z,r,vx,vy,vz,wx,wy,wz";
const std::string kRow = "0,0,0,0,0.00045,0,0,0,0,0,0";  // one valid row for kHeader

}  // namespace

TEST_CASE("writeParticleCsv writes sorted rows with every digit", "[csv]") {
  TempDir dir;
  const BodyStore b = awkwardBodies();
  const std::string path = dir.file("out.csv");
  writeParticleCsv(path, b, true, true, false);
  CHECK(dir.temporaries().empty());

  std::vector<std::string> header;
  const auto rows = parseCsv(slurp(path), header);
  CHECK(header == split(kHeader + ",density,fixed,fx,fy,fz,tx,ty,tz,contacts", ','));
  REQUIRE(rows.size() == b.size());
  std::int64_t previous = std::numeric_limits<std::int64_t>::min();
  for (const auto& row : rows) {
    const std::int64_t id = std::stoll(row.at("id"));
    CHECK(id > previous);  // sorted by id
    previous = id;
    const std::size_t i = indexOfId(b, id);
    auto value = [&](const char* column) { return std::strtod(row.at(column).c_str(), nullptr); };
    CHECK(sameBits(value("x"), b.position[i].x));
    CHECK(sameBits(value("vz"), b.velocity[i].z));
    CHECK(sameBits(value("density"), b.density[i]));
    CHECK(row.at("fixed") == (b.fixed[i] ? "1" : "0"));
    CHECK(sameBits(value("fx"), b.wrench[i].force.x));
    CHECK(sameBits(value("fy"), b.wrench[i].force.y));
    CHECK(sameBits(value("fz"), b.wrench[i].force.z));
    CHECK(sameBits(value("tx"), b.wrench[i].torque.x));
    CHECK(sameBits(value("ty"), b.wrench[i].torque.y));
    CHECK(sameBits(value("tz"), b.wrench[i].torque.z));
    CHECK(row.at("contacts") == std::to_string(b.contactCount(i)));
  }
}

TEST_CASE("Particle CSV round trip is bit-identical", "[csv]") {
  TempDir dir;
  const BodyStore b = awkwardBodies();
  const std::string written = dir.file("out.csv");
  writeParticleCsv(written, b, true, true, false);

  // The reader takes the input columns; the writer adds the forces. Read the state back.
  const std::string state = dir.write(
      "state.csv", selectColumns(slurp(written), split(kHeader + ",density,fixed", ',')));
  const ParticleFile f = readParticleCsv(state, 1.0);
  CHECK(f.has_density);
  CHECK(f.has_fixed);
  REQUIRE(f.bodies.size() == b.size());
  for (std::size_t k = 0; k < f.bodies.size(); ++k) {
    if (k > 0) CHECK(f.bodies.id[k - 1] < f.bodies.id[k]);  // in the file's (sorted) order
    const std::size_t i = indexOfId(b, f.bodies.id[k]);
    CHECK(sameBits(f.bodies.position[k], b.position[i]));
    CHECK(sameBits(f.bodies.radius[k], b.radius[i]));
    CHECK(sameBits(f.bodies.velocity[k], b.velocity[i]));
    CHECK(sameBits(f.bodies.angular_velocity[k], b.angular_velocity[i]));
    CHECK(sameBits(f.bodies.density[k], b.density[i]));
    CHECK(sameBits(f.bodies.mass[k], b.mass[i]));
    CHECK(f.bodies.fixed[k] == b.fixed[i]);
    CHECK(sameBits(f.bodies.inv_mass[k], b.inv_mass[i]));
  }

  // An output file is also a valid input: the derived columns are ignored.
  const ParticleFile direct = readParticleCsv(written, 1.0);
  REQUIRE(direct.bodies.size() == b.size());
  for (std::size_t k = 0; k < f.bodies.size(); ++k) {
    CHECK(sameBits(direct.bodies.position[k], f.bodies.position[k]));
    CHECK(sameBits(direct.bodies.velocity[k], f.bodies.velocity[k]));
  }

  // Written again, the state is the same text.
  const ParticleFile again = readParticleCsv(state, 1.0);
  const std::string rewritten = dir.file("rewritten.csv");
  writeParticleCsv(rewritten, again.bodies, true, true, false);
  CHECK(selectColumns(slurp(rewritten), split(kHeader + ",density,fixed", ',')) == slurp(state));
}

TEST_CASE("Optional columns are written only when asked", "[csv]") {
  TempDir dir;
  const BodyStore b = awkwardBodies();
  const std::string tail = ",fx,fy,fz,tx,ty,tz,contacts\n";
  auto headerOf = [&](bool density, bool fixed) {
    const std::string path = dir.file(density ? (fixed ? "h11.csv" : "h10.csv") : (fixed ? "h01.csv" : "h00.csv"));
    writeParticleCsv(path, b, density, fixed, false);
    const std::string text = slurp(path);
    return text.substr(0, text.find('\n') + 1);
  };
  CHECK(headerOf(false, false) == kHeader + tail);
  CHECK(headerOf(true, false) == kHeader + ",density" + tail);
  CHECK(headerOf(false, true) == kHeader + ",fixed" + tail);
  CHECK(headerOf(true, true) == kHeader + ",density,fixed" + tail);

  // Without the optional columns, the state reads back with the default density.
  const std::string plain = dir.file("plain.csv");
  writeParticleCsv(plain, b, false, false, false);
  const ParticleFile f = readParticleCsv(dir.write("plain-state.csv", selectColumns(slurp(plain), split(kHeader, ','))), 2000.0);
  CHECK_FALSE(f.has_density);
  CHECK_FALSE(f.has_fixed);
  REQUIRE(f.bodies.size() == b.size());
  for (std::size_t k = 0; k < f.bodies.size(); ++k) {
    const std::size_t i = indexOfId(b, f.bodies.id[k]);
    CHECK(sameBits(f.bodies.position[k], b.position[i]));
    CHECK(f.bodies.density[k] == 2000.0);
    CHECK(f.bodies.fixed[k] == 0);
  }
}

TEST_CASE("Input columns can come in any order", "[csv]") {
  TempDir dir;
  const std::string path = dir.write("shuffled.csv",
                                     "fixed,wz,r,id,vy,density,x,wy,z,vx,y,wx,vz\n"
                                     "1,0.6,0.0005,9,0.2,8000,1.5,0.5,3.5,0.1,2.5,0.4,0.3\n"
                                     "0,-0.6,0.0004,4,-0.2,2500,-1.5,-0.5,-3.5,-0.1,-2.5,-0.4,-0.3\n");
  const ParticleFile f = readParticleCsv(path, 7500.0);
  CHECK(f.has_density);
  CHECK(f.has_fixed);
  REQUIRE(f.bodies.size() == 2);
  const std::size_t a = indexOfId(f.bodies, 9), c = indexOfId(f.bodies, 4);
  CHECK(f.bodies.position[a] == Vec3{1.5, 2.5, 3.5});
  CHECK(f.bodies.velocity[a] == Vec3{0.1, 0.2, 0.3});
  CHECK(f.bodies.angular_velocity[a] == Vec3{0.4, 0.5, 0.6});
  CHECK(f.bodies.radius[a] == 0.0005);
  CHECK(f.bodies.density[a] == 8000.0);
  CHECK(f.bodies.fixed[a] == 1);
  CHECK(f.bodies.inv_mass[a] == 0.0);
  CHECK(f.bodies.inv_inertia[a] == 0.0);
  CHECK(f.bodies.position[c] == Vec3{-1.5, -2.5, -3.5});
  CHECK(f.bodies.velocity[c] == Vec3{-0.1, -0.2, -0.3});
  CHECK(f.bodies.angular_velocity[c] == Vec3{-0.4, -0.5, -0.6});
  CHECK(f.bodies.radius[c] == 0.0004);
  CHECK(f.bodies.density[c] == 2500.0);
  CHECK(f.bodies.fixed[c] == 0);
  CHECK(f.bodies.inv_mass[c] > 0.0);
}

TEST_CASE("Without a density column the default density applies", "[csv]") {
  TempDir dir;
  const std::string path = dir.write("plain.csv", kHeader + "\n"
                                                            "1,0,0,0,0.00045,0,0,0,0,0,0\n"
                                                            "\n"  // blank lines are skipped
                                                            "2,0.001,0,0,0.0006,0,0,0,0,0,0\r\n");
  const ParticleFile f = readParticleCsv(path, 7500.0);
  CHECK_FALSE(f.has_density);
  CHECK_FALSE(f.has_fixed);
  REQUIRE(f.bodies.size() == 2);
  for (std::size_t i = 0; i < 2; ++i) {
    const double r = f.bodies.radius[i];
    CHECK(f.bodies.density[i] == 7500.0);
    CHECK(f.bodies.mass[i] == Approx(7500.0 * 4.0 / 3.0 * std::numbers::pi * r * r * r).epsilon(1e-14));
    CHECK(f.bodies.inv_mass[i] == Approx(1.0 / f.bodies.mass[i]).epsilon(1e-14));
    CHECK(f.bodies.fixed[i] == 0);
  }
  CHECK(f.bodies.mass[indexOfId(f.bodies, 1)] == Approx(2.8628e-6).epsilon(1e-4));  // 7500 kg/m^3, r = 0.45 mm

  const ParticleFile light = readParticleCsv(path, 2500.0);
  CHECK(light.bodies.density[0] == 2500.0);
  CHECK(light.bodies.mass[0] == Approx(f.bodies.mass[0] / 3.0).epsilon(1e-14));
}

TEST_CASE("Problems in a particle file name the file and the line", "[csv][errors]") {
  TempDir dir;
  int serial = 0;
  // Writes `text` to a new file; its path goes to `path`.
  auto file = [&](const std::string& text, std::string& path) {
    path = dir.write("bad" + std::to_string(serial++) + ".csv", text);
    return path;
  };
  std::string p;

  SECTION("wrong field count") {
    file(kHeader + "\n" + kRow + "\n1,0,0,0,0.00045,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("fields"));
    file(kHeader + "\n" + kRow + ",7\n", p);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:"));
  }
  SECTION("non-numeric field") {
    file(kHeader + "\n" + kRow + "\n1,0,abc,0,0.00045,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("'y'") && Contains("abc"));
    file(kHeader + "\n1,0,0,0,0.00045,0,,0,0,0,0\n", p);  // empty field
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("'vy'"));
    file(kHeader + "\n1,0,0,0,0.00045x,0,0,0,0,0,0\n", p);  // trailing garbage
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("'r'"));
  }
  SECTION("NaN or infinite field") {
    file(kHeader + "\n" + kRow + "\n\n1,0,0,0,0.00045,0,0,nan,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":4:") && Contains("'vz'"));
    file(kHeader + "\n1,inf,0,0,0.00045,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("'x'"));
  }
  SECTION("non-positive radius") {
    file(kHeader + "\n" + kRow + "\n1,0,0,0,-0.00045,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("radius"));
    file(kHeader + "\n1,0,0,0,0,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("radius"));
  }
  SECTION("non-positive density") {
    file(kHeader + ",density\n" + kRow + ",7500\n1,0,0,0,0.00045,0,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("density"));
  }
  SECTION("duplicate id") {
    file(kHeader + "\n" + kRow + "\n1,0.001,0,0,0.00045,0,0,0,0,0,0\n0,0.002,0,0,0.00045,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":4:") && Contains("duplicate id 0"));
  }
  SECTION("non-integer id") {
    file(kHeader + "\n" + kRow + "\n1.5,0,0,0,0.00045,0,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("id"));
    file(kHeader + "\n1e300,0,0,0,0.00045,0,0,0,0,0,0\n", p);  // not representable
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("id"));
  }
  SECTION("fixed not 0 or 1") {
    file(kHeader + ",fixed\n" + kRow + ",1\n1,0,0,0,0.00045,0,0,0,0,0,0,2\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":3:") && Contains("fixed"));
    file(kHeader + ",fixed\n" + kRow + ",0.5\n", p);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":2:") && Contains("fixed"));
  }
  SECTION("unknown column") {
    file(kHeader + ",colour\n" + kRow + ",1\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":1:") && Contains("colour"));
  }
  SECTION("column twice") {
    file(kHeader + ",x\n" + kRow + ",0\n", p);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":1:") && Contains("'x'"));
  }
  SECTION("missing column") {
    file("id,x,y,z,r,vx,vy,vz,wx,wy\n0,0,0,0,0.00045,0,0,0,0,0\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p + ":1:") && Contains("'wz'"));
  }
  SECTION("empty file") {
    file("", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p) && Contains("empty"));
  }
  SECTION("header but no particles") {
    file(kHeader + "\n\n", p);
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p) && Contains("no particles"));
  }
  SECTION("missing file") {
    p = dir.file("does-not-exist.csv");
    REQUIRE_THROWS_AS(readParticleCsv(p, 7500.0), InputError);
    REQUIRE_THROWS_WITH(readParticleCsv(p, 7500.0), Contains(p));
  }
}

TEST_CASE("writeParticleCsv overwrites only when asked", "[csv]") {
  TempDir dir;
  const BodyStore b = awkwardBodies();
  const std::string path = dir.write("existing.csv", "old contents\n");

  REQUIRE_THROWS_AS(writeParticleCsv(path, b, false, false, false), InputError);
  REQUIRE_THROWS_WITH(writeParticleCsv(path, b, false, false, false), Contains(path) && Contains("--force"));
  CHECK(slurp(path) == "old contents\n");
  CHECK(dir.temporaries().empty());

  writeParticleCsv(path, b, false, false, true);
  const std::string text = slurp(path);
  CHECK(text.rfind(kHeader + ",fx,", 0) == 0);
  CHECK(std::count(text.begin(), text.end(), '\n') == static_cast<std::ptrdiff_t>(b.size() + 1));
  CHECK(dir.temporaries().empty());

  // A fresh file with overwrite = true is fine too.
  writeParticleCsv(dir.file("fresh.csv"), b, false, false, true);
  CHECK(std::filesystem::exists(dir.file("fresh.csv")));
  CHECK(dir.temporaries().empty());

  // A directory that does not exist: an error, and nothing left behind.
  REQUIRE_THROWS_AS(writeParticleCsv(dir.file("no-such-dir/out.csv"), b, false, false, false), InputError);
  CHECK(dir.temporaries().empty());
}
