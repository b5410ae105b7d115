#pragma once
// Reading TOML configs strictly: every key read is remembered, and finish() rejects the rest,
// so a misspelt key is an error naming it, never a silent default. Shared by every config
// (triax sim's, the preparation's, the tests').
#include <cstdint>
#include <set>
#include <string>
#include <toml++/toml.h>

#include "triax/granular/Error.hpp"
#include "triax/granular/Model.hpp"
#include "triax/granular/Vec3.hpp"

namespace triax {

// Parses TOML; a syntax error is an InputError naming the source and the line.
toml::table parseTomlText(const std::string& text, const std::string& source_name);
toml::table parseTomlFile(const std::string& path);

// Throws InputError for a top-level key of root not in `known`.
void rejectUnknownKeys(const toml::table& root, const std::set<std::string>& known, const std::string& source);
// root[key] as a table, nullptr if absent; InputError if it is not a table.
const toml::table* subTable(const toml::table& root, const char* key, const std::string& source);

// The keys of one table (which may be absent: every read then gives its fallback).
class TableReader {
 public:
  TableReader(const toml::table* table, std::string where, std::string source);
  TableReader(const toml::table& root, const char* key, const std::string& source);

  double number(const char* key, double fallback);
  double positive(const char* key, double fallback);  // > 0, finite
  std::int64_t integer(const char* key, std::int64_t fallback);
  bool boolean(const char* key, bool fallback);
  std::string text(const char* key, std::string fallback);
  Vec3 vector(const char* key, Vec3 fallback);
  bool has(const char* key) const;

  // Rejects every key that was not read.
  void finish() const;
  InputError fail(const std::string& key, const std::string& what) const;

 private:
  const toml::node* find(const char* key);
  double check(double v, const char* key) const;
  std::string name(const std::string& key) const;

  const toml::table* table_;
  std::string where_, source_;
  std::set<std::string> used_;
};

// The tables every granular config shares: [contact] into model.contact and
// model.tangential_damping, [neighbor] skin and contact_skin into model.skin and model.contact_skin.
void readContactTable(const toml::table& root, const std::string& source, Model& model);
void readNeighborTable(const toml::table& root, const std::string& source, Model& model);

}  // namespace triax
