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

}  // namespace xystage_control::identification
