// Parameters read from YAML files without a ROS master, as a launch file would have put them on it: for the
// CLI tools, benchmarks and tests, so that they refuse a file with the same messages as the nodes (the
// same ParamTree, Sections and validate()). Not real-time.
//
// load(path, ns, source_at) does what `<rosparam command="load" file="path" ns="ns"/>` followed by
// `<param name="ns/source_at/config_file" value="path"/>` does: the file's map merged under `ns`, and the
// file recorded where ParamTree::sourceOf() looks for it. Scalars are typed as rosparam (PyYAML, YAML 1.1)
// types them: quoted -> string; true/false/yes/no/on/off -> boolean; an integer -> int; a number with a
// '.' -> double; anything else (3.206e4 included) -> string, which the loader's number rule still reads as a
// number where a number is asked for.
#pragma once

#include <string>

#include <XmlRpcValue.h>

#include "xystage_params/param_tree.h"

namespace YAML {
class Node;
}

namespace xystage_params {

/// What rosparam makes of a YAML node (see above). Null -> an invalid value (refused as "an unsupported type").
XmlRpc::XmlRpcValue toXmlRpc(const YAML::Node& node);

class YamlParams {
 public:
  YamlParams();

  /// Merges the map in `path` under `ns` (relative, "" = the root) and records `path` as the config_file of
  /// `ns`/`source_at`. Throws ParamError naming the file when it cannot be read or is not a map.
  YamlParams& load(const std::string& path, const std::string& ns = "", const std::string& source_at = "");
  /// Sets `key` (relative, "a/b/c"), creating the namespaces above it.
  YamlParams& set(const std::string& key, const XmlRpc::XmlRpcValue& value);
  /// Removes `key` (nothing when absent).
  YamlParams& erase(const std::string& key);
  /// The value at `key`, or nullptr.
  XmlRpc::XmlRpcValue* find(const std::string& key);

  const XmlRpc::XmlRpcValue& root() const { return root_; }
  /// A ParamTree of these parameters under the namespace `root_name` ("/xystage").
  ParamTree tree(const std::string& root_name, ParamTree::Log log = nullptr) const;

 private:
  XmlRpc::XmlRpcValue root_;
};

}  // namespace xystage_params
