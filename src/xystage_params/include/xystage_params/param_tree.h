// The parameter loader of every xystage package (not real-time). A ParamTree is one snapshot of the
// parameters under a namespace (an XmlRpcValue: no master needed, so it is unit-tested without roscore);
// a Section reads typed values from one namespace of it into a config struct's fields and records which
// key each field came from (Bindings); ParamTree::validate() runs the struct's validate() and turns its
// ConfigError (field paths) into a ParamError naming the full keys the user wrote, their values and files.
//
// Where a key came from: roslaunch does not record it, so the launch files set `config_file` beside each
// <rosparam load> (ns/config_file = the YAML file loaded into ns) and, for values set from launch
// arguments, `config_overrides` (a tree mirroring the keys, each leaf a string naming the launch file and
// argument). The source of a key is the nearest `config_overrides` entry for it, else the nearest enclosing
// namespace's `config_file`.
//
// Types: a number may be an integer, a double or a string that is a decimal number (YAML 1.1 reads 3.206e4
// as a string); integers must be integers; booleans booleans; a present value of the wrong type is always an
// error, never a silent default. Optional keys that are absent get the field's default, logged with its value.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <XmlRpcValue.h>

#include "xystage_params/config_error.h"

namespace xystage_params {

/// A refused parameter: what() names the full key, the file it came from and what is wrong, e.g.
/// "/xystage/driver/realtime/priority (/.../config/driver.yaml) = 500: must be in 1..99".
class ParamError : public std::runtime_error {
 public:
  ParamError(const std::string& what, std::vector<std::string> keys)
      : std::runtime_error(what), keys_(std::move(keys)) {}
  /// The full keys the error is about (the first is the one read or the rule's first field).
  const std::vector<std::string>& keys() const { return keys_; }

 private:
  std::vector<std::string> keys_;
};

/// Which parameter keys (full names) each field of a config struct was read from.
class Bindings {
 public:
  void bind(const std::string& field, const std::string& key);
  /// Keys of `field`; for "a.b[1]" without a binding of its own, those of "a.b" (element 1 of a list key),
  /// then of "a" (a struct read as a whole). `element` receives the stripped index (-1 when none).
  std::vector<std::string> keysOf(const std::string& field, int* element = nullptr) const;

 private:
  std::map<std::string, std::vector<std::string>> keys_;
};

class ParamTree;

/// One namespace of a ParamTree. Keys are relative ("realtime/spin_margin"; "bodies[2]/name" in a list). Reads record their field in
/// the Bindings given to ParamTree::section: by default the field is the section's field prefix plus the
/// key with '/' turned into '.', or the `field` argument when the struct names it differently.
class Section {
 public:
  Section child(const std::string& key, const std::string& field_prefix) const;
  Section child(const std::string& key) const;

  bool has(const std::string& key) const;
  /// Length of the list at `key` (required; anything else throws ParamError naming the key). Its elements
  /// are read as keys "key[i]" (xystage_params::element), a dictionary element as child(element(key, i), ...).
  int size(const std::string& key) const;
  /// "/xystage/driver/realtime/spin_margin"
  std::string fullKey(const std::string& key) const;
  /// Throws ParamError "<full key> (<file>)[ = value]: what".
  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  /// Required: missing or of the wrong type throws ParamError naming the key.
  void get(const std::string& key, double& out, const std::string& field = "") const;
  void get(const std::string& key, int& out, const std::string& field = "") const;
  void get(const std::string& key, std::uint32_t& out, const std::string& field = "") const;
  void get(const std::string& key, std::uint64_t& out, const std::string& field = "") const;
  void get(const std::string& key, bool& out, const std::string& field = "") const;
  void get(const std::string& key, std::string& out, const std::string& field = "") const;
  void get(const std::string& key, std::vector<double>& out, const std::string& field = "") const;
  template <std::size_t N>
  void get(const std::string& key, std::array<double, N>& out, const std::string& field = "") const {
    const std::vector<double> v = list(key, static_cast<int>(N));
    for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
    bind(key, field);
  }
  template <std::size_t N>
  void get(const std::string& key, std::array<int, N>& out, const std::string& field = "") const {
    const std::vector<int> v = intList(key, static_cast<int>(N));
    for (std::size_t i = 0; i < N; ++i) out[i] = v[i];
    bind(key, field);
  }

  /// Optional: `out` holds the default on entry; when the key is absent it is kept and logged with its value
  /// ("<key> not set in <file>: default <value>"). Present but malformed is an error as for get().
  template <class T>
  void optional(const std::string& key, T& out, const std::string& field = "") const {
    if (has(key)) return get(key, out, field);
    bind(key, field);
    logDefault(key, show(out));
  }

  /// Records that `field` also depends on `key` without reading it (a field derived from several keys).
  void bind(const std::string& key, const std::string& field) const;

  /// Runs config.validate() for a struct read through this section: its ConfigError fields get this
  /// section's field prefix and are reported as the keys they were read from.
  template <class Config>
  void validate(const Config& config) const;

  const std::string& fieldPrefix() const { return field_prefix_; }

 private:
  friend class ParamTree;
  Section(const ParamTree* tree, std::string path, std::string field_prefix, Bindings* bindings)
      : tree_(tree), path_(std::move(path)), field_prefix_(std::move(field_prefix)), bindings_(bindings) {}
  const XmlRpc::XmlRpcValue& fetch(const std::string& key) const;
  std::vector<double> list(const std::string& key, int size) const;
  std::vector<int> intList(const std::string& key, int size) const;
  void logDefault(const std::string& key, const std::string& value) const;
  static std::string show(double v);
  static std::string show(int v);
  static std::string show(std::uint32_t v) { return std::to_string(v); }
  static std::string show(std::uint64_t v) { return std::to_string(v); }
  static std::string show(bool v) { return v ? "true" : "false"; }
  static std::string show(const std::string& v) { return "'" + v + "'"; }

  const ParamTree* tree_;
  std::string path_;  // relative to the tree's root, "" = the root
  std::string field_prefix_;
  Bindings* bindings_;
};

class ParamTree {
 public:
  using Log = std::function<void(const std::string&)>;
  /// `root`: the parameters under the namespace `root_name` ("/xystage"), a struct. `log` gets one line
  /// per default used.
  ParamTree(XmlRpc::XmlRpcValue root, std::string root_name, Log log = nullptr);

  /// The namespace `path` (relative to the root, "" = the root). Reads record their fields in `bindings`
  /// (which must outlive the section), prefixed with `field_prefix`.
  Section section(const std::string& path, Bindings* bindings, const std::string& field_prefix = "") const;

  /// Runs config.validate(); a ConfigError is rethrown as a ParamError naming the keys of its fields
  /// (each field prefixed with `field_prefix` first, for a struct nested in the one the bindings are of).
  template <class Config>
  void validate(const Config& config, const Bindings& bindings, const std::string& field_prefix = "") const {
    try {
      config.validate();
    } catch (const ConfigError& e) {
      throw explain(e.prefixed(field_prefix), bindings);
    }
  }
  /// The ParamError for a ConfigError: "<key> (<file>) = <value>[, <key2> (...) = ...]: <rule>".
  ParamError explain(const ConfigError& error, const Bindings& bindings) const;

  /// Full name of a relative path: "/xystage" + "/" + "driver/sample_period".
  std::string fullKey(const std::string& path) const;
  /// The file (or launch argument) a key came from, "" when not recorded.
  std::string sourceOf(const std::string& path) const;
  /// The value at `path`, or nullptr.
  const XmlRpc::XmlRpcValue* find(const std::string& path) const;
  /// "/xystage/driver/pacing (/.../driver.yaml)"; with `value` true also " = <value as written>".
  std::string describe(const std::string& path, bool value, int element = -1) const;
  const Log& log() const { return log_; }

 private:
  XmlRpc::XmlRpcValue root_;
  std::string root_name_;
  Log log_;
};

template <class Config>
void Section::validate(const Config& config) const {
  static const Bindings kNone;
  tree_->validate(config, bindings_ ? *bindings_ : kNone, field_prefix_);
}

/// "a/b//c" -> {"a", "b", "c"}: the parts of a relative key.
std::vector<std::string> splitKey(const std::string& path);

/// "a string 'fast'", "an integer 5", "a list of 3", ... for type errors.
std::string describeValue(const XmlRpc::XmlRpcValue& value);

}  // namespace xystage_params
