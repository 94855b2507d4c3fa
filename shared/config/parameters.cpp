#include "shared/config/parameters.hpp"

#include "shared/util/error.hpp"
#include "shared/util/input_file.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace fdem {

// ---------------------------------------------------------------- Range ----

Range::Range(double l, double h, bool lo_o, bool hi_o)
    : lo(l), hi(h), lo_open(lo_o), hi_open(hi_o) {}

bool Range::contains(double v) const {
  if (std::isnan(v)) return false;
  const bool above = lo_open ? v > lo : v >= lo;
  const bool below = hi_open ? v < hi : v <= hi;
  return above && below;
}

std::string Range::str() const {
  return cat(lo_open ? "(" : "[", detail::format_real(lo), ", ", detail::format_real(hi),
             hi_open ? ")" : "]");
}

std::string_view kind_name(Kind kind) {
  switch (kind) {
  case Kind::real:
    return "real";
  case Kind::integer:
    return "integer";
  case Kind::boolean:
    return "boolean";
  case Kind::string:
    return "string";
  case Kind::choice:
    return "choice";
  case Kind::vec3:
    return "3 reals";
  case Kind::real_list:
    return "list of reals";
  case Kind::string_list:
    return "list of strings";
  case Kind::section:
    return "section";
  case Kind::section_list:
    return "list of sections";
  }
  return "?";
}

// ---------------------------------------------------------- SectionSpec ----

namespace {

bool is_section_kind(Kind k) {
  return k == Kind::section || k == Kind::section_list;
}
Kind element_kind(Kind k) {
  return k == Kind::string_list ? Kind::string : Kind::real;
}

[[noreturn]] void declaration_error(const std::string& name, const std::string& what) {
  throw std::logic_error(cat("parameter '", name, "': ", what));
}

} // namespace

Key& SectionSpec::add(Key key) {
  if (key.name.empty()) declaration_error(key.name, "empty name");
  if (find(key.name)) declaration_error(key.name, "declared twice");
  if (key.kind == Kind::choice && key.choices.empty()) declaration_error(key.name, "no choices");
  if (key.default_value) {
    // The default must itself be a valid value: check it with the parser.
    const Key& k = key;
    auto check = [&](Kind kind, const std::string& text) {
      Value ignored;
      if (auto msg = detail::parse_scalar(k, kind, text, k.name, ignored))
        declaration_error(k.name, "default is invalid: " + *msg);
    };
    switch (key.kind) {
    case Kind::real:
      check(Kind::real, detail::format_real(std::get<double>(*key.default_value)));
      break;
    case Kind::integer:
      check(Kind::integer, std::to_string(std::get<std::int64_t>(*key.default_value)));
      break;
    case Kind::choice:
      check(Kind::choice, std::get<std::string>(*key.default_value));
      break;
    case Kind::vec3:
    case Kind::real_list: {
      const auto& xs = std::get<std::vector<double>>(*key.default_value);
      for (double x : xs) check(Kind::real, detail::format_real(x));
      if (xs.size() < key.min_items) declaration_error(key.name, "default has too few entries");
      break;
    }
    default:
      break;
    }
  }
  keys_.push_back(std::move(key));
  return keys_.back();
}

const Key* SectionSpec::find(std::string_view name) const {
  for (const Key& k : keys_)
    if (k.name == name) return &k;
  return nullptr;
}

std::string SectionSpec::names() const {
  std::string out;
  for (const Key& k : keys_) out += (out.empty() ? "" : ", ") + k.name;
  return out;
}

KeyHandle& KeyHandle::short_name(char c) {
  key_->short_name = c;
  return *this;
}
KeyHandle& KeyHandle::positional() {
  key_->positional = true;
  return *this;
}
KeyHandle& KeyHandle::metavar(std::string name) {
  key_->metavar = std::move(name);
  return *this;
}
KeyHandle& KeyHandle::min_items(std::size_t n) {
  key_->min_items = n;
  return *this;
}

// ------------------------------------------------------- values as text ----

namespace detail {

std::string format_real(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  char buf[64];
  // Shortest text that reads back to the same double.
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<double> to_real(std::string_view text) {
  text = trim(text);
  bool negative = false;
  std::string_view body = text;
  if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
    negative = body.front() == '-';
    body.remove_prefix(1);
  }
  const std::string l = lower(body);
  if (l == ".inf" || l == "inf" || l == "infinity")
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  if (body.empty() || body.front() == '+' || body.front() == '-' || l.find("nan") != l.npos)
    return std::nullopt;
  double v = 0;
  auto res = std::from_chars(body.data(), body.data() + body.size(), v);
  if (res.ec != std::errc() || res.ptr != body.data() + body.size()) return std::nullopt;
  return negative ? -v : v;
}

std::string what_expected(const Key& key, Kind kind) {
  switch (kind) {
  case Kind::real:
    return "a real number";
  case Kind::integer:
    return "an integer";
  case Kind::boolean:
    return "true or false";
  case Kind::string:
    return "a string";
  case Kind::choice: {
    std::string list;
    for (const auto& c : key.choices) list += (list.empty() ? "" : ", ") + c;
    return "one of (" + list + ")";
  }
  case Kind::vec3:
    return "a list of 3 real numbers";
  case Kind::real_list:
    return "a list of real numbers";
  case Kind::string_list:
    return "a list of strings";
  case Kind::section:
    return "a mapping of key: value";
  case Kind::section_list:
    return "a list of entries (- key: value)";
  }
  return "?";
}

} // namespace

std::optional<std::string> parse_scalar(const Key& key, Kind kind, std::string_view text,
                                        const std::string& display, Value& out) {
  auto type_error = [&] {
    return cat(display, ": expected ", what_expected(key, kind), ", got '", text, "'");
  };
  auto range_error = [&] {
    return cat(display, " = ", trim(text), " is out of range ", key.range.str());
  };
  switch (kind) {
  case Kind::real: {
    auto v = to_real(text);
    if (!v) return type_error();
    if (!key.range.contains(*v)) return range_error();
    out = *v;
    return std::nullopt;
  }
  case Kind::integer: {
    std::string_view t = trim(text);
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    std::int64_t v = 0;
    auto res = std::from_chars(t.data(), t.data() + t.size(), v);
    if (res.ec == std::errc::result_out_of_range) return range_error();
    if (t.empty() || res.ec != std::errc() || res.ptr != t.data() + t.size()) return type_error();
    if (!key.range.contains(static_cast<double>(v))) return range_error();
    out = v;
    return std::nullopt;
  }
  case Kind::boolean: {
    const std::string l = lower(trim(text));
    if (l == "true" || l == "yes" || l == "on")
      out = true;
    else if (l == "false" || l == "no" || l == "off")
      out = false;
    else
      return type_error();
    return std::nullopt;
  }
  case Kind::string:
    out = std::string(text);
    return std::nullopt;
  case Kind::choice: {
    if (std::find(key.choices.begin(), key.choices.end(), text) == key.choices.end())
      return type_error();
    out = std::string(text);
    return std::nullopt;
  }
  default:
    return cat(display, ": not a scalar kind");
  }
}

std::string format_value(const Key&, const Value& value) {
  struct Visitor {
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(std::int64_t i) const { return std::to_string(i); }
    std::string operator()(double d) const { return format_real(d); }
    std::string operator()(const std::string& s) const { return s; }
    std::string operator()(const std::vector<double>& xs) const {
      std::string out = "[";
      for (std::size_t i = 0; i < xs.size(); ++i) out += (i ? ", " : "") + format_real(xs[i]);
      return out + "]";
    }
    std::string operator()(const std::vector<std::string>& xs) const {
      std::string out = "[";
      for (std::size_t i = 0; i < xs.size(); ++i) out += (i ? ", " : "") + xs[i];
      return out + "]";
    }
  };
  return std::visit(Visitor{}, value);
}

std::string closest_match(std::string_view name, const std::vector<std::string>& candidates) {
  // Optimal-string-alignment distance: a swapped pair of letters counts one.
  auto distance = [](std::string_view a, std::string_view b) {
    const std::size_t n = a.size(), m = b.size();
    std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
    for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
    for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
    for (std::size_t i = 1; i <= n; ++i)
      for (std::size_t j = 1; j <= m; ++j) {
        const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
        d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
        if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
          d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    return d[n][m];
  };
  std::string best;
  std::size_t best_d = 1 + name.size() / 5; // a plausible typo, not a different word
  for (const auto& c : candidates) {
    const std::size_t d = distance(name, c);
    if (d <= best_d && (best.empty() || d < best_d)) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

// --------------------------------------------------------------- parsing ----

namespace {

// Where a value came from: file:line:column, or the --set that put it there.
struct Origins {
  std::string file;
  struct Override {
    std::string path;  // canonical: list entries by index
    std::string label; // "--set time.end_time=-1"
    bool subtree;      // the whole subtree came from the override (else: created on its path)
  };
  std::vector<Override> overrides;

  std::string where(const std::string& path, const YAML::Mark& mark) const {
    for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)
      if (path == it->path || (it->subtree && path.rfind(it->path + ".", 0) == 0)) return it->label;
    if (mark.is_null()) return file;
    return cat(file, ":", mark.line + 1, ":", mark.column + 1);
  }
};

std::string join(const std::string& path, const std::string& name) {
  return path.empty() ? name : path + "." + name;
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "no value";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  return "a mapping";
}

std::string section_phrase(const std::string& path) {
  return path.empty() ? std::string("at top level") : "in section '" + path + "'";
}

void parse_section(const SectionSpec& spec, void* obj, const YAML::Node& node,
                   const std::string& path, const YAML::Mark& section_mark, const Origins& o);

void parse_value(const Key& k, void* obj, const YAML::Node& key_node, const YAML::Node& value,
                 const std::string& path, const Origins& o) {
  // yaml-cpp marks an empty value at the start of the next token: point at the key.
  const bool empty = !value.IsDefined() || value.IsNull();
  const std::string where = o.where(path, empty ? key_node.Mark() : value.Mark());
  auto fail = [&](const std::string& msg) { throw_input(where, ": ", msg); };
  auto expected = [&](const std::string& got) {
    fail(cat(path, ": expected ", what_expected(k, k.kind), ", got ", got));
  };

  switch (k.kind) {
  case Kind::real:
  case Kind::integer:
  case Kind::boolean:
  case Kind::string:
  case Kind::choice: {
    if (!value.IsScalar() || empty) expected(describe(value));
    Value v;
    if (auto msg = parse_scalar(k, k.kind, value.Scalar(), path, v)) fail(*msg);
    k.set(obj, v);
    return;
  }
  case Kind::vec3:
  case Kind::real_list:
  case Kind::string_list: {
    if (!value.IsSequence()) expected(describe(value));
    if (k.kind == Kind::vec3 && value.size() != 3) expected(cat("a list of ", value.size()));
    if (value.size() < k.min_items)
      fail(cat(path, ": needs at least ", k.min_items, " entries, got ", value.size()));
    std::vector<double> reals;
    std::vector<std::string> strings;
    for (std::size_t i = 0; i < value.size(); ++i) {
      const YAML::Node item = value[i];
      const std::string item_path = cat(path, "[", i, "]");
      const std::string item_where = o.where(path, item.Mark());
      if (!item.IsScalar())
        throw_input(item_where, ": ", item_path, ": expected ",
                    what_expected(k, element_kind(k.kind)), ", got ", describe(item));
      Value v;
      if (auto msg = parse_scalar(k, element_kind(k.kind), item.Scalar(), item_path, v))
        throw_input(item_where, ": ", *msg);
      if (k.kind == Kind::string_list)
        strings.push_back(std::get<std::string>(v));
      else
        reals.push_back(std::get<double>(v));
    }
    if (k.kind == Kind::string_list)
      k.set(obj, Value(std::move(strings)));
    else
      k.set(obj, Value(std::move(reals)));
    return;
  }
  case Kind::section:
    parse_section(*k.sub, k.sub_object(obj), value, path, key_node.Mark(), o);
    return;
  case Kind::section_list: {
    if (!empty && !value.IsSequence()) expected(describe(value));
    const std::size_t n = empty ? 0 : value.size();
    if (n < k.min_items)
      fail(cat(path, ": needs at least ", k.min_items, k.min_items == 1 ? " entry" : " entries"));
    k.list_resize(obj, n);
    for (std::size_t i = 0; i < n; ++i) {
      const YAML::Node item = value[i];
      const std::string item_path = cat(path, ".", i);
      if (!item.IsMap())
        throw_input(o.where(item_path, item.Mark()), ": ", item_path, ": expected ",
                    what_expected(k, Kind::section), ", got ", describe(item));
      parse_section(*k.sub, k.list_element(obj, i), item, item_path, item.Mark(), o);
    }
    return;
  }
  }
}

void parse_section(const SectionSpec& spec, void* obj, const YAML::Node& node,
                   const std::string& path, const YAML::Mark& section_mark, const Origins& o) {
  const bool present = node.IsDefined() && !node.IsNull();
  if (present && !node.IsMap())
    throw_input(o.where(path, node.Mark()), ": section '", path,
                "' must be a mapping of key: value, got ", describe(node));

  struct Entry {
    std::string name;
    YAML::Node key, value;
  };
  std::vector<Entry> entries;
  if (present) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      // Copies: yaml-cpp's it-> points into a temporary.
      const YAML::Node key = it->first;
      const YAML::Node value = it->second;
      if (!key.IsScalar())
        throw_input(o.where(path, key.Mark()), ": keys ", section_phrase(path),
                    " must be names, got ", describe(key));
      const std::string name = key.Scalar();
      const std::string child = join(path, name);
      if (!spec.find(name)) {
        if (path.empty())
          throw_input(o.where(child, key.Mark()), ": unknown top-level key '", name,
                      "' (allowed: ", spec.names(), ")");
        throw_input(o.where(child, key.Mark()), ": unknown key '", name, "' in section '", path,
                    "' (allowed: ", spec.names(), ")");
      }
      for (const Entry& e : entries)
        if (e.name == name)
          throw_input(o.where(child, key.Mark()), ": duplicate key '", name, "' ",
                      section_phrase(path), " (first at line ", e.key.Mark().line + 1, ")");
      entries.push_back({name, key, value});
    }
  }

  for (const Key& k : spec.keys()) {
    const std::string child = join(path, k.name);
    const Entry* e = nullptr;
    for (const Entry& candidate : entries)
      if (candidate.name == k.name) e = &candidate;
    if (e) {
      parse_value(k, obj, e->key, e->value, child, o);
      continue;
    }
    if (k.required) {
      const char* noun = k.kind == Kind::section        ? "section"
                         : k.kind == Kind::section_list ? "list"
                                                        : "key";
      if (path.empty() && is_section_kind(k.kind))
        throw_input(o.where(path, section_mark), ": missing required ", noun, " '", k.name, "'");
      throw_input(o.where(path, section_mark), ": missing required ", noun, " '", k.name, "' ",
                  section_phrase(path));
    }
    if (k.kind == Kind::section) {
      // Absent: all defaults, but its own required keys are still required.
      parse_section(*k.sub, k.sub_object(obj), YAML::Node(), child, section_mark, o);
    } else if (k.kind == Kind::section_list) {
      k.list_resize(obj, 0);
    } else {
      k.set(obj, *k.default_value);
    }
  }
}

// Applies "path=value" to the tree and records where the new nodes came from.
void apply_override(YAML::Node& root, const std::string& text, Origins& o) {
  const std::string label = "--set " + text;
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw_input(label, ": expected section.key=value, e.g. --set time.end_time=2e-3");
  const std::string path = text.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(text.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw_input(label, ": the value is not valid YAML: ", e.msg);
  }

  std::vector<std::string> segments;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    segments.push_back(path.substr(start, dot - start));
    if (segments.back().empty()) throw_input(label, ": empty key in '", path, "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }

  YAML::Node cur = root;
  std::string canonical;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const std::string& seg = segments[s];
    const bool last = s + 1 == segments.size();
    YAML::Node next;
    if (cur.IsSequence()) {
      std::optional<std::size_t> index;
      if (std::all_of(seg.begin(), seg.end(), [](char c) { return std::isdigit(c); })) {
        index = std::stoul(seg);
        if (*index >= cur.size()) index.reset();
      } else {
        for (std::size_t i = 0; i < cur.size() && !index; ++i) {
          const YAML::Node entry = cur[i];
          if (entry.IsMap()) {
            const YAML::Node name = static_cast<const YAML::Node&>(entry)["name"];
            if (name.IsDefined() && name.IsScalar() && name.Scalar() == seg) index = i;
          }
        }
      }
      if (!index)
        throw_input(label, ": '", canonical, "' has no entry '", seg, "' (it has ", cur.size(),
                    " entries; use an index from 0 or an entry's name)");
      canonical = cat(canonical, ".", *index);
      if (last) {
        cur[*index] = value;
        o.overrides.push_back({canonical, label, true});
        return;
      }
      next.reset(cur[*index]);
    } else if (cur.IsMap()) {
      canonical = join(canonical, seg);
      if (last) {
        cur[seg] = value;
        o.overrides.push_back({canonical, label, true});
        return;
      }
      const YAML::Node existing = static_cast<const YAML::Node&>(cur)[seg];
      if (!existing.IsDefined() || existing.IsNull()) {
        cur[seg] = YAML::Node(YAML::NodeType::Map);
        o.overrides.push_back({canonical, label, false});
      }
      next.reset(cur[seg]);
    } else {
      throw_input(label, ": '", canonical, "' is a value, not a section");
    }
    cur.reset(next);
  }
}

} // namespace

namespace {

// The offset of the first byte that is not part of well-formed UTF-8 (overlong forms,
// surrogates and code points past U+10FFFF included), or npos. Strings of the case go
// into results (summary.json, HDF5 attributes) that other programs must be able to read.
std::size_t first_invalid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int more = 0; // continuation bytes
    if (c >= 0x80) more = (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
    if (more < 0 || i + static_cast<std::size_t>(more) >= s.size() + (more == 0 ? 1 : 0)) return i;
    std::uint32_t cp = more == 0 ? c : c & (0x3Fu >> more);
    for (int k = 1; k <= more; ++k) {
      const auto d = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
      if ((d >> 6) != 0x2) return i;
      cp = (cp << 6) | (d & 0x3Fu);
    }
    constexpr std::uint32_t least[] = {0, 0x80, 0x800, 0x10000};
    if (cp < least[more] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += static_cast<std::size_t>(more) + 1;
  }
  return std::string_view::npos;
}

// `where` is a file name (line and column are added) or an option.
void require_utf8(std::string_view text, const std::string& where, bool is_file) {
  const std::size_t bad = first_invalid_utf8(text);
  if (bad == std::string_view::npos) return;
  char byte[8];
  std::snprintf(byte, sizeof byte, "0x%02X",
                static_cast<unsigned>(static_cast<unsigned char>(text[bad])));
  std::string at = where;
  if (is_file) {
    const std::size_t nl = text.substr(0, bad).rfind('\n');
    const std::size_t column = bad - (nl == std::string_view::npos ? 0 : nl + 1) + 1;
    at += cat(":",
              1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(bad), '\n'),
              ":", column);
  }
  throw_input(at, ": not UTF-8 text (byte ", byte, "); case files and --set values must be UTF-8");
}

} // namespace

void parse_text(const SectionSpec& spec, void* obj, std::string_view yaml,
                const std::string& origin, const std::vector<std::string>& overrides) {
  Origins o{origin, {}};
  require_utf8(yaml, origin, true);
  for (const std::string& text : overrides)
    require_utf8(text, "--set " + text.substr(0, text.find('=')), false);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    if (e.mark.is_null()) throw_input(origin, ": YAML syntax error: ", e.msg);
    throw_input(origin, ":", e.mark.line + 1, ":", e.mark.column + 1,
                ": YAML syntax error: ", e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap())
    throw_input(o.where("", root.Mark()),
                ": expected a mapping of sections (key: value) at top level, got ", describe(root));
  for (const std::string& text : overrides) apply_override(root, text, o);
  parse_section(spec, obj, root, "", YAML::Mark::null_mark(), o);
}

void fill_defaults(const SectionSpec& spec, void* obj) {
  for (const Key& k : spec.keys()) {
    if (k.kind == Kind::section)
      fill_defaults(*k.sub, k.sub_object(obj));
    else if (k.kind == Kind::section_list)
      k.list_resize(obj, 0);
    else if (k.default_value)
      k.set(obj, *k.default_value);
  }
}

std::string read_case_file(const std::filesystem::path& file) {
  require_regular_file(file, "case file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw_input(file.string(), ": cannot open the case file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// ---------------------------------------------------------------- output ----

namespace {

// Strings that a generic YAML reader would take for a number, boolean or
// null are quoted, so the stored configuration means the same to any reader.
bool needs_quotes(const std::string& s) {
  if (s.empty()) return true;
  const std::string l = lower(s);
  if (l == "null" || l == "~" || l == "true" || l == "false" || l == "yes" || l == "no" ||
      l == "on" || l == "off" || l == "y" || l == "n")
    return true;
  return to_real(s).has_value() || l == ".nan" || l == "nan";
}

void emit_string(YAML::Emitter& em, const std::string& s) {
  if (needs_quotes(s))
    em << YAML::DoubleQuoted << s;
  else
    em << s;
}

std::string yaml_real(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  return format_real(v);
}

void emit_section(YAML::Emitter& em, const SectionSpec& spec, const void* obj);

void emit_key(YAML::Emitter& em, const Key& k, const void* obj) {
  em << YAML::Key << k.name << YAML::Value;
  // Held here: the loops below iterate inside it.
  const Value value = is_section_kind(k.kind) ? Value() : k.get(obj);
  switch (k.kind) {
  case Kind::real:
    em << yaml_real(std::get<double>(value));
    break;
  case Kind::integer:
    em << std::get<std::int64_t>(value);
    break;
  case Kind::boolean:
    em << std::get<bool>(value);
    break;
  case Kind::string:
  case Kind::choice:
    emit_string(em, std::get<std::string>(value));
    break;
  case Kind::vec3:
  case Kind::real_list:
    em << YAML::Flow << YAML::BeginSeq;
    for (double x : std::get<std::vector<double>>(value)) em << yaml_real(x);
    em << YAML::EndSeq;
    break;
  case Kind::string_list:
    em << YAML::Flow << YAML::BeginSeq;
    for (const auto& s : std::get<std::vector<std::string>>(value)) emit_string(em, s);
    em << YAML::EndSeq;
    break;
  case Kind::section:
    emit_section(em, *k.sub, k.sub_object_const(obj));
    break;
  case Kind::section_list: {
    const std::size_t n = k.list_size(obj);
    if (n == 0) em << YAML::Flow;
    em << YAML::BeginSeq;
    for (std::size_t i = 0; i < n; ++i) emit_section(em, *k.sub, k.list_element_const(obj, i));
    em << YAML::EndSeq;
    break;
  }
  }
}

void emit_section(YAML::Emitter& em, const SectionSpec& spec, const void* obj) {
  if (spec.keys().empty()) em << YAML::Flow;
  em << YAML::BeginMap;
  for (const Key& k : spec.keys()) emit_key(em, k, obj);
  em << YAML::EndMap;
}

void echo_section(std::vector<std::string>& out, const SectionSpec& spec, const void* obj,
                  const std::string& prefix) {
  for (const Key& k : spec.keys()) {
    const std::string name = prefix + k.name;
    if (k.kind == Kind::section) {
      echo_section(out, *k.sub, k.sub_object_const(obj), name + ".");
    } else if (k.kind == Kind::section_list) {
      const std::size_t n = k.list_size(obj);
      if (n == 0) out.push_back(name + " = []");
      for (std::size_t i = 0; i < n; ++i)
        echo_section(out, *k.sub, k.list_element_const(obj, i), cat(name, ".", i, "."));
    } else {
      const std::string text = format_value(k, k.get(obj));
      out.push_back(name + " = " + (text.empty() ? std::string("\"\"") : text));
    }
  }
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

void reference_section(std::ostringstream& os, const SectionSpec& spec, const std::string& heading,
                       const std::string& path, const std::string& help) {
  os << "## " << heading << "\n\n";
  if (!help.empty()) os << md_escape(help) << "\n\n";
  os << "| key | type | default | allowed | description |\n|---|---|---|---|---|\n";
  for (const Key& k : spec.keys()) {
    std::string def, allowed;
    if (k.required)
      def = "**required**";
    else if (k.kind == Kind::section)
      def = "see below";
    else if (k.kind == Kind::section_list)
      def = "`[]`";
    else {
      const std::string text = format_value(k, *k.default_value);
      def = text.empty() ? "`\"\"`" : "`" + text + "`";
    }
    if (k.kind == Kind::choice) {
      for (const auto& c : k.choices) allowed += (allowed.empty() ? "" : ", ") + ("`" + c + "`");
    } else if (k.kind == Kind::real || k.kind == Kind::integer || k.kind == Kind::vec3 ||
               k.kind == Kind::real_list) {
      allowed = k.range.unbounded() ? "any" : k.range.str();
      if (k.kind == Kind::vec3 || k.kind == Kind::real_list) allowed = "each " + allowed;
    }
    if (k.min_items > 0 && k.kind != Kind::vec3)
      allowed += cat(allowed.empty() ? "" : "; ", "at least ", k.min_items,
                     k.min_items == 1 ? " entry" : " entries");
    os << "| `" << k.name << "` | " << kind_name(k.kind) << " | " << def << " | "
       << md_escape(allowed) << " | " << md_escape(k.help) << " |\n";
  }
  os << "\n";
  for (const Key& k : spec.keys()) {
    if (k.kind == Kind::section) {
      const std::string child = join(path, k.name);
      reference_section(os, *k.sub, "`" + child + "`", child, k.help);
    } else if (k.kind == Kind::section_list) {
      const std::string child = join(path, k.name) + "[]";
      reference_section(os, *k.sub, "`" + child + "` (each entry)", child, k.help);
    }
  }
}

} // namespace

std::string to_yaml(const SectionSpec& spec, const void* obj) {
  YAML::Emitter em;
  emit_section(em, spec, obj);
  return std::string(em.c_str()) + "\n";
}

std::vector<std::string> echo_lines(const SectionSpec& spec, const void* obj) {
  std::vector<std::string> out;
  echo_section(out, spec, obj, "");
  return out;
}

std::string reference_markdown(const SectionSpec& spec, std::string_view title) {
  std::ostringstream os;
  os << "# " << title << "\n\n"
     << "Generated from the declared parameters: every key with its type, default, allowed "
        "values and meaning. Ranges use interval notation: `(0, inf)` excludes 0, `[0, 1]` "
        "includes both ends.\n\n";
  reference_section(os, spec, "Top level", "", "");
  return os.str();
}

} // namespace detail
} // namespace fdem
