#pragma once
// Declared parameters: case-file sections and command-line options described
// once, with kind, default (or "required"), range and help for every key (in
// the manner of deal.II's ParameterHandler declare/parse and ParameterAcceptor,
// MFEM's OptionsParser).
//
// A section is a plain struct with a static declare function binding keys to
// its members. A key's default is the member's initial value: the declaration
// reads it from a value-initialised struct (`T{}.*member`), so it is written
// once, in the struct:
//
//   struct TimeSection {
//     double end_time = 0;
//     double safety = 0.8;
//     std::string integrator = "central_difference";
//     static void declare(fdem::Section<TimeSection>& s) {
//       s.real("end_time", &TimeSection::end_time, fdem::required,
//              fdem::Range::positive(), "simulated time [s]");
//       s.real("safety", &TimeSection::safety, fdem::Range::left_open(0, 1),
//              "dt = safety * min(dt_FE, dt_DE)");
//       s.choice("integrator", &TimeSection::integrator, {"central_difference"},
//                "time integration scheme");
//     }
//   };
//
// Every kind also takes an explicit default after the member
// (`s.real("safety", &TimeSection::safety, 0.8, range, help)`), for a default
// that differs from the member's initial value; `fdem::required` in that place
// makes the key required (no default).
//
// A case file is the same thing one level up: a struct whose declare binds its
// sections (`s.section("time", &Case::time, fdem::required, "...")`) and lists
// of sections (`s.list("boundary_conditions", &Case::bcs, "...")`). Then
//
//   Case c = fdem::parse_case_file<Case>("case.yaml", {"time.end_time=2e-3"});
//   std::string stored = fdem::to_yaml(c);   // every key, defaults filled
//   for (auto& l : fdem::echo_lines(c)) fdem::log::info(l);
//
// Every mistake is one InputError line "file:line:column: what (what is
// allowed)", line and column 1-based, or "--set text: ..." for an override.
//
// Rules worth knowing:
// - A key that is absent takes its default; a required key (declared with
//   fdem::required instead of a default) must be present. An absent optional
//   section is all defaults. `key:` with no value means an empty section or an
//   empty list of sections, and is an error for any other kind.
// - Unknown keys and duplicate keys are errors; keys are case-sensitive.
// - Reals: decimal or scientific notation, `.inf`/`inf` with optional sign;
//   NaN is never accepted. Integers: decimal digits only (no `1e6`). Booleans:
//   true/false, yes/no, on/off (any case).
// - Overrides `path=value` are applied to the YAML tree before validation. A
//   path is dot-separated keys; inside a list of sections a segment is the
//   0-based index or the `name:` of the entry (`boundary_conditions.top.value`).
//   The value is YAML (`3`, `[0, 0, -9.81]`, `abc`; quote text containing
//   ": " or " #"). Missing sections on the path are created; list entries are
//   not. Later overrides of the same key win.
// - Reals are written back in the shortest form that reads back to the same
//   double; strings a generic YAML reader would take for a number, boolean or
//   null are quoted. YAML merge keys (`<<: *base`) are not supported by
//   yaml-cpp 0.7 and are reported as unknown keys.
// - The declared struct must be default-constructible (the defaults of keys
//   declared without one are read from `T{}`); `declare` runs once per type
//   (function-local static), so it must not depend on runtime state.

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace fdem {

// Tag used in place of a default: the key (or section) must be given.
struct Required {
  struct Tag {};
  constexpr explicit Required(Tag) {}
};
inline constexpr Required required{Required::Tag{}};

// An interval of allowed values, each end open or closed, printed in interval
// notation: "(0, inf)", "[0, 1]". The half-infinite factories leave infinity
// out (a physical parameter is finite); closed(0, inf) lets `.inf` mean "no
// limit".
class Range {
public:
  static Range any() { return {-inf(), inf(), true, true}; }
  static Range positive() { return {0.0, inf(), true, true}; }                    // (0, inf)
  static Range non_negative() { return {0.0, inf(), false, true}; }               // [0, inf)
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }    // [lo, hi]
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }        // (lo, hi)
  static Range left_open(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]
  static Range right_open(double lo, double hi) { return {lo, hi, false, true}; } // [lo, hi)
  static Range at_least(double lo) { return {lo, inf(), false, true}; }           // [lo, inf)
  static Range greater_than(double lo) { return {lo, inf(), true, true}; }        // (lo, inf)
  static Range at_most(double hi) { return {-inf(), hi, true, false}; }           // (-inf, hi]
  static Range less_than(double hi) { return {-inf(), hi, true, true}; }          // (-inf, hi)

  bool contains(double v) const;
  bool unbounded() const { return lo == -inf() && hi == inf(); }
  std::string str() const;

  double lo, hi;
  bool lo_open, hi_open;

private:
  Range(double l, double h, bool lo_o, bool hi_o);
  static constexpr double inf() { return std::numeric_limits<double>::infinity(); }
};

enum class Kind {
  real,
  integer,
  boolean,
  string,
  choice,
  vec3,        // exactly three reals
  real_list,   // any number of reals
  string_list, // any number of strings
  section,     // a nested struct
  section_list // a list of nested structs
};
std::string_view kind_name(Kind kind);

// A key's value, type-erased: integers as int64, choices as their name, vec3
// and real lists as vector<double>.
using Value = std::variant<bool, std::int64_t, double, std::string, std::vector<double>,
                           std::vector<std::string>>;

class SectionSpec;

// One declared key. The accessors reach the member of the owning struct
// through a void* to that struct, so parsing, printing and documentation are
// written once, in parameters.cpp, for every section type.
struct Key {
  std::string name;
  Kind kind = Kind::real;
  std::string help;
  bool required = false;
  std::optional<Value> default_value;     // unset when required; unused for sections
  Range range = Range::any();             // real, integer and each element of vec3 / real_list
  std::vector<std::string> choices;       // choice
  std::size_t min_items = 0;              // real_list, string_list, section_list
  std::shared_ptr<const SectionSpec> sub; // section, section_list

  // Command-line extras (cli.hpp).
  char short_name = 0;
  bool positional = false;
  std::string metavar;

  std::function<void(void*, const Value&)> set;
  std::function<Value(const void*)> get;
  std::function<void*(void*)> sub_object;                                  // section
  std::function<const void*(const void*)> sub_object_const;                // section
  std::function<std::size_t(const void*)> list_size;                       // section_list
  std::function<void(void*, std::size_t)> list_resize;                     // section_list
  std::function<void*(void*, std::size_t)> list_element;                   // section_list
  std::function<const void*(const void*, std::size_t)> list_element_const; // section_list
};

// The keys of one section, in declaration order.
class SectionSpec {
public:
  // Checks the declaration (unique name, default inside range and choices)
  // and throws std::logic_error for a programming mistake.
  Key& add(Key key);
  const Key* find(std::string_view name) const;
  const std::deque<Key>& keys() const { return keys_; }
  std::string names() const; // "a, b, c"

private:
  std::deque<Key> keys_; // deque: references stay valid while declaring
};

// Chained settings on a declared key: s.string("output", ...).short_name('o').
class KeyHandle {
public:
  explicit KeyHandle(Key& key) : key_(&key) {}
  KeyHandle& short_name(char c);
  KeyHandle& positional();
  KeyHandle& metavar(std::string name);
  KeyHandle& min_items(std::size_t n);
  const Key& key() const { return *key_; }

private:
  Key* key_;
};

template <class T>
class Section;

// The spec of a struct with `static void declare(fdem::Section<T>&)`, built once.
template <class T>
const std::shared_ptr<const SectionSpec>& spec_of();

template <class T>
class Section {
public:
  explicit Section(SectionSpec& spec) : spec_(&spec) {}

  // Each kind comes in three forms: without a default (the key defaults to the
  // member's value in a value-initialised T, `T{}.*m`), with an explicit
  // default, and with fdem::required (the key must be given).

  KeyHandle real(std::string name, double T::*m, Range range, std::string help) {
    return add_real(std::move(name), m, Value(initial(m)), range, std::move(help));
  }
  KeyHandle real(std::string name, double T::*m, double def, Range range, std::string help) {
    return add_real(std::move(name), m, Value(def), range, std::move(help));
  }
  KeyHandle real(std::string name, double T::*m, Required, Range range, std::string help) {
    return add_real(std::move(name), m, std::nullopt, range, std::move(help));
  }

  template <class I>
  requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) KeyHandle
      integer(std::string name, I T::*m, Range range, std::string help) {
    return add_integer(std::move(name), m, Value(static_cast<std::int64_t>(initial(m))), range,
                       std::move(help));
  }
  template <class I>
  requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) KeyHandle
      integer(std::string name, I T::*m, std::int64_t def, Range range, std::string help) {
    return add_integer(std::move(name), m, Value(def), range, std::move(help));
  }
  template <class I>
  requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) KeyHandle
      integer(std::string name, I T::*m, Required, Range range, std::string help) {
    return add_integer(std::move(name), m, std::nullopt, range, std::move(help));
  }

  KeyHandle boolean(std::string name, bool T::*m, std::string help) {
    return boolean(std::move(name), m, initial(m), std::move(help));
  }
  KeyHandle boolean(std::string name, bool T::*m, bool def, std::string help) {
    Key k = base(std::move(name), Kind::boolean, Value(def), std::move(help));
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<bool>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  KeyHandle string(std::string name, std::string T::*m, std::string help) {
    return add_string(std::move(name), m, Value(initial(m)), std::move(help));
  }
  KeyHandle string(std::string name, std::string T::*m, std::string def, std::string help) {
    return add_string(std::move(name), m, Value(std::move(def)), std::move(help));
  }
  KeyHandle string(std::string name, std::string T::*m, Required, std::string help) {
    return add_string(std::move(name), m, std::nullopt, std::move(help));
  }

  KeyHandle choice(std::string name, std::string T::*m, std::vector<std::string> choices,
                   std::string help) {
    return add_choice(std::move(name), m, Value(initial(m)), std::move(choices), std::move(help));
  }
  KeyHandle choice(std::string name, std::string T::*m, std::string def,
                   std::vector<std::string> choices, std::string help) {
    return add_choice(std::move(name), m, Value(std::move(def)), std::move(choices),
                      std::move(help));
  }
  KeyHandle choice(std::string name, std::string T::*m, Required, std::vector<std::string> choices,
                   std::string help) {
    return add_choice(std::move(name), m, std::nullopt, std::move(choices), std::move(help));
  }
  // A choice stored as an enum: {{"central_difference", Integrator::central_difference}, ...}.
  template <class E>
  requires std::is_enum_v<E> KeyHandle choice(std::string name, E T::*m,
                                              std::vector<std::pair<std::string, E>> choices,
                                              std::string help) {
    return add_enum(std::move(name), m, std::optional<E>(initial(m)), std::move(choices),
                    std::move(help));
  }
  template <class E>
  requires std::is_enum_v<E> KeyHandle choice(std::string name, E T::*m, E def,
                                              std::vector<std::pair<std::string, E>> choices,
                                              std::string help) {
    return add_enum(std::move(name), m, std::optional<E>(def), std::move(choices), std::move(help));
  }
  template <class E>
  requires std::is_enum_v<E> KeyHandle choice(std::string name, E T::*m, Required,
                                              std::vector<std::pair<std::string, E>> choices,
                                              std::string help) {
    return add_enum(std::move(name), m, std::optional<E>(), std::move(choices), std::move(help));
  }

  // Three reals; V is anything with v[0..2] as double (Eigen::Vector3d, std::array<double, 3>).
  template <class V>
  KeyHandle vec3(std::string name, V T::*m, Range range, std::string help) {
    const V v = initial(m);
    return add_vec3(std::move(name), m, Value(std::vector<double>{v[0], v[1], v[2]}), range,
                    std::move(help));
  }
  template <class V>
  KeyHandle vec3(std::string name, V T::*m, std::array<double, 3> def, Range range,
                 std::string help) {
    return add_vec3(std::move(name), m, Value(std::vector<double>(def.begin(), def.end())), range,
                    std::move(help));
  }
  template <class V>
  KeyHandle vec3(std::string name, V T::*m, Required, Range range, std::string help) {
    return add_vec3(std::move(name), m, std::nullopt, range, std::move(help));
  }

  KeyHandle reals(std::string name, std::vector<double> T::*m, Range range, std::string help) {
    return add_reals(std::move(name), m, Value(initial(m)), range, std::move(help));
  }
  KeyHandle reals(std::string name, std::vector<double> T::*m, std::vector<double> def, Range range,
                  std::string help) {
    return add_reals(std::move(name), m, Value(std::move(def)), range, std::move(help));
  }
  KeyHandle reals(std::string name, std::vector<double> T::*m, Required, Range range,
                  std::string help) {
    return add_reals(std::move(name), m, std::nullopt, range, std::move(help));
  }

  KeyHandle strings(std::string name, std::vector<std::string> T::*m, std::string help) {
    return add_strings(std::move(name), m, Value(initial(m)), std::move(help));
  }
  KeyHandle strings(std::string name, std::vector<std::string> T::*m, std::vector<std::string> def,
                    std::string help) {
    return add_strings(std::move(name), m, Value(std::move(def)), std::move(help));
  }
  KeyHandle strings(std::string name, std::vector<std::string> T::*m, Required, std::string help) {
    return add_strings(std::move(name), m, std::nullopt, std::move(help));
  }

  // A nested section; U declares its own keys. Optional: absent means all defaults.
  template <class U>
  KeyHandle section(std::string name, U T::*m, std::string help) {
    return add_section(std::move(name), m, false, std::move(help));
  }
  template <class U>
  KeyHandle section(std::string name, U T::*m, Required, std::string help) {
    return add_section(std::move(name), m, true, std::move(help));
  }

  // A list of sections (`- {name: top, ...}`). Optional: may be absent or
  // empty. Required: present with at least one entry.
  template <class U>
  KeyHandle list(std::string name, std::vector<U> T::*m, std::string help) {
    return add_list(std::move(name), m, false, std::move(help));
  }
  template <class U>
  KeyHandle list(std::string name, std::vector<U> T::*m, Required, std::string help) {
    return add_list(std::move(name), m, true, std::move(help));
  }

private:
  static T& obj(void* o) { return *static_cast<T*>(o); }
  static const T& obj(const void* o) { return *static_cast<const T*>(o); }

  // The member's value in a value-initialised T: a key's default when none is given.
  template <class M>
  static M initial(M T::*m) {
    return T{}.*m;
  }

  static Key base(std::string name, Kind kind, std::optional<Value> def, std::string help) {
    Key k;
    k.name = std::move(name);
    k.kind = kind;
    k.help = std::move(help);
    k.required = !def.has_value();
    k.default_value = std::move(def);
    return k;
  }

  KeyHandle add_real(std::string name, double T::*m, std::optional<Value> def, Range range,
                     std::string help) {
    Key k = base(std::move(name), Kind::real, std::move(def), std::move(help));
    k.range = range;
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<double>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  template <class I>
  KeyHandle add_integer(std::string name, I T::*m, std::optional<Value> def, Range range,
                        std::string help) {
    Key k = base(std::move(name), Kind::integer, std::move(def), std::move(help));
    // Values must also fit the member's type; int64 bounds are beyond every
    // real parameter, so only narrower types tighten the declared range.
    if constexpr (sizeof(I) < sizeof(std::int64_t) || std::is_unsigned_v<I>) {
      const double lo = static_cast<double>(std::numeric_limits<I>::min());
      const double hi = static_cast<double>(std::numeric_limits<I>::max());
      if (range.lo < lo) range.lo = lo, range.lo_open = false;
      if (range.hi > hi) range.hi = hi, range.hi_open = false;
    }
    k.range = range;
    k.set = [m](void* o, const Value& v) { obj(o).*m = static_cast<I>(std::get<std::int64_t>(v)); };
    k.get = [m](const void* o) { return Value(static_cast<std::int64_t>(obj(o).*m)); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  KeyHandle add_string(std::string name, std::string T::*m, std::optional<Value> def,
                       std::string help) {
    Key k = base(std::move(name), Kind::string, std::move(def), std::move(help));
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<std::string>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  KeyHandle add_choice(std::string name, std::string T::*m, std::optional<Value> def,
                       std::vector<std::string> choices, std::string help) {
    Key k = base(std::move(name), Kind::choice, std::move(def), std::move(help));
    k.choices = std::move(choices);
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<std::string>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  template <class E>
  KeyHandle add_enum(std::string name, E T::*m, std::optional<E> def,
                     std::vector<std::pair<std::string, E>> table, std::string help) {
    std::optional<Value> def_value;
    if (def) {
      for (const auto& [label, e] : table)
        if (e == *def) def_value = Value(label);
      if (!def_value)
        throw std::logic_error("parameter '" + name + "': default enum value has no name");
    }
    Key k = base(std::move(name), Kind::choice, std::move(def_value), std::move(help));
    for (const auto& entry : table) k.choices.push_back(entry.first);
    k.set = [m, table](void* o, const Value& v) {
      for (const auto& [label, e] : table)
        if (label == std::get<std::string>(v)) obj(o).*m = e;
    };
    k.get = [m, table](const void* o) {
      for (const auto& [label, e] : table)
        if (e == obj(o).*m) return Value(label);
      return Value(std::string("<invalid>"));
    };
    return KeyHandle(spec_->add(std::move(k)));
  }

  template <class V>
  KeyHandle add_vec3(std::string name, V T::*m, std::optional<Value> def, Range range,
                     std::string help) {
    Key k = base(std::move(name), Kind::vec3, std::move(def), std::move(help));
    k.range = range;
    k.min_items = 3;
    k.set = [m](void* o, const Value& v) {
      const auto& xs = std::get<std::vector<double>>(v);
      for (int i = 0; i < 3; ++i) (obj(o).*m)[i] = xs[static_cast<std::size_t>(i)];
    };
    k.get = [m](const void* o) {
      const V& x = obj(o).*m;
      return Value(std::vector<double>{x[0], x[1], x[2]});
    };
    return KeyHandle(spec_->add(std::move(k)));
  }

  KeyHandle add_reals(std::string name, std::vector<double> T::*m, std::optional<Value> def,
                      Range range, std::string help) {
    Key k = base(std::move(name), Kind::real_list, std::move(def), std::move(help));
    k.range = range;
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<std::vector<double>>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  KeyHandle add_strings(std::string name, std::vector<std::string> T::*m, std::optional<Value> def,
                        std::string help) {
    Key k = base(std::move(name), Kind::string_list, std::move(def), std::move(help));
    k.set = [m](void* o, const Value& v) { obj(o).*m = std::get<std::vector<std::string>>(v); };
    k.get = [m](const void* o) { return Value(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  template <class U>
  KeyHandle add_section(std::string name, U T::*m, bool is_required, std::string help) {
    Key k = base(std::move(name), Kind::section, std::nullopt, std::move(help));
    k.required = is_required;
    k.sub = spec_of<U>();
    k.sub_object = [m](void* o) -> void* { return &(obj(o).*m); };
    k.sub_object_const = [m](const void* o) -> const void* { return &(obj(o).*m); };
    return KeyHandle(spec_->add(std::move(k)));
  }

  template <class U>
  KeyHandle add_list(std::string name, std::vector<U> T::*m, bool is_required, std::string help) {
    Key k = base(std::move(name), Kind::section_list, std::nullopt, std::move(help));
    k.required = is_required;
    k.min_items = is_required ? 1 : 0;
    k.sub = spec_of<U>();
    k.list_size = [m](const void* o) { return (obj(o).*m).size(); };
    k.list_resize = [m](void* o, std::size_t n) { (obj(o).*m).resize(n); };
    k.list_element = [m](void* o, std::size_t i) -> void* { return &(obj(o).*m)[i]; };
    k.list_element_const = [m](const void* o, std::size_t i) -> const void* {
      return &(obj(o).*m)[i];
    };
    return KeyHandle(spec_->add(std::move(k)));
  }

  SectionSpec* spec_;
};

template <class T>
const std::shared_ptr<const SectionSpec>& spec_of() {
  static const std::shared_ptr<const SectionSpec> spec = [] {
    auto s = std::make_shared<SectionSpec>();
    Section<T> builder(*s);
    T::declare(builder);
    return std::shared_ptr<const SectionSpec>(std::move(s));
  }();
  return spec;
}

// The type-erased work behind the templates below; also the building blocks
// of cli.hpp.
namespace detail {
void fill_defaults(const SectionSpec& spec, void* obj);
void parse_text(const SectionSpec& spec, void* obj, std::string_view yaml,
                const std::string& origin, const std::vector<std::string>& overrides);
std::string to_yaml(const SectionSpec& spec, const void* obj);
std::vector<std::string> echo_lines(const SectionSpec& spec, const void* obj);
std::string reference_markdown(const SectionSpec& spec, std::string_view title);

// Parses the text of one value of a scalar kind (real, integer, boolean,
// string, choice) and checks its range. On failure returns the message,
// naming the value as `display`: "<display>: expected a real number, got
// 'abc'" or "<display> = -1 is out of range (0, inf)".
std::optional<std::string> parse_scalar(const Key& key, Kind kind, std::string_view text,
                                        const std::string& display, Value& out);
// The text form of a value, as it reads back (reals round-trip exactly).
std::string format_value(const Key& key, const Value& value);
std::string format_real(double v);
// The candidate closest to `name` if it is a plausible typo, else "".
std::string closest_match(std::string_view name, const std::vector<std::string>& candidates);
} // namespace detail

// A struct with every key at its declared default (required keys left as the
// struct's own initial values).
template <class T>
T defaults() {
  T t{};
  detail::fill_defaults(*spec_of<T>(), &t);
  return t;
}

// Parses YAML text (origin names it in messages: a file name, "results.h5:/config").
template <class T>
T parse_case_text(std::string_view yaml, const std::string& origin,
                  const std::vector<std::string>& overrides = {}) {
  T t{};
  detail::parse_text(*spec_of<T>(), &t, yaml, origin, overrides);
  return t;
}

// Reads and parses a case file; `overrides` are "path=value" as given to --set.
template <class T>
T parse_case_file(const std::filesystem::path& file,
                  const std::vector<std::string>& overrides = {});

// Every key of `t`, defaults filled, as YAML in declaration order; parsing it
// gives back the same values.
template <class T>
std::string to_yaml(const T& t) {
  return detail::to_yaml(*spec_of<T>(), &t);
}

// "time.end_time = 0.001", one line per key, for the start of a run.
template <class T>
std::vector<std::string> echo_lines(const T& t) {
  return detail::echo_lines(*spec_of<T>(), &t);
}

// A markdown reference of every key: kind, default, allowed values, help.
template <class T>
std::string reference_markdown(std::string_view title) {
  return detail::reference_markdown(*spec_of<T>(), title);
}

namespace detail {
std::string read_case_file(const std::filesystem::path& file);
}

template <class T>
T parse_case_file(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return parse_case_text<T>(detail::read_case_file(file), file.string(), overrides);
}

} // namespace fdem
