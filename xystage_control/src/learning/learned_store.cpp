// LearnedStore: <key>.yaml (what the correction is, how it was learned) + <key>.bin (its samples) (learning.h).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "xystage_control/learning/learning.h"

namespace xystage_control::learning {

namespace fs = std::filesystem;

LearnedStore::LearnedStore(std::string directory) : directory_(std::move(directory)) {}

const std::string& LearnedStore::directory() const {
  return directory_;
}

namespace {

bool validKey(const std::string& key) {
  if (key.empty() || key.size() > 64) return false;
  for (char c : key) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

void putDouble(std::string* out, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, 8);
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>(bits >> (8 * i)));  // little-endian
}

double getDouble(const char* p) {
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= std::uint64_t(static_cast<unsigned char>(p[i])) << (8 * i);
  double v;
  std::memcpy(&v, &bits, 8);
  return v;
}

void setWhy(std::string* why, const std::string& text) {
  if (why != nullptr) *why = text;
}

}  // namespace

bool LearnedStore::save(const LearnedCorrection& learned, std::string* why) const {
  try {
    if (!validKey(learned.key)) {
      setWhy(why, "learned correction: key '" + learned.key + "' is not a learningKey (hex digits)");
      return false;
    }
    std::error_code ec;
    fs::create_directories(directory_, ec);
    if (ec) {
      setWhy(why, "cannot create " + directory_ + ": " + ec.message());
      return false;
    }
    YAML::Emitter y;
    y.SetDoublePrecision(17);
    y << YAML::BeginMap;
    y << YAML::Key << "key" << YAML::Value << learned.key;
    y << YAML::Key << "sample_period" << YAML::Value << learned.sample_period;
    y << YAML::Key << "samples" << YAML::Value << YAML::Flow << YAML::BeginSeq << learned.correction[0].size()
      << learned.correction[1].size() << YAML::EndSeq;
    y << YAML::Key << "format" << YAML::Value << "float64 little-endian, X then Y, in <key>.bin (V)";
    y << YAML::Key << "description" << YAML::Value << learned.description;
    y << YAML::Key << "history" << YAML::Value << YAML::BeginSeq;
    for (const PassRecord& p : learned.history) {
      y << YAML::Flow << YAML::BeginMap << YAML::Key << "pass" << YAML::Value << p.pass << YAML::Key << "rms_error"
        << YAML::Value << YAML::Flow << YAML::BeginSeq << p.rms_error[0] << p.rms_error[1] << YAML::EndSeq
        << YAML::Key << "max_error" << YAML::Value << YAML::Flow << YAML::BeginSeq << p.max_error[0] << p.max_error[1]
        << YAML::EndSeq << YAML::Key << "rolled_back" << YAML::Value << p.rolled_back << YAML::Key << "learning_gain"
        << YAML::Value << p.learning_gain << YAML::EndMap;
    }
    y << YAML::EndSeq << YAML::EndMap;
    std::string bin;
    bin.reserve(8 * (learned.correction[0].size() + learned.correction[1].size()));
    for (int a = 0; a < 2; ++a) {
      for (double v : learned.correction[a]) putDouble(&bin, v);
    }
    const fs::path base = fs::path(directory_) / learned.key;
    // The samples first, then the description that points at them: a reader never sees a .yaml without its .bin.
    for (const auto& [path, text] : {std::pair<fs::path, const std::string*>{base.string() + ".bin", &bin},
                                     std::pair<fs::path, const std::string*>{base.string() + ".yaml", nullptr}}) {
      const std::string content = text != nullptr ? *text : std::string(y.c_str()) + "\n";
      const fs::path tmp = path.string() + ".tmp";
      {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out.write(content.data(), static_cast<std::streamsize>(content.size()));
        if (!out) {
          setWhy(why, "cannot write " + tmp.string());
          return false;
        }
      }
      fs::rename(tmp, path, ec);
      if (ec) {
        setWhy(why, "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
        return false;
      }
    }
    return true;
  } catch (const std::exception& e) {
    setWhy(why, std::string("cannot save the learned correction: ") + e.what());
    return false;
  }
}

std::optional<LearnedCorrection> LearnedStore::load(const std::string& key, double sample_period, std::size_t samples,
                                                    std::string* why) const {
  try {
    if (!validKey(key)) {
      setWhy(why, "key '" + key + "' is not a learningKey (hex digits)");
      return std::nullopt;
    }
    const fs::path base = fs::path(directory_) / key;
    const std::string yaml_path = base.string() + ".yaml", bin_path = base.string() + ".bin";
    if (!fs::exists(yaml_path)) {
      setWhy(why, "no learned correction " + yaml_path);
      return std::nullopt;
    }
    const YAML::Node y = YAML::LoadFile(yaml_path);
    LearnedCorrection l;
    l.key = y["key"].as<std::string>();
    if (l.key != key) {
      setWhy(why, yaml_path + ": key is " + l.key + ", not " + key + " (the file was made for another move)");
      return std::nullopt;
    }
    l.sample_period = y["sample_period"].as<double>();
    if (std::abs(l.sample_period - sample_period) > 1e-9 * sample_period) {
      char text[120];
      std::snprintf(text, sizeof text, ": sample_period is %.9g s, the loop's %.9g s", l.sample_period,
                    sample_period);
      setWhy(why, yaml_path + text);
      return std::nullopt;
    }
    const YAML::Node n = y["samples"];
    std::size_t lengths[2] = {n[0].as<std::size_t>(), n[1].as<std::size_t>()};
    for (int a = 0; a < 2; ++a) {
      if (lengths[a] != 0 && lengths[a] != samples) {
        setWhy(why, yaml_path + ": samples of axis " + (a == 0 ? "X" : "Y") + " is " + std::to_string(lengths[a]) +
                        ", the trajectory proper has " + std::to_string(samples));
        return std::nullopt;
      }
    }
    if (y["description"]) l.description = y["description"].as<std::string>();
    for (const YAML::Node& p : y["history"]) {
      PassRecord r;
      r.pass = p["pass"].as<int>();
      for (int a = 0; a < 2; ++a) {
        r.rms_error[a] = p["rms_error"][a].as<double>();
        r.max_error[a] = p["max_error"][a].as<double>();
      }
      r.rolled_back = p["rolled_back"].as<bool>();
      r.learning_gain = p["learning_gain"].as<double>();
      l.history.push_back(r);
    }
    std::ifstream in(bin_path, std::ios::binary);
    if (!in) {
      setWhy(why, "cannot read " + bin_path);
      return std::nullopt;
    }
    std::stringstream buffer;
    buffer << in.rdbuf();
    const std::string bin = buffer.str();
    if (bin.size() != 8 * (lengths[0] + lengths[1])) {
      setWhy(why, bin_path + ": " + std::to_string(bin.size()) + " bytes, " + yaml_path + " says " +
                      std::to_string(8 * (lengths[0] + lengths[1])));
      return std::nullopt;
    }
    std::size_t offset = 0;
    for (int a = 0; a < 2; ++a) {
      l.correction[a].resize(lengths[a]);
      for (std::size_t k = 0; k < lengths[a]; ++k, offset += 8) l.correction[a][k] = getDouble(bin.data() + offset);
      for (double v : l.correction[a]) {
        if (!std::isfinite(v)) {
          setWhy(why, bin_path + ": a sample is not finite");
          return std::nullopt;
        }
      }
    }
    return l;
  } catch (const std::exception& e) {
    setWhy(why, "cannot load the learned correction " + key + " from " + directory_ + ": " + e.what());
    return std::nullopt;
  }
}

}  // namespace xystage_control::learning
