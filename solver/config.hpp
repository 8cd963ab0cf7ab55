// Case-file access: TOML (toml++) with command-line overrides, typed getters,
// and strict validation. Every error names the file, the key and the reason.
//
// Contract
//  - Keys are dotted paths, e.g. "discretisation.nx" or "correction.type".
//  - Overrides are "dotted.key=value"; value is parsed as a TOML value
//    (50, 0.2, true, [1, 2], "text") and, if that fails, taken as a bare string
//    (so --set correction.type=none works). An override may create a key that
//    the file does not have.
//  - Every getter marks its key as used. check_all_used() throws for the first
//    key in the file or the overrides that no getter asked for ("unknown key").
//  - Integers are accepted where a double is asked for; a double is never
//    accepted where an integer is asked for; any other type mismatch throws.
//  - resolved_text() is the TOML text after overrides (stored in outputs).
//  - defaults() records the default of every getter that found its key absent.
//  - same_values(): the two documents set the same keys to the same values, whatever the
//    formatting, key order or comments; 50 and 50.0 are the same value.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "solver/config_error.hpp"

namespace fvpm {

class Config {
 public:
  // Throws ConfigError (key "") for a missing/unreadable file or a TOML syntax error,
  // and ConfigError naming the override for a malformed override.
  static Config from_file(const std::string& path, const std::vector<std::string>& overrides = {});
  static Config from_string(std::string_view text, std::string source_name,
                            const std::vector<std::string>& overrides = {});

  Config(Config&&) noexcept;
  Config& operator=(Config&&) noexcept;
  ~Config();

  bool has(const std::string& key) const;

  // Typed getters. Without a default a missing key throws ("missing required key"). The number
  // getters refuse nan and +-inf (TOML allows both; no parameter means anything at either).
  double get_double(const std::string& key, std::optional<double> def = std::nullopt) const;
  long get_int(const std::string& key, std::optional<long> def = std::nullopt) const;
  bool get_bool(const std::string& key, std::optional<bool> def = std::nullopt) const;
  std::string get_string(const std::string& key, std::optional<std::string> def = std::nullopt) const;
  std::vector<double> get_double_array(const std::string& key,
                                       std::optional<std::vector<double>> def = std::nullopt) const;
  // Array of arrays of numbers, e.g. polyline vertices [[0,0],[1,0]].
  std::vector<std::vector<double>> get_double_matrix(
      const std::string& key, std::optional<std::vector<std::vector<double>>> def = std::nullopt) const;
  // Number of entries of an array of tables ([[walls]]); 0 if absent. Entry k is addressed
  // as "walls.k.key" by the getters above.
  std::size_t table_array_size(const std::string& key) const;

  // Range checks that throw ConfigError with a readable reason.
  double get_double_in(const std::string& key, double lo, double hi, std::optional<double> def = std::nullopt,
                       bool lo_open = false, bool hi_open = false) const;
  long get_int_in(const std::string& key, long lo, long hi, std::optional<long> def = std::nullopt) const;
  std::string get_choice(const std::string& key, const std::vector<std::string>& choices,
                         std::optional<std::string> def = std::nullopt) const;
  // A choice mapped to an enumeration: `values` lists the names (in the order of the error message)
  // and their values; `def` is the value used when the key is absent (the caller's member).
  template <class E>
  E get_enum(const std::string& key, const std::vector<std::pair<std::string, E>>& values, E def) const {
    std::vector<std::string> names;
    std::string def_name;
    for (const auto& [n, v] : values) {
      names.push_back(n);
      if (v == def) def_name = n;
    }
    const std::string chosen = get_choice(key, names, def_name);
    for (const auto& [n, v] : values)
      if (n == chosen) return v;
    return def;
  }

  // Keys a getter asked for (present or not), in name order, that start with `prefix`.
  std::vector<std::string> used_keys(const std::string& prefix) const;
  bool is_used(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;
  void check_all_used() const;

  // Leaf keys of the document (after overrides) in file order with the line that defines them (0 for
  // a key from an override); entries of arrays of tables as "walls.0.type".
  struct KeyPosition {
    std::string key;
    std::size_t line;
  };
  std::vector<KeyPosition> keys() const;
  // The defaults the getters applied so far (keys that were absent), as a document of their own:
  // what a shipped case file's comments claim can be checked against it.
  Config defaults() const;
  // Both documents have `key` with the same value (50 and 50.0 are the same value).
  bool same_value(const std::string& key, const Config& other) const;

  std::string resolved_text() const;
  bool same_values(const Config& other) const;
  const std::string& source() const;

 private:
  struct Impl;
  explicit Config(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace fvpm
