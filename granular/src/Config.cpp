#include "triax/granular/Config.hpp"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "triax/granular/Error.hpp"

namespace triax {
namespace {

// Reads the keys of one table, remembering which were read, so the rest can be rejected.
class TableReader {
 public:
  TableReader(const toml::table* table, std::string where, std::string source)
      : table_(table), where_(std::move(where)), source_(std::move(source)) {}

  double number(const char* key, double fallback) {
    const toml::node* n = find(key);
    if (!n) return fallback;
    if (auto v = n->value_exact<double>()) return check(*v, key);
    if (auto v = n->value_exact<std::int64_t>()) return check(static_cast<double>(*v), key);
    throw fail(key, "expected a number");
  }
  std::int64_t integer(const char* key, std::int64_t fallback) {
    const toml::node* n = find(key);
    if (!n) return fallback;
    if (auto v = n->value_exact<std::int64_t>()) return *v;
    throw fail(key, "expected an integer");
  }
  std::string text(const char* key, std::string fallback) {
    const toml::node* n = find(key);
    if (!n) return fallback;
    if (auto v = n->value_exact<std::string>()) return *v;
    throw fail(key, "expected a string");
  }
  Vec3 vector(const char* key, Vec3 fallback) {
    const toml::node* n = find(key);
    if (!n) return fallback;
    const toml::array* a = n->as_array();
    if (!a || a->size() != 3) throw fail(key, "expected an array of three numbers");
    double c[3];
    for (std::size_t k = 0; k < 3; ++k) {
      const toml::node& e = *a->get(k);
      if (auto v = e.value_exact<double>()) c[k] = check(*v, key);
      else if (auto w = e.value_exact<std::int64_t>()) c[k] = static_cast<double>(*w);
      else throw fail(key, "expected an array of three numbers");
    }
    return {c[0], c[1], c[2]};
  }
  bool has(const char* key) const { return table_ && table_->contains(key); }

  // Rejects every key that was not read.
  void finish() const {
    if (!table_) return;
    for (const auto& [key, node] : *table_)
      if (!used_.count(std::string(key.str())))
        throw InputError(source_ + ": unknown key '" + name(std::string(key.str())) + "'");
  }

  InputError fail(const std::string& key, const std::string& what) const {
    return InputError(source_ + ": key '" + name(key) + "': " + what);
  }

 private:
  const toml::node* find(const char* key) {
    used_.insert(key);
    return table_ ? table_->get(key) : nullptr;
  }
  double check(double v, const char* key) const {
    if (!std::isfinite(v)) throw fail(key, "must be finite");
    return v;
  }
  std::string name(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

  const toml::table* table_;
  std::string where_, source_;
  std::set<std::string> used_;
};

TangentialDamping parseDamping(const std::string& s, const TableReader& r) {
  if (s == "implicit-network") return TangentialDamping::ImplicitNetwork;
  if (s == "implicit-pair") return TangentialDamping::ImplicitPair;
  if (s == "explicit") return TangentialDamping::Explicit;
  throw r.fail("tangential_damping", "must be \"implicit-network\", \"implicit-pair\" or \"explicit\", got \"" + s + "\"");
}

const toml::table* subTable(const toml::table& root, const char* key, const std::string& source) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw InputError(source + ": '" + key + "' must be a table");
  return n->as_table();
}

Vec3 unitOrFail(const Vec3& v, TableReader& r, const char* key) {
  const double len = norm(v);
  if (!(len > 0.0)) throw r.fail(key, "must be a non-zero vector");
  return (1.0 / len) * v;
}

RunConfig parse(const toml::table& root, const std::string& source) {
  RunConfig c;
  Model& m = c.model;
  static const std::set<std::string> known{"contact", "particles", "time", "gravity", "neighbor", "plane", "cylinder"};
  for (const auto& [key, node] : root)
    if (!known.count(std::string(key.str())))
      throw InputError(source + ": unknown key '" + std::string(key.str()) + "'");

  TableReader contact(subTable(root, "contact", source), "contact", source);
  m.contact.kn = contact.number("kn", m.contact.kn);
  m.contact.gamma_n = contact.number("gamma_n", m.contact.gamma_n);
  m.contact.kt = contact.number("kt", m.contact.kt);
  m.contact.gamma_t = contact.number("gamma_t", m.contact.gamma_t);
  m.contact.mu = contact.number("mu", m.contact.mu);
  m.tangential_damping = parseDamping(contact.text("tangential_damping", "implicit-network"), contact);
  contact.finish();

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

  TableReader neighbor(subTable(root, "neighbor", source), "neighbor", source);
  m.skin = neighbor.number("skin", m.skin);
  neighbor.finish();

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
  try {
    return parse(toml::parse(text, source_name), source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source_name << ":" << e.source().begin.line << ": " << e.description();
    throw InputError(msg.str());
  }
}

RunConfig readConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read config file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return readConfigText(buffer.str(), path);
}

}  // namespace triax
