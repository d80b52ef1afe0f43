#include "command_line.h"

#include <cmath>
#include <cstdio>
#include <optional>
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

namespace {

/// `convert` (std::stod / std::stoi) of the whole of `text`, or nothing (a partial, failed or out-of-range parse).
template <class T, class Convert>
std::optional<T> parseWhole(const std::string& text, Convert convert) {
  std::size_t used = 0;
  try {
    const T v = convert(text, &used);
    if (used > 0 && used == text.size()) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace

double CommandLine::number() {
  const std::string flag = current();
  const std::string text = value();
  const auto d = parseWhole<double>(text, [](const std::string& t, std::size_t* n) { return std::stod(t, n); });
  if (!d || !std::isfinite(*d)) throw std::invalid_argument(flag + " needs a number, not '" + text + "'");
  return *d;
}

int CommandLine::integer() {
  const std::string flag = current();
  const std::string text = value();
  const auto n = parseWhole<int>(text, [](const std::string& t, std::size_t* used) { return std::stoi(t, used); });
  if (!n) throw std::invalid_argument(flag + " needs a whole number, not '" + text + "'");
  return *n;
}

int runTool(const Tool& tool, int argc, char** argv) {
  const auto usage = [&](const std::string& why) {
    std::fprintf(stderr, "%s: %s\n%s", tool.name, why.c_str(), tool.usage);
    return 2;
  };
  CommandLine args(argc, argv);
  try {
    while (args.next()) {
      if (args.isHelp()) {
        std::fputs(tool.usage, stdout);
        return 0;
      }
      if (!tool.take(args)) return usage("unknown argument '" + args.current() + "'");
    }
  } catch (const std::invalid_argument& e) {
    return usage(e.what());
  }
  const std::string missing = tool.missing();
  if (!missing.empty()) return usage(missing);
  try {
    return tool.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool.name, e.what());
    return 3;
  }
}

}  // namespace xystage_control::identification
