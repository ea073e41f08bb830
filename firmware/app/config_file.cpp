#include "firmware/app/config_file.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "base/parse.hpp"
#include "base/text_file.hpp"
#include "base/toml_file.hpp"

namespace hips::app {
namespace {

/// The value of `n` as `spec` wants it; false when it is of another type or outside the range.
bool convert(const toml::node& n, const KeySpec& spec, ConfigValue& v) {
  switch (spec.kind) {
    case ValueKind::kNumber: {
      const auto d = n.value<double>();
      if (!d || !std::isfinite(*d) || !spec.range.contains(*d)) return false;
      v.number = *d;
      return true;
    }
    case ValueKind::kInteger: {
      const auto i = n.value<int64_t>();
      if (!i || !n.is_integer() || !spec.range.contains(static_cast<double>(*i))) return false;
      v.integer = *i;
      return true;
    }
    case ValueKind::kBool: {
      const auto b = n.value<bool>();
      if (b) v.flag = *b;
      return b.has_value();
    }
    case ValueKind::kText: {
      auto s = n.value<std::string>();
      if (s) v.text = std::move(*s);
      return s.has_value();
    }
    case ValueKind::kNumbers: {
      // The elements are the store's to check (a NaN stands for one that is not a number).
      const toml::array* a = n.as_array();
      if (!a) return false;
      for (const auto& e : *a) v.numbers.push_back(e.value<double>().value_or(std::nan("")));
      return true;
    }
  }
  return false;
}

const KeySpec* find_key(const ConfigSchema& schema, const std::string& section,
                        const std::string& key) {
  for (const SectionSpec& s : schema.read) {
    if (s.name != section) continue;
    for (const KeySpec& k : s.keys)
      if (k.prefix ? key.rfind(k.name, 0) == 0 : key == k.name) return &k;
  }
  return nullptr;
}

bool is_skipped(const ConfigSchema& schema, const std::string& section) {
  return std::find(schema.skipped.begin(), schema.skipped.end(), section) != schema.skipped.end();
}

}  // namespace

bool load_config_file(const std::string& path, const ConfigSchema& schema, std::string* err) {
  toml::table tbl;
  std::string text;
  if (!base::read_text_file(path, base::TextFileLimits{}, text, err)) return false;
  if (!base::parse_toml_text(text, path, tbl, err)) {
    if (err) base::clip_message(*err);
    return false;
  }
  const std::string folder = base::folder_of(path);
  auto fail = [&](const toml::node& n, const std::string& key, const std::string& why) {
    if (err) *err = path + ":" + std::to_string(n.source().begin.line) + ": " + key + ": " + why;
    return false;
  };
  for (auto&& [section, node] : tbl) {
    const std::string sec(section.str());
    const toml::table* t = node.as_table();
    if (!t) return fail(node, sec, "expected a [section]");
    for (auto&& [k, n] : *t) {
      const std::string name(k.str());
      const KeySpec* spec = find_key(schema, sec, name);
      if (!spec && is_skipped(schema, sec)) continue;
      if (!spec) return fail(n, sec + "." + name, "unknown key");
      if (!spec->store) continue;
      ConfigValue v;
      v.line = static_cast<long>(n.source().begin.line);
      v.folder = folder;
      std::string why;
      if (!convert(n, *spec, v) || !spec->store(v, &why))
        return fail(n, sec + "." + name, why.empty() ? spec->expected : why);
    }
  }
  return true;
}

std::vector<std::string> section_names(const std::vector<SectionSpec>& sections) {
  std::vector<std::string> names;
  for (const SectionSpec& s : sections)
    if (std::find(names.begin(), names.end(), s.name) == names.end()) names.push_back(s.name);
  return names;
}

KeySpec number_key(std::string name, Interval range, double& to, std::string expected) {
  return {std::move(name), ValueKind::kNumber, range, std::move(expected),
          [&to](const ConfigValue& v, std::string*) {
            to = v.number;
            return true;
          }};
}

KeySpec integer_key(std::string name, Interval range, int& to, std::string expected) {
  return {std::move(name), ValueKind::kInteger, range, std::move(expected),
          [&to](const ConfigValue& v, std::string*) {
            to = static_cast<int>(v.integer);
            return true;
          }};
}

KeySpec bool_key(std::string name, bool& to, std::string expected) {
  return {std::move(name),
          ValueKind::kBool,
          {},
          std::move(expected),
          [&to](const ConfigValue& v, std::string*) {
            to = v.flag;
            return true;
          }};
}

KeySpec text_key(std::string name, std::string& to, std::string expected, bool non_empty) {
  return {std::move(name),
          ValueKind::kText,
          {},
          std::move(expected),
          [&to, non_empty](const ConfigValue& v, std::string*) {
            to = v.text;
            return !non_empty || !to.empty();
          }};
}

KeySpec path_key(std::string name, std::string& to, std::string expected, bool non_empty) {
  return {std::move(name),
          ValueKind::kText,
          {},
          std::move(expected),
          [&to, non_empty](const ConfigValue& v, std::string*) {
            to = (!v.text.empty() && v.text[0] == '/') ? v.text : v.folder + v.text;
            return !non_empty || !v.text.empty();
          }};
}

}  // namespace hips::app
