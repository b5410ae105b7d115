#include "triax/formats/ConfigTable.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace triax {

toml::table parseTomlText(const std::string& text, const std::string& source_name) {
  try {
    return toml::parse(text, source_name);
  } catch (const toml::parse_error& e) {
    std::ostringstream msg;
    msg << source_name << ":" << e.source().begin.line << ": " << e.description();
    throw InputError(msg.str());
  }
}

toml::table parseTomlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("cannot read config file '" + path + "'");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseTomlText(buffer.str(), path);
}

void rejectUnknownKeys(const toml::table& root, const std::set<std::string>& known, const std::string& source) {
  for (const auto& [key, node] : root)
    if (!known.count(std::string(key.str())))
      throw InputError(source + ": unknown key '" + std::string(key.str()) + "'");
}

const toml::table* subTable(const toml::table& root, const char* key, const std::string& source) {
  const toml::node* n = root.get(key);
  if (!n) return nullptr;
  if (!n->is_table()) throw InputError(source + ": '" + key + "' must be a table");
  return n->as_table();
}

TableReader::TableReader(const toml::table* table, std::string where, std::string source)
    : table_(table), where_(std::move(where)), source_(std::move(source)) {}

TableReader::TableReader(const toml::table& root, const char* key, const std::string& source)
    : TableReader(subTable(root, key, source), key, source) {}

double TableReader::number(const char* key, double fallback) {
  const toml::node* n = find(key);
  if (!n) return fallback;
  if (auto v = n->value_exact<double>()) return check(*v, key);
  if (auto v = n->value_exact<std::int64_t>()) return check(static_cast<double>(*v), key);
  throw fail(key, "expected a number");
}

double TableReader::positive(const char* key, double fallback) {
  const double v = number(key, fallback);
  if (!(v > 0.0)) throw fail(key, "must be positive, got " + std::to_string(v));
  return v;
}

std::int64_t TableReader::integer(const char* key, std::int64_t fallback) {
  const toml::node* n = find(key);
  if (!n) return fallback;
  if (auto v = n->value_exact<std::int64_t>()) return *v;
  throw fail(key, "expected an integer");
}

bool TableReader::boolean(const char* key, bool fallback) {
  const toml::node* n = find(key);
  if (!n) return fallback;
  if (auto v = n->value_exact<bool>()) return *v;
  throw fail(key, "expected true or false");
}

std::string TableReader::text(const char* key, std::string fallback) {
  const toml::node* n = find(key);
  if (!n) return fallback;
  if (auto v = n->value_exact<std::string>()) return *v;
  throw fail(key, "expected a string");
}

Vec3 TableReader::vector(const char* key, Vec3 fallback) {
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

bool TableReader::has(const char* key) const { return table_ && table_->contains(key); }

void TableReader::finish() const {
  if (!table_) return;
  for (const auto& [key, node] : *table_)
    if (!used_.count(std::string(key.str())))
      throw InputError(source_ + ": unknown key '" + name(std::string(key.str())) + "'");
}

InputError TableReader::fail(const std::string& key, const std::string& what) const {
  return InputError(source_ + ": key '" + name(key) + "': " + what);
}

const toml::node* TableReader::find(const char* key) {
  used_.insert(key);
  return table_ ? table_->get(key) : nullptr;
}

double TableReader::check(double v, const char* key) const {
  if (!std::isfinite(v)) throw fail(key, "must be finite");
  return v;
}

std::string TableReader::name(const std::string& key) const { return where_.empty() ? key : where_ + "." + key; }

namespace {

TangentialDamping parseDamping(const std::string& s, const TableReader& r) {
  if (s == "implicit-network") return TangentialDamping::ImplicitNetwork;
  if (s == "implicit-pair") return TangentialDamping::ImplicitPair;
  if (s == "explicit") return TangentialDamping::Explicit;
  throw r.fail("tangential_damping", "must be \"implicit-network\", \"implicit-pair\" or \"explicit\", got \"" + s + "\"");
}

}  // namespace

void readContactTable(const toml::table& root, const std::string& source, Model& m) {
  TableReader contact(root, "contact", source);
  m.contact.kn = contact.number("kn", m.contact.kn);
  m.contact.gamma_n = contact.number("gamma_n", m.contact.gamma_n);
  m.contact.kt = contact.number("kt", m.contact.kt);
  m.contact.gamma_t = contact.number("gamma_t", m.contact.gamma_t);
  m.contact.mu = contact.number("mu", m.contact.mu);
  m.contact.rolling_friction = contact.number("rolling_friction", m.contact.rolling_friction);
  m.contact.rolling_stiffness = contact.number("rolling_stiffness", m.contact.rolling_stiffness);
  m.contact.rolling_damping = contact.number("rolling_damping", m.contact.rolling_damping);
  m.tangential_damping = parseDamping(contact.text("tangential_damping", "implicit-network"), contact);
  contact.finish();
}

void readNeighborTable(const toml::table& root, const std::string& source, Model& m) {
  TableReader neighbor(root, "neighbor", source);
  m.skin = neighbor.number("skin", m.skin);
  m.contact_skin = neighbor.number("contact_skin", m.contact_skin);
  neighbor.finish();
}

}  // namespace triax
