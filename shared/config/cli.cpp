#include "shared/config/cli.hpp"

#include "shared/util/error.hpp"
#include "shared/util/version.hpp"

#include <algorithm>
#include <cctype>
#include <iostream>
#include <map>
#include <sstream>

namespace fdem {

std::string option_name(const Key& key) {
  std::string n = key.name;
  std::replace(n.begin(), n.end(), '_', '-');
  return n;
}

namespace {

std::string normalized(std::string_view name) {
  std::string n(name);
  std::replace(n.begin(), n.end(), '_', '-');
  return n;
}

bool is_value_list(Kind k) {
  return k == Kind::vec3 || k == Kind::real_list;
}

// "-1", "-.5", "-inf": a bare argument, not an option.
bool looks_like_number(std::string_view a) {
  return a.size() >= 2 && a[0] == '-' &&
         (std::isdigit(static_cast<unsigned char>(a[1])) || a[1] == '.' || a.substr(1) == "inf");
}

std::string metavar(const Key& k) {
  if (!k.metavar.empty()) return "<" + k.metavar + ">";
  switch (k.kind) {
  case Kind::real:
    return "<real>";
  case Kind::integer:
    return "<int>";
  case Kind::string:
  case Kind::string_list:
    return "<string>";
  case Kind::choice: {
    std::string s;
    for (const auto& c : k.choices) s += (s.empty() ? "" : "|") + c;
    return "<" + s + ">";
  }
  case Kind::vec3:
    return "<x,y,z>";
  case Kind::real_list:
    return "<real,...>";
  default:
    return "";
  }
}

std::string positional_name(const Key& k) {
  return "<" + (k.metavar.empty() ? option_name(k) : k.metavar) + ">";
}

// How a key appears in messages: "option --radius-mean" or "argument <case>".
std::string display(const Key& k) {
  return k.positional ? "argument " + positional_name(k) : "option --" + option_name(k);
}

std::string shell_quote(const std::string& s) {
  const bool plain = !s.empty() && std::none_of(s.begin(), s.end(), [](char c) {
    return std::isspace(static_cast<unsigned char>(c)) || c == '\'' || c == '"';
  });
  return plain ? s : "'" + s + "'";
}

std::vector<std::string> split_commas(std::string_view text) {
  if (text.size() >= 2 && text.front() == '[' && text.back() == ']')
    text = text.substr(1, text.size() - 2);
  std::vector<std::string> out;
  if (text.find_first_not_of(" \t") == std::string_view::npos) return out;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    out.emplace_back(text.substr(start, comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// The help text's "required; range (0, inf)" / "default 0.6; range ..." line.
std::string attributes(const Key& k) {
  std::vector<std::string> parts;
  if (k.required)
    parts.emplace_back("required");
  else if (k.kind == Kind::boolean)
    parts.emplace_back(std::get<bool>(*k.default_value)
                           ? "flag, default on (--no-" + option_name(k) + " turns it off)"
                           : "flag");
  else if (k.kind == Kind::string_list)
    parts.emplace_back("repeatable");
  else if (k.default_value) {
    const std::string d = detail::format_value(k, *k.default_value);
    parts.push_back("default " + (d.empty() ? std::string("\"\"") : d));
  }
  if ((k.kind == Kind::real || k.kind == Kind::integer || is_value_list(k.kind)) &&
      !k.range.unbounded())
    parts.push_back((is_value_list(k.kind) ? "each in " : "range ") + k.range.str());
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "; ") + p;
  return out;
}

void option_row(std::ostringstream& os, const std::string& left, const std::string& help,
                const std::string& attrs) {
  constexpr std::size_t column = 30;
  os << "  " << left;
  const std::string indent(column + 2, ' ');
  if (left.size() + 2 > column)
    os << "\n" << indent;
  else
    os << std::string(column - left.size(), ' ');
  os << help << "\n";
  if (!attrs.empty()) os << indent << attrs << "\n";
}

} // namespace

CommandLine::CommandLine(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void CommandLine::bind(std::string name, std::string summary,
                       std::shared_ptr<const SectionSpec> spec, void* target) {
  const bool unnamed = name.empty();
  for (const Command& c : commands_)
    if (c.name.empty() != unnamed || c.name == name)
      throw std::logic_error(program_ +
                             ": mixing options() and command(), or a command bound twice");
  std::vector<char> shorts;
  bool after_optional_positional = false;
  for (const Key& k : spec->keys()) {
    if (k.kind == Kind::section || k.kind == Kind::section_list)
      throw std::logic_error("option '" + k.name + "': sections cannot be command-line options");
    if (k.short_name) {
      if (std::find(shorts.begin(), shorts.end(), k.short_name) != shorts.end() ||
          k.short_name == 'h')
        throw std::logic_error("option '" + k.name + "': short name used twice");
      shorts.push_back(k.short_name);
    }
    if (k.positional) {
      if (after_optional_positional && k.required)
        throw std::logic_error("argument '" + k.name + "': required after an optional one");
      after_optional_positional |= !k.required;
    }
  }
  detail::fill_defaults(*spec, target);
  commands_.push_back({std::move(name), std::move(summary), std::move(spec), target});
}

const CommandLine::Command* CommandLine::find_command(std::string_view name) const {
  for (const Command& c : commands_)
    if (c.name == name) return &c;
  return nullptr;
}

bool CommandLine::parse(int argc, const char* const* argv) {
  return parse(argc, argv, std::cout);
}

bool CommandLine::parse(int argc, const char* const* argv, std::ostream& out) {
  std::vector<std::string> args;
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  return parse(args, out);
}

bool CommandLine::parse(const std::vector<std::string>& args, std::ostream& out) {
  if (commands_.empty()) throw std::logic_error(program_ + ": no options bound");
  given_.clear();
  if (commands_.front().name.empty()) {
    chosen_.clear();
    chosen_cmd_ = &commands_.front();
    return parse_options(commands_.front(), args, out);
  }
  std::string names;
  std::vector<std::string> candidates;
  for (const Command& c : commands_) {
    names += (names.empty() ? "" : ", ") + c.name;
    candidates.push_back(c.name);
  }
  if (args.empty())
    throw_input("missing command: ", program_, " takes one of ", names, " (see ", program_,
                " --help)");
  if (args[0] == "-h" || args[0] == "--help") {
    out << help();
    return false;
  }
  if (args[0] == "--version") {
    out << program_ << " " << version() << "\n";
    return false;
  }
  const Command* cmd = find_command(args[0]);
  if (!cmd) {
    const std::string guess = detail::closest_match(args[0], candidates);
    throw_input("unknown command '", args[0], "'",
                guess.empty() ? std::string() : " (did you mean " + guess + "?)",
                "; commands: ", names);
  }
  chosen_ = cmd->name;
  chosen_cmd_ = cmd;
  return parse_options(*cmd, std::vector<std::string>(args.begin() + 1, args.end()), out);
}

bool CommandLine::parse_options(const Command& cmd, const std::vector<std::string>& args,
                                std::ostream& out) {
  const SectionSpec& spec = *cmd.spec;
  const std::string see = " (see " + invocation(cmd) + " --help)";
  std::vector<const Key*> positionals;
  std::vector<std::string> option_names;
  for (const Key& k : spec.keys()) {
    if (k.positional)
      positionals.push_back(&k);
    else
      option_names.push_back("--" + option_name(k));
  }

  std::map<const Key*, std::vector<std::string>> raw;
  auto record = [&](const Key* k, std::string value) {
    auto& values = raw[k];
    if (!values.empty() && k->kind != Kind::string_list)
      throw_input(display(*k), " given more than once");
    values.push_back(std::move(value));
  };

  // Help wins wherever it stands, even after a mistake on the same line.
  for (const std::string& a : args) {
    if (a == "--") break;
    if (a == "-h" || a == "--help") {
      out << command_help(cmd);
      return false;
    }
    if (a == "--version") {
      out << program_ << " " << version() << "\n";
      return false;
    }
  }

  std::vector<std::string> bare;
  bool options_done = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (options_done || a.size() < 2 || a[0] != '-' || looks_like_number(a)) {
      bare.push_back(a);
      continue;
    }
    if (a == "--") {
      options_done = true;
      continue;
    }
    const Key* key = nullptr;
    std::string shown;
    std::optional<std::string> value;
    if (a[1] == '-') {
      const std::size_t eq = a.find('=');
      const std::string name = normalized(a.substr(2, eq == std::string::npos ? eq : eq - 2));
      if (eq != std::string::npos) value = a.substr(eq + 1);
      for (const Key& k : spec.keys())
        if (!k.positional && option_name(k) == name) key = &k;
      if (!key && name.rfind("no-", 0) == 0 && !value) {
        for (const Key& k : spec.keys())
          if (!k.positional && k.kind == Kind::boolean && option_name(k) == name.substr(3)) {
            key = &k;
            value = "false";
          }
      }
      if (!key) {
        const std::string guess = detail::closest_match("--" + name, option_names);
        if (!guess.empty()) throw_input("unknown option --", name, " (did you mean ", guess, "?)");
        throw_input("unknown option --", name, see);
      }
      shown = "--" + option_name(*key);
    } else {
      for (const Key& k : spec.keys())
        if (!k.positional && k.short_name == a[1]) key = &k;
      if (!key) throw_input("unknown option -", a[1], see);
      if (a.size() > 2) value = a.substr(a[2] == '=' ? 3 : 2);
      shown = std::string("-") + a[1];
    }
    if (key->kind == Kind::boolean) {
      record(key, value.value_or("true"));
      continue;
    }
    if (!value) {
      if (i + 1 >= args.size()) throw_input("option ", shown, " needs a value ", metavar(*key));
      value = args[++i];
    }
    record(key, *value);
  }

  std::size_t next_positional = 0;
  for (const std::string& b : bare) {
    if (next_positional >= positionals.size()) {
      if (positionals.empty())
        throw_input("unexpected argument '", b, "': ", invocation(cmd),
                    " takes no positional arguments", see);
      throw_input("unexpected argument '", b, "'", see);
    }
    const Key* k = positionals[next_positional];
    record(k, b);
    if (k->kind != Kind::string_list) ++next_positional;
  }

  for (const Key& k : spec.keys()) {
    auto it = raw.find(&k);
    if (it == raw.end()) {
      if (k.required) {
        if (k.positional)
          throw_input(
              "missing required argument ", positional_name(k), " (usage: ", invocation(cmd), " ",
              [&] {
                std::string u;
                for (const Key* p : positionals) u += positional_name(*p) + " ";
                return u;
              }(),
              "[options])");
        throw_input("missing required option --", option_name(k), see);
      }
      k.set(cmd.target, *k.default_value);
      continue;
    }
    given_.insert(k.name);
    const auto& values = it->second;
    Value v;
    const std::string name = display(k);
    if (k.kind == Kind::string_list) {
      k.set(cmd.target, Value(values));
    } else if (is_value_list(k.kind)) {
      const std::vector<std::string> items = split_commas(values[0]);
      if (k.kind == Kind::vec3 && items.size() != 3)
        throw_input(name, ": expected 3 real numbers separated by commas, got '", values[0], "'");
      if (items.size() < k.min_items)
        throw_input(name, ": needs at least ", k.min_items, " values, got '", values[0], "'");
      std::vector<double> xs;
      for (const std::string& item : items) {
        if (auto msg = detail::parse_scalar(k, Kind::real, item, name, v)) throw_input(*msg);
        xs.push_back(std::get<double>(v));
      }
      k.set(cmd.target, Value(std::move(xs)));
    } else {
      if (auto msg = detail::parse_scalar(k, k.kind, values[0], name, v)) throw_input(*msg);
      k.set(cmd.target, v);
    }
  }
  return true;
}

bool CommandLine::given(std::string_view name) const {
  const std::string n = normalized(name);
  return std::any_of(given_.begin(), given_.end(),
                     [&](const std::string& g) { return normalized(g) == n; });
}

std::string CommandLine::invocation(const Command& cmd) const {
  return cmd.name.empty() ? program_ : program_ + " " + cmd.name;
}

std::string CommandLine::help() const {
  if (commands_.empty()) return "usage: " + program_ + "\n";
  if (commands_.front().name.empty()) return command_help(commands_.front());
  std::ostringstream os;
  os << "usage: " << program_ << " <command> [options]\n\n" << summary_ << "\n\ncommands:\n";
  for (const Command& c : commands_) option_row(os, c.name, c.summary, "");
  os << "\nRun '" << program_ << " <command> --help' for the options of a command.\n";
  return os.str();
}

std::string CommandLine::help(std::string_view command) const {
  const Command* c = find_command(command);
  if (!c) throw std::logic_error(program_ + ": no command '" + std::string(command) + "'");
  return command_help(*c);
}

std::string CommandLine::command_help(const Command& cmd) const {
  const SectionSpec& spec = *cmd.spec;
  std::ostringstream os;
  os << "usage: " << invocation(cmd);
  bool has_optional = false;
  for (const Key& k : spec.keys()) {
    if (k.positional) {
      const std::string p = positional_name(k) + (k.kind == Kind::string_list ? "..." : "");
      os << " " << (k.required ? p : "[" + p + "]");
    } else if (k.required) {
      os << " " << (k.short_name ? std::string("-") + k.short_name : "--" + option_name(k)) << " "
         << metavar(k);
    } else {
      has_optional = true;
    }
  }
  os << (has_optional ? " [options]" : "") << "\n\n" << cmd.summary << "\n";

  bool any_positional = false;
  for (const Key& k : spec.keys())
    if (k.positional) {
      if (!any_positional) os << "\narguments:\n";
      any_positional = true;
      option_row(os, positional_name(k), k.help, k.required ? "" : attributes(k));
    }
  os << "\noptions:\n";
  for (const Key& k : spec.keys()) {
    if (k.positional) continue;
    std::string left = k.short_name ? std::string("-") + k.short_name + ", " : "    ";
    left += "--" + option_name(k);
    if (k.kind != Kind::boolean) left += " " + metavar(k);
    option_row(os, left, k.help, attributes(k));
  }
  option_row(os, "-h, --help", "show this help and exit", "");
  option_row(os, "    --version", "show the version and exit", "");
  return os.str();
}

std::vector<std::string> CommandLine::echo() const {
  std::vector<std::string> lines;
  if (!chosen_cmd_) return lines;
  const Command& cmd = *chosen_cmd_;
  for (const Key& k : cmd.spec->keys()) {
    const Value v = k.get(cmd.target);
    if (k.positional) {
      if (k.kind == Kind::string_list)
        for (const auto& s : std::get<std::vector<std::string>>(v))
          lines.push_back(positional_name(k) + " " + shell_quote(s));
      else
        lines.push_back(positional_name(k) + " " + shell_quote(detail::format_value(k, v)));
      continue;
    }
    const std::string flag = "--" + option_name(k);
    switch (k.kind) {
    case Kind::boolean:
      lines.push_back(std::get<bool>(v) ? flag : "--no-" + option_name(k));
      break;
    case Kind::string_list:
      for (const auto& s : std::get<std::vector<std::string>>(v))
        lines.push_back(flag + " " + shell_quote(s));
      break;
    case Kind::vec3:
    case Kind::real_list: {
      std::string joined;
      for (double x : std::get<std::vector<double>>(v))
        joined += (joined.empty() ? "" : ",") + detail::format_real(x);
      lines.push_back(flag + " " + (joined.empty() ? std::string("''") : joined));
      break;
    }
    default:
      lines.push_back(flag + " " + shell_quote(detail::format_value(k, v)));
      break;
    }
  }
  return lines;
}

void CommandLine::print_options(std::ostream& out) const {
  out << "Options used:\n";
  for (const auto& line : echo()) out << "   " << line << "\n";
}

} // namespace fdem
