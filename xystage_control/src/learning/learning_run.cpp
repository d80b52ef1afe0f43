// The iterations of one goal (LearningRun: best pass, rollback, stop), addCorrection and learningKey (learning.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "xystage_control/learning/learning.h"

namespace xystage_control::learning {

namespace {

const char* axisName(int a) {
  return a == 0 ? "X" : "Y";
}

std::string format(const char* f, double a, double b = 0.0, double c = 0.0) {
  char text[200];
  std::snprintf(text, sizeof text, f, a, b, c);
  return text;
}

}  // namespace

LearningRun::LearningRun(std::array<std::optional<AxisLearningFilter>, 2> filters, std::size_t samples,
                         const LearningOptions& options, const std::array<std::vector<double>, 2>* initial)
    : filters_(std::move(filters)), samples_(samples), options_(options), alpha_(options.learning_gain) {
  options.validate();
  if (!filters_[0] && !filters_[1]) throw std::invalid_argument("LearningRun: no moving axis");
  if (samples == 0) throw std::invalid_argument("LearningRun: the trajectory proper is empty");
  for (int a = 0; a < 2; ++a) {
    if (!filters_[a]) continue;
    next_[a].assign(samples, 0.0);
    if (initial != nullptr && !(*initial)[a].empty()) {
      if ((*initial)[a].size() != samples) {
        throw std::invalid_argument(std::string("LearningRun: initial correction of axis ") + axisName(a) + " has " +
                                    std::to_string((*initial)[a].size()) + " samples, the trajectory proper " +
                                    std::to_string(samples));
      }
      next_[a] = (*initial)[a];
    }
  }
  best_ = next_;
}

const std::array<std::vector<double>, 2>& LearningRun::nextCorrection() const {
  return next_;
}
bool LearningRun::finished() const {
  return finished_;
}
std::string LearningRun::status() const {
  return status_;
}
const std::vector<PassRecord>& LearningRun::history() const {
  return history_;
}
const std::array<std::vector<double>, 2>& LearningRun::bestCorrection() const {
  return best_;
}

void LearningRun::computeNext(const std::array<std::vector<double>, 2>& correction,
                              const std::array<std::vector<double>, 2>& error) {
  for (int a = 0; a < 2; ++a) {
    if (!filters_[a]) continue;
    next_[a] = filters_[a]->update(correction[a], error[a], alpha_);
    for (double& v : next_[a]) v = std::clamp(v, -options_.max_correction, options_.max_correction);
  }
  played_alpha_ = alpha_;
}

void LearningRun::addPass(const std::array<std::vector<double>, 2>& error, std::size_t window_first,
                          std::size_t window_last) {
  if (finished_) throw std::logic_error("LearningRun::addPass: the run is finished (" + status_ + ")");
  if (window_first >= window_last || window_last > samples_) {
    throw std::invalid_argument("LearningRun::addPass: window [" + std::to_string(window_first) + ", " +
                                std::to_string(window_last) + ") not inside the " + std::to_string(samples_) +
                                " samples of the trajectory proper");
  }
  PassRecord r;
  r.pass = static_cast<int>(history_.size()) + 1;
  r.learning_gain = played_alpha_;
  double total = 0.0;
  for (int a = 0; a < 2; ++a) {
    if (!filters_[a]) continue;
    if (error[a].size() != samples_) {
      throw std::invalid_argument(std::string("LearningRun::addPass: error of axis ") + axisName(a) + " has " +
                                  std::to_string(error[a].size()) + " samples, the trajectory proper " +
                                  std::to_string(samples_));
    }
    double sum = 0.0, peak = 0.0;
    for (std::size_t k = window_first; k < window_last; ++k) {
      sum += error[a][k] * error[a][k];
      peak = std::max(peak, std::abs(error[a][k]));
    }
    r.rms_error[a] = std::sqrt(sum / double(window_last - window_first));
    r.max_error[a] = peak;
    total += r.rms_error[a] * r.rms_error[a];
  }
  total = std::sqrt(total);
  if (!std::isfinite(total)) throw std::invalid_argument("LearningRun::addPass: the error is not finite");

  // The correction the next update starts from, and the error it gave.
  const std::array<std::vector<double>, 2>* base_correction = &next_;
  const std::array<std::vector<double>, 2>* base_error = &error;
  std::array<std::vector<double>, 2> played = next_;
  if (!have_best_) {
    have_best_ = true;
    best_ = next_;
    best_error_ = error;
    best_rms_ = total;
    status_ = "pass 1 played";
  } else if (total > best_rms_ * (1.0 + options_.rollback_growth)) {
    // Its error grew: start again from the best correction with half the step.
    r.rolled_back = true;
    ++stalls_;
    ++rollbacks_in_row_;
    status_ = "rolled back pass " + std::to_string(r.pass) + format(" (%+.0f %%)", 100.0 * (total / best_rms_ - 1.0));
    alpha_ *= 0.5;
    base_correction = &best_;
    base_error = &best_error_;
  } else {
    rollbacks_in_row_ = 0;
    const double improvement = (best_rms_ - total) / best_rms_;
    if (improvement < options_.stop_improvement) {
      ++stalls_;
    } else {
      stalls_ = 0;
    }
    if (total < best_rms_) {
      best_ = played;
      best_error_ = error;
      best_rms_ = total;
    }
    status_ = "pass " + std::to_string(r.pass) + " played";
  }
  history_.push_back(r);

  int best_pass = 0;
  {
    double b = HUGE_VAL;
    for (const PassRecord& p : history_) {
      const double t = std::hypot(p.rms_error[0], p.rms_error[1]);
      if (!p.rolled_back && t < b) b = t, best_pass = p.pass;
    }
  }
  if (stalls_ >= options_.patience) {
    finished_ = true;
    status_ = "converged: error stopped falling after pass " + std::to_string(r.pass) + " (best pass " +
              std::to_string(best_pass) + format(", RMS %.3g nm)", best_rms_ * 1e9);
  } else if (r.pass >= options_.max_passes) {
    finished_ = true;
    status_ = "max_passes reached (" + std::to_string(r.pass) + "; best pass " + std::to_string(best_pass) +
              format(", RMS %.3g nm)", best_rms_ * 1e9);
  } else if (rollbacks_in_row_ >= 4) {
    finished_ = true;
    status_ = "stopped: 4 rollbacks in a row (learning_gain down to " + format("%.3g)", alpha_) + "; best pass " +
              std::to_string(best_pass);
  }
  if (finished_) {
    next_ = best_;
    return;
  }
  const std::array<std::vector<double>, 2> c = *base_correction, e = *base_error;
  computeNext(c, e);
}

std::size_t LearningRun::limitToRange(const PreparedTrajectory& move, double output_min, double output_max) {
  std::size_t clipped = 0;
  for (int a = 0; a < 2; ++a) {
    if (!filters_[a] || !move.moving[a]) continue;
    if (move.feedforward[a].size() != next_[a].size()) {
      throw std::invalid_argument(std::string("LearningRun::limitToRange: the move's axis ") + axisName(a) + " has " +
                                  std::to_string(move.feedforward[a].size()) + " samples, the correction " +
                                  std::to_string(next_[a].size()));
    }
    for (std::size_t k = 0; k < next_[a].size(); ++k) {
      const double ff = move.feedforward[a][k];
      const double v = std::clamp(next_[a][k], output_min - ff, output_max - ff);
      if (v != next_[a][k]) ++clipped, next_[a][k] = v;
    }
  }
  return clipped;
}

void addCorrection(PreparedTrajectory& move, const std::array<std::vector<double>, 2>& correction, double output_min,
                   double output_max) {
  // Check everything first: the move is left as it was when something does not fit.
  for (int a = 0; a < 2; ++a) {
    if (correction[a].empty()) continue;
    if (!move.moving[a]) {
      throw std::invalid_argument(std::string("addCorrection: axis ") + axisName(a) +
                                  " has a correction but the move holds it");
    }
    if (correction[a].size() != move.feedforward[a].size()) {
      throw std::invalid_argument(std::string("addCorrection: the correction of axis ") + axisName(a) + " has " +
                                  std::to_string(correction[a].size()) + " samples, the trajectory proper " +
                                  std::to_string(move.feedforward[a].size()));
    }
    for (std::size_t k = 0; k < correction[a].size(); ++k) {
      const double u = move.feedforward[a][k] + correction[a][k];
      if (!(u >= output_min && u <= output_max)) {
        char text[240];
        std::snprintf(text, sizeof text,
                      "addCorrection: feedforward + correction of axis %s is %.4g V at sample %zu of the trajectory "
                      "proper, outside [%g, %g] V",
                      axisName(a), u, k, output_min, output_max);
        throw std::invalid_argument(text);
      }
    }
  }
  for (int a = 0; a < 2; ++a) {
    for (std::size_t k = 0; k < correction[a].size(); ++k) move.feedforward[a][k] += correction[a][k];
  }
}

namespace {

// FNV-1a, 64 bits: stable across builds and platforms of the same endianness (the doubles are hashed as bits).
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* p, std::size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void u64(std::uint64_t v) {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));  // little-endian whatever the host
    bytes(b, 8);
  }
  void f64(double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 are the same position
    std::uint64_t bits;
    std::memcpy(&bits, &v, 8);
    u64(bits);
  }
};

}  // namespace

std::string learningKey(const PreparedTrajectory& move) {
  Fnv f;
  f.u64(static_cast<std::uint64_t>(move.shape));
  for (int a = 0; a < 2; ++a) {
    f.u64(static_cast<std::uint64_t>(move.mode[a]));
    f.u64(move.moving[a] ? 1 : 0);
  }
  f.u64(move.properSamples());
  f.u64(move.settling_samples);
  f.u64(move.trailing_samples);
  for (int a = 0; a < 2; ++a) {
    f.u64(move.reference[a].size());
    for (double r : move.reference[a]) f.f64(r);
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(f.h));
  return text;
}

}  // namespace xystage_control::learning
