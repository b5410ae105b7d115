#include "triax/formats/Config.hpp"

#include "triax/formats/ConfigTable.hpp"

namespace triax {
namespace {

Vec3 unitOrFail(const Vec3& v, TableReader& r, const char* key) {
  const double len = norm(v);
  if (!(len > 0.0)) throw r.fail(key, "must be a non-zero vector");
  return (1.0 / len) * v;
}

RunConfig parse(const toml::table& root, const std::string& source) {
  RunConfig c;
  Model& m = c.model;
  rejectUnknownKeys(root, {"contact", "particles", "time", "gravity", "neighbor", "plane", "cylinder"}, source);
  readContactTable(root, source, m);

  TableReader particles(subTable(root, "particles", source), "particles", source);
  c.density = particles.number("density", c.density);
  particles.finish();
  if (!(c.density > 0.0)) throw particles.fail("density", "must be positive");

  TableReader time(subTable(root, "time", source), "time", source);
  m.dt = time.number("dt", m.dt);
  c.steps = time.integer("steps", c.steps);
  time.finish();
  if (c.steps < 0) throw time.fail("steps", "must be zero or positive");

  TableReader gravity(subTable(root, "gravity", source), "gravity", source);
  m.gravity = gravity.vector("g", m.gravity);
  gravity.finish();

  readNeighborTable(root, source, m);

  if (const toml::node* planes = root.get("plane")) {
    const toml::array* list = planes->as_array();
    if (!list || !list->is_array_of_tables()) throw InputError(source + ": 'plane' must be an array of tables ([[plane]])");
    for (std::size_t k = 0; k < list->size(); ++k) {
      TableReader p(list->get(k)->as_table(), "plane[" + std::to_string(k) + "]", source);
      PlaneWall w;
      w.name = p.text("name", "plane" + std::to_string(k));
      if (!p.has("point") || !p.has("normal")) throw p.fail("point", "a plane needs 'point' and 'normal'");
      w.point = p.vector("point", {});
      w.normal = unitOrFail(p.vector("normal", {}), p, "normal");
      w.velocity = p.vector("velocity", {});
      p.finish();
      m.planes.push_back(w);
    }
  }

  if (const toml::table* cyl = subTable(root, "cylinder", source)) {
    TableReader r(cyl, "cylinder", source);
    CylinderWall w;
    if (!r.has("radius")) throw r.fail("radius", "a cylinder needs a radius");
    w.radius = r.number("radius", 0.0);
    w.center = r.vector("center", {});
    w.axis = unitOrFail(r.vector("axis", {0, 0, 1}), r, "axis");
    r.finish();
    m.cylinder = w;
  }

  try {
    m.validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return c;
}

}  // namespace

RunConfig readConfigText(const std::string& text, const std::string& source_name) {
  return parse(parseTomlText(text, source_name), source_name);
}

RunConfig readConfigFile(const std::string& path) { return parse(parseTomlFile(path), path); }

}  // namespace triax
