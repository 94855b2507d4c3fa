#pragma once
// Command lines declared like case-file sections (parameters.hpp): a program's
// options are a struct with `static void declare(fdem::Section<T>&)`, so each
// option has a kind, a default or `fdem::required`, a range and help text, and
// `--help` is generated from the same declaration.
//
//   struct CookOptions {
//     std::string shell, output;
//     double radius_mean = 0, radius_spread = 0;
//     double volume_fraction = 0.62;
//     std::int64_t seed = 0;
//     static void declare(fdem::Section<CookOptions>& s) {
//       s.string("shell", &CookOptions::shell, fdem::required, "closed shell (STL/OBJ/OFF)")
//           .metavar("file");
//       s.real("radius_mean", &CookOptions::radius_mean, fdem::required,
//              fdem::Range::positive(), "mean sphere radius [m]");
//       s.real("volume_fraction", &CookOptions::volume_fraction,   // default 0.62
//              fdem::Range::closed(0.05, 0.64), "target bulk volume fraction");
//       s.string("output", &CookOptions::output, fdem::required, "packing file (.h5)")
//           .short_name('o');
//       ...
//     }
//   };
//   int main(int argc, char** argv) {
//     return fdem::run_main("cooker", argc, argv, [](int ac, char** av) {
//       CookOptions opt;
//       fdem::CommandLine cli("cooker", "fill a closed shell with bonded spheres");
//       cli.options(opt);
//       if (!cli.parse(ac, av)) return 0; // --help or --version was printed
//       for (auto& line : cli.echo()) fdem::log::info(line);
//       return fdem::cook(opt);
//     });
//   }
//
// Subcommands (`solver run case.yaml -o out/`): bind one struct per command
// with cli.command("run", "run a case", run_options) and read cli.command()
// after parse. A key declared .positional() takes the next bare argument, in
// declaration order; a positional list of strings takes all remaining ones.
//
// Syntax accepted:
// - `--name value` and `--name=value`; `-o value`, `-ovalue` for a key with
//   .short_name('o'). Key names use '_' or '-' interchangeably: a key declared
//   "radius_mean" is the option --radius-mean (also accepted: --radius_mean).
// - Booleans are flags: `--json` sets true; `--json=false` and `--no-json` set
//   false. A flag never consumes the next argument.
// - vec3 and real lists: comma-separated, `--gravity 0,0,-9.81`.
// - String lists are repeatable: each `--set a=b` adds one entry (no comma
//   splitting, so values may contain commas).
// - Any other option given twice is an error; `--` ends the options.
// - `-h`/`--help` (anywhere before `--`) prints the help, `--version` the
//   version; parse() then returns false and the caller exits 0.
// Sections and lists of sections cannot be options (std::logic_error at bind).

#include "shared/config/parameters.hpp"

#include <iosfwd>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace fdem {

class CommandLine {
public:
  CommandLine(std::string program, std::string summary);

  // The options of a program without subcommands; fills `target` with the
  // declared defaults now and with the parsed values in parse().
  template <class T>
  void options(T& target) {
    bind("", summary_, spec_of<T>(), &target);
  }

  // One subcommand (`solver run`), its options bound to `target`.
  template <class T>
  void command(std::string name, std::string summary, T& target) {
    bind(std::move(name), std::move(summary), spec_of<T>(), &target);
  }

  // Parses argv[1..argc). Returns false when --help or --version was printed
  // to `out` (the caller then exits 0); throws InputError on bad usage.
  bool parse(int argc, const char* const* argv, std::ostream& out);
  bool parse(int argc, const char* const* argv);
  // The arguments without the program name.
  bool parse(const std::vector<std::string>& args, std::ostream& out);

  // The chosen subcommand ("" for a program without subcommands).
  const std::string& command() const { return chosen_; }
  // Whether an option (key name, '_' or '-') was given, rather than defaulted.
  bool given(std::string_view name) const;

  // The program's help: its options, or the list of its subcommands.
  std::string help() const;
  // The help of one subcommand.
  std::string help(std::string_view command) const;

  // The resolved options of the chosen command, one per line, as they would
  // be typed ("--radius-mean 0.001", "--json", "--no-json", "<case> a.yaml");
  // repeatable options print one line per entry, none when empty.
  std::vector<std::string> echo() const;
  // MFEM's PrintOptions layout: "Options used:" then the echo lines, indented.
  void print_options(std::ostream& out) const;

private:
  struct Command {
    std::string name, summary;
    std::shared_ptr<const SectionSpec> spec;
    void* target;
  };
  void bind(std::string name, std::string summary, std::shared_ptr<const SectionSpec> spec,
            void* target);
  const Command* find_command(std::string_view name) const;
  bool parse_options(const Command& cmd, const std::vector<std::string>& args, std::ostream& out);
  std::string command_help(const Command& cmd) const;
  std::string invocation(const Command& cmd) const; // "cooker" or "solver run"

  std::string program_, summary_;
  std::deque<Command> commands_; // deque: chosen_cmd_ stays valid
  std::string chosen_;
  const Command* chosen_cmd_ = nullptr;
  std::set<std::string> given_;
};

// The option name of a key: '_' becomes '-'.
std::string option_name(const Key& key);

} // namespace fdem
