// Case-file access on top of toml++. See config.hpp for the contract.
#include "solver/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include "solver/toml_reader.hpp"

namespace fvpm {

namespace {

std::vector<std::string> split_dotted(const std::string& key) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = key.find('.', start);
    if (dot == std::string::npos) {
      parts.push_back(key.substr(start));
      break;
    }
    parts.push_back(key.substr(start, dot - start));
    start = dot + 1;
  }
  return parts;
}

bool is_bare_key_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// Valid override key: non-empty components of bare-key characters separated by dots.
bool is_valid_dotted_key(const std::string& key) {
  if (key.empty()) return false;
  for (const std::string& part : split_dotted(key)) {
    if (part.empty()) return false;
    if (!std::all_of(part.begin(), part.end(), is_bare_key_char)) return false;
  }
  return true;
}

// Canonical non-negative array index ("0", "12", not "01" or "-1").
std::optional<std::size_t> parse_index(const std::string& s) {
  if (s.empty() || s.size() > 18) return std::nullopt;
  if (!std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  if (s.size() > 1 && s[0] == '0') return std::nullopt;
  return static_cast<std::size_t>(std::stoull(s));
}

std::string format_g(double v) { return std::isinf(v) ? (v > 0 ? "inf" : "-inf") : fmt::format("{:g}", v); }

bool is_array_of_tables(const toml::node& node) {
  const toml::array* arr = node.as_array();
  return arr != nullptr && !arr->empty() && arr->is_array_of_tables();
}

// A leaf of the document with the position of its definition (0 if it came from an override).
struct Leaf {
  std::string key;
  std::size_t line, column;
};

void collect_leaves(const toml::table& table, const std::string& prefix, std::vector<Leaf>& out);

void collect_node(const toml::node& node, const std::string& key, std::vector<Leaf>& out) {
  if (const toml::table* sub = node.as_table()) {
    collect_leaves(*sub, key, out);
  } else if (is_array_of_tables(node)) {
    const toml::array& arr = *node.as_array();
    for (std::size_t i = 0; i < arr.size(); ++i) collect_leaves(*arr[i].as_table(), key + "." + std::to_string(i), out);
  } else {
    out.push_back({key, node.source().begin.line, node.source().begin.column});
  }
}

void collect_leaves(const toml::table& table, const std::string& prefix, std::vector<Leaf>& out) {
  for (const auto& [k, v] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    collect_node(v, key, out);
  }
}

// Same values: tables with the same keys, arrays of the same length, equal leaves; an integer and a
// float are equal when their values are (50 and 50.0 set the same parameter).
bool same_node(const toml::node& a, const toml::node& b);

bool same_table(const toml::table& a, const toml::table& b) {
  if (a.size() != b.size()) return false;
  for (const auto& [k, v] : a) {
    const toml::node* w = b.get(k.str());
    if (!w || !same_node(v, *w)) return false;
  }
  return true;
}

bool same_node(const toml::node& a, const toml::node& b) {
  if (a.is_number() && b.is_number()) return a.value<double>() == b.value<double>();
  if (a.type() != b.type()) return false;
  if (const toml::table* t = a.as_table()) return same_table(*t, *b.as_table());
  if (const toml::array* x = a.as_array()) {
    const toml::array& y = *b.as_array();
    if (x->size() != y.size()) return false;
    for (std::size_t i = 0; i < x->size(); ++i)
      if (!same_node((*x)[i], y[i])) return false;
    return true;
  }
  if (const auto* s = a.as_string()) return s->get() == b.as_string()->get();
  if (const auto* v = a.as_boolean()) return v->get() == b.as_boolean()->get();
  if (const auto* v = a.as_date()) return v->get() == b.as_date()->get();
  if (const auto* v = a.as_time()) return v->get() == b.as_time()->get();
  if (const auto* v = a.as_date_time()) return v->get() == b.as_date_time()->get();
  return false;
}

}  // namespace

struct Config::Impl {
  std::string source;
  toml::table doc;
  mutable std::set<std::string> used;
  mutable toml::table defaults;

  // Node addressed by a dotted key (array elements by index), or nullptr.
  const toml::node* find(const std::string& key) const {
    if (key.empty()) return nullptr;
    const toml::node* node = &doc;
    for (const std::string& part : split_dotted(key)) {
      if (const toml::table* tbl = node->as_table()) {
        node = tbl->get(part);
      } else if (const toml::array* arr = node->as_array()) {
        const auto idx = parse_index(part);
        node = (idx && *idx < arr->size()) ? arr->get(*idx) : nullptr;
      } else {
        node = nullptr;
      }
      if (node == nullptr) return nullptr;
    }
    return node;
  }

  // Records the default a getter applied for an absent key (Config::defaults()).
  template <class T>
  const T& remember(const std::string& key, const T& value) const {
    toml::table* t = &defaults;
    const std::vector<std::string> parts = split_dotted(key);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      toml::node* next = t->get(parts[i]);
      if (next == nullptr || !next->is_table()) next = &t->insert_or_assign(parts[i], toml::table{}).first->second;
      t = next->as_table();
    }
    t->insert_or_assign(parts.back(), to_node(value));
    return value;
  }
  static toml::array to_node(const std::vector<double>& v) {
    toml::array a;
    for (double x : v) a.push_back(x);
    return a;
  }
  static toml::array to_node(const std::vector<std::vector<double>>& m) {
    toml::array a;
    for (const auto& row : m) a.push_back(to_node(row));
    return a;
  }
  static long to_node(long v) { return v; }
  static double to_node(double v) { return v; }
  static bool to_node(bool v) { return v; }
  static const std::string& to_node(const std::string& v) { return v; }

  // Marks the key used and returns its node (nullptr if absent).
  const toml::node* use(const std::string& key) const {
    used.insert(key);
    return find(key);
  }

  [[noreturn]] void fail(const std::string& key, const std::string& reason) const {
    throw ConfigError(source, key, reason);
  }

  [[noreturn]] void wrong_type(const std::string& key, const std::string& expected, const toml::node& got) const {
    fail(key, wrong_type_reason(expected, got));
  }

  [[noreturn]] void missing(const std::string& key) const { fail(key, "missing required key"); }

  std::vector<double> number_array(const std::string& key, const toml::node& node, const std::string& what,
                                   const std::string& elem_prefix) const {
    const toml::array* arr = node.as_array();
    if (arr == nullptr) wrong_type(key, what, node);
    std::vector<double> values;
    values.reserve(arr->size());
    for (std::size_t i = 0; i < arr->size(); ++i) {
      const auto v = toml_number((*arr)[i]);
      if (!v) {
        fail(key, "expected " + with_article(what) + ", element " + elem_prefix + std::to_string(i) + " is " +
                      toml_type_name((*arr)[i]));
      }
      if (!std::isfinite(*v)) fail(key, "element " + elem_prefix + std::to_string(i) + " is not a finite number");
      values.push_back(*v);
    }
    return values;
  }

  void apply_override(const std::string& text) {
    const std::size_t eq = text.find('=');
    const std::string key = eq == std::string::npos ? std::string() : text.substr(0, eq);
    if (eq == std::string::npos || !is_valid_dotted_key(key)) {
      fail(text, "malformed override, expected section.key=value");
    }
    const std::string value_text = text.substr(eq + 1);

    // Value: a TOML value if "v = <value>" parses, otherwise the raw string.
    std::optional<toml::table> parsed = try_parse_toml("v = " + value_text, "<override>");
    toml::node* parsed_value = (parsed && parsed->size() == 1) ? parsed->get("v") : nullptr;

    // Walk (and create) the intermediate tables; elements of arrays of tables are addressed by index.
    const std::vector<std::string> parts = split_dotted(key);
    toml::node* node = &doc;
    std::string walked;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      const std::string& part = parts[i];
      walked += (walked.empty() ? "" : ".") + part;
      toml::node* next = nullptr;
      if (toml::table* tbl = node->as_table()) {
        next = tbl->get(part);
        if (next == nullptr) next = &tbl->insert_or_assign(part, toml::table{}).first->second;
      } else {
        toml::array& arr = *node->as_array();  // an array of tables, checked below
        const auto idx = parse_index(part);
        if (idx && *idx < arr.size()) next = arr.get(*idx);
        if (next == nullptr) fail(text, "cannot apply override: '" + walked + "' does not exist");
      }
      if (!next->is_table() && !is_array_of_tables(*next)) {
        fail(text, "cannot apply override: '" + walked + "' is " + toml_type_name(*next) + ", not a table");
      }
      node = next;
    }

    const std::string& last = parts.back();
    if (toml::table* tbl = node->as_table()) {
      if (parsed_value) {
        tbl->insert_or_assign(last, std::move(*parsed_value));
      } else {
        tbl->insert_or_assign(last, value_text);
      }
    } else {
      toml::array& arr = *node->as_array();
      const auto idx = parse_index(last);
      if (!idx || *idx >= arr.size()) fail(text, "cannot apply override: '" + key + "' does not exist");
      const auto pos = arr.cbegin() + static_cast<std::ptrdiff_t>(*idx);
      if (parsed_value) {
        arr.replace(pos, std::move(*parsed_value));
      } else {
        arr.replace(pos, value_text);
      }
    }
  }
};

Config::Config(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Config::Config(Config&&) noexcept = default;
Config& Config::operator=(Config&&) noexcept = default;
Config::~Config() = default;

Config Config::from_string(std::string_view text, std::string source_name, const std::vector<std::string>& overrides) {
  auto impl = std::make_unique<Impl>();
  impl->source = std::move(source_name);
  impl->doc = parse_toml(text, impl->source);
  for (const std::string& ov : overrides) impl->apply_override(ov);
  return Config(std::move(impl));
}

Config Config::from_file(const std::string& path, const std::vector<std::string>& overrides) {
  return from_string(read_text_file(path), path, overrides);
}

bool Config::has(const std::string& key) const { return impl_->find(key) != nullptr; }

double Config::get_double(const std::string& key, std::optional<double> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  const auto v = toml_number(*node);
  if (!v) impl_->wrong_type(key, "number", *node);
  // TOML has nan and inf; no parameter is meaningful at either (an inf range bound is not a value).
  if (!std::isfinite(*v)) impl_->fail(key, "expected a finite number, got " + format_g(*v));
  return *v;
}

long Config::get_int(const std::string& key, std::optional<long> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  const auto* i = node->as_integer();
  if (i == nullptr) impl_->wrong_type(key, "integer", *node);
  return static_cast<long>(i->get());
}

bool Config::get_bool(const std::string& key, std::optional<bool> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  const auto* b = node->as_boolean();
  if (b == nullptr) impl_->wrong_type(key, "boolean", *node);
  return b->get();
}

std::string Config::get_string(const std::string& key, std::optional<std::string> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  const auto* s = node->as_string();
  if (s == nullptr) impl_->wrong_type(key, "string", *node);
  return s->get();
}

std::vector<double> Config::get_double_array(const std::string& key, std::optional<std::vector<double>> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  return impl_->number_array(key, *node, "array of numbers", "");
}

std::vector<std::vector<double>> Config::get_double_matrix(const std::string& key,
                                                           std::optional<std::vector<std::vector<double>>> def) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) {
    if (def) return impl_->remember(key, *def);
    impl_->missing(key);
  }
  const std::string what = "array of arrays of numbers";
  const toml::array* arr = node->as_array();
  if (arr == nullptr) impl_->wrong_type(key, what, *node);
  std::vector<std::vector<double>> rows;
  rows.reserve(arr->size());
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& row = (*arr)[i];
    if (!row.is_array()) {
      impl_->fail(key, "expected " + with_article(what) + ", element " + std::to_string(i) + " is " +
                           toml_type_name(row));
    }
    rows.push_back(impl_->number_array(key, row, what, std::to_string(i) + "."));
  }
  return rows;
}

std::size_t Config::table_array_size(const std::string& key) const {
  const toml::node* node = impl_->use(key);
  if (node == nullptr) return 0;
  const toml::array* arr = node->as_array();
  if (arr == nullptr || (!arr->empty() && !arr->is_array_of_tables())) {
    impl_->fail(key, wrong_type_reason("array of tables", *node));
  }
  return arr->size();
}

double Config::get_double_in(const std::string& key, double lo, double hi, std::optional<double> def, bool lo_open,
                             bool hi_open) const {
  const double v = get_double(key, def);
  const bool above_lo = lo_open ? v > lo : v >= lo;
  const bool below_hi = hi_open ? v < hi : v <= hi;
  if (!(above_lo && below_hi)) {
    const char open_br = (lo_open || std::isinf(lo)) ? '(' : '[';
    const char close_br = (hi_open || std::isinf(hi)) ? ')' : ']';
    impl_->fail(key, "value " + format_g(v) + " is outside the valid range " + open_br + format_g(lo) + ", " +
                         format_g(hi) + close_br);
  }
  return v;
}

long Config::get_int_in(const std::string& key, long lo, long hi, std::optional<long> def) const {
  const long v = get_int(key, def);
  if (v < lo || v > hi) {
    constexpr long lmin = std::numeric_limits<long>::min();
    constexpr long lmax = std::numeric_limits<long>::max();
    // Built with append rather than "[" + s: GCC 12 emits a spurious -Wrestrict for the latter.
    std::string lo_s = lo == lmin ? std::string("(-inf") : std::string("[");
    if (lo != lmin) lo_s.append(std::to_string(lo));
    const std::string hi_s = hi == lmax ? "inf)" : std::to_string(hi) + "]";
    impl_->fail(key, "value " + std::to_string(v) + " is outside the valid range " + lo_s + ", " + hi_s);
  }
  return v;
}

std::string Config::get_choice(const std::string& key, const std::vector<std::string>& choices,
                               std::optional<std::string> def) const {
  std::string v = get_string(key, std::move(def));
  if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
    std::string list;
    for (std::size_t i = 0; i < choices.size(); ++i) list += (i ? ", " : "") + choices[i];
    impl_->fail(key, "unknown value '" + v + "'; valid values: " + list);
  }
  return v;
}

std::vector<std::string> Config::used_keys(const std::string& prefix) const {
  std::vector<std::string> out;
  for (const std::string& k : impl_->used)
    if (k.rfind(prefix, 0) == 0) out.push_back(k);
  return out;
}

bool Config::is_used(const std::string& key) const { return impl_->used.count(key) != 0; }

void Config::fail(const std::string& key, const std::string& reason) const { impl_->fail(key, reason); }

void Config::check_all_used() const {
  for (const KeyPosition& k : keys())
    if (!impl_->used.count(k.key)) impl_->fail(k.key, "unknown key");
}

std::vector<Config::KeyPosition> Config::keys() const {
  // Document order: file keys by position, then keys from overrides (no position) by name.
  std::vector<Leaf> leaves;
  collect_leaves(impl_->doc, "", leaves);
  std::stable_sort(leaves.begin(), leaves.end(), [](const Leaf& a, const Leaf& b) {
    return std::make_tuple(a.line == 0, a.line, a.column, a.key) < std::make_tuple(b.line == 0, b.line, b.column, b.key);
  });
  std::vector<KeyPosition> out;
  for (const Leaf& leaf : leaves) out.push_back({leaf.key, leaf.line});
  return out;
}

Config Config::defaults() const {
  auto impl = std::make_unique<Impl>();
  impl->source = impl_->source + " (defaults)";
  impl->doc = impl_->defaults;
  return Config(std::move(impl));
}

bool Config::same_value(const std::string& key, const Config& other) const {
  const toml::node* a = impl_->find(key);
  const toml::node* b = other.impl_->find(key);
  return a != nullptr && b != nullptr && same_node(*a, *b);
}

std::string Config::resolved_text() const {
  std::ostringstream out;
  out << impl_->doc;
  return out.str();
}

bool Config::same_values(const Config& other) const { return same_table(impl_->doc, other.impl_->doc); }

const std::string& Config::source() const { return impl_->source; }

}  // namespace fvpm
