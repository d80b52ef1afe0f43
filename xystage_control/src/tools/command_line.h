// The arguments of the ROS-free identification tools (xystage_identify_fit, xystage_identify_hysteresis,
// xystage_tune), read one at a time: one loop and one wording for a missing or malformed value in every tool.
//   CommandLine args(argc, argv);
//   while (args.next()) {
//     if (args.is("--out")) out = args.value();
//     else if (args.is("--plays")) plays = args.integer();
//     else if (args.isPositional()) where = args.current();
//     else throw std::invalid_argument("unknown argument '" + args.current() + "'");
//   }
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace xystage_control::identification {

class CommandLine {
 public:
  CommandLine(int argc, char** argv);

  /// Moves to the next argument; false after the last.
  bool next();
  const std::string& current() const { return args_.at(index_); }
  bool is(const char* flag) const { return current() == flag; }
  bool isHelp() const { return is("--help") || is("-h"); }
  /// Not a flag: does not start with '-'.
  bool isPositional() const { return !current().empty() && current()[0] != '-'; }

  /// The argument after the current flag (consumed). Throws std::invalid_argument "<flag> needs a value".
  std::string value();
  /// value() as a finite number. Throws std::invalid_argument "<flag> needs a number, not '<text>'".
  double number();
  /// value() as a whole number. Throws std::invalid_argument "<flag> needs a whole number, not '<text>'".
  int integer();

 private:
  std::vector<std::string> args_;
  std::size_t index_ = 0;
  bool started_ = false;
};

/// One tool's main around its own work, the same in every tool: --help prints the usage (exit 0); an argument
/// `take` does not know or throws on, or what `missing` reports, prints "<name>: <why>" and the usage on stderr
/// (exit 2); an exception from `run` prints "<name>: <what>" on stderr (exit 3); otherwise `run`'s exit code.
struct Tool {
  const char* name;
  const char* usage;
  /// Takes the current argument (and its value, from `args`); false: not one of the tool's.
  std::function<bool(CommandLine& args)> take;
  /// "" when the arguments are complete, else what is missing ("--run-x, --run-y and --out are required").
  std::function<std::string()> missing;
  std::function<int()> run;
};
int runTool(const Tool& tool, int argc, char** argv);

}  // namespace xystage_control::identification
