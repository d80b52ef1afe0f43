#include "xystage_control/identification/command_line.h"

#include <cmath>
#include <stdexcept>

namespace xystage_control::identification {

CommandLine::CommandLine(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) args_.emplace_back(argv[i]);
}

bool CommandLine::next() {
  if (started_) ++index_;
  started_ = true;
  return index_ < args_.size();
}

std::string CommandLine::value() {
  if (index_ + 1 >= args_.size()) throw std::invalid_argument(current() + " needs a value");
  return args_[++index_];
}

double CommandLine::number() {
  const std::string flag = current();
  const std::string text = value();
  std::size_t used = 0;
  double d = 0.0;
  try {
    d = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(d))
    throw std::invalid_argument(flag + " needs a number, not '" + text + "'");
  return d;
}

int CommandLine::integer() {
  const std::string flag = current();
  const std::string text = value();
  std::size_t used = 0;
  int n = 0;
  try {
    n = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw std::invalid_argument(flag + " needs a whole number, not '" + text + "'");
  return n;
}

}  // namespace xystage_control::identification
