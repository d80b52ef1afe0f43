#include "xystage_params/yaml_params.h"

#include <cctype>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace xystage_params {

namespace {
XmlRpc::XmlRpcValue emptyStruct() {
  XmlRpc::XmlRpcValue v;
  v.begin();  // makes it an empty struct
  return v;
}

bool isInteger(const std::string& s) {
  std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  }
  return true;
}

bool isBoolean(const std::string& s, bool* value) {
  for (const char* t : {"true", "True", "TRUE", "yes", "Yes", "YES", "on", "On", "ON"}) {
    if (s == t) return *value = true;
  }
  for (const char* f : {"false", "False", "FALSE", "no", "No", "NO", "off", "Off", "OFF"}) {
    if (s == f) {
      *value = false;
      return true;
    }
  }
  return false;
}

// A plain (unquoted) scalar as PyYAML's YAML 1.1 resolver types it.
XmlRpc::XmlRpcValue plainScalar(const std::string& s) {
  bool b = false;
  if (isBoolean(s, &b)) return XmlRpc::XmlRpcValue(b);
  if (isInteger(s)) {
    try {
      return XmlRpc::XmlRpcValue(std::stoi(s));
    } catch (const std::out_of_range&) {
      // rosparam cannot hold it as an int either: a double
    }
  }
  double d = 0.0;
  // YAML 1.1 floats have a '.' and a signed exponent if any (1.0e-6, 5.): "3.206e4" and "1e-9" stay strings,
  // as rosparam leaves them.
  const std::size_t e = s.find_first_of("eE");
  const bool signed_exponent = e == std::string::npos || (e + 1 < s.size() && (s[e + 1] == '+' || s[e + 1] == '-'));
  if (s.find('.') != std::string::npos && signed_exponent && parseNumber(s, &d)) return XmlRpc::XmlRpcValue(d);
  return XmlRpc::XmlRpcValue(s);
}
}  // namespace

XmlRpc::XmlRpcValue toXmlRpc(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      if (node.Tag() == "!") return XmlRpc::XmlRpcValue(node.Scalar());  // quoted: always a string
      return plainScalar(node.Scalar());
    case YAML::NodeType::Sequence: {
      XmlRpc::XmlRpcValue v;
      v.setSize(static_cast<int>(node.size()));
      for (std::size_t i = 0; i < node.size(); ++i) v[static_cast<int>(i)] = toXmlRpc(node[i]);
      return v;
    }
    case YAML::NodeType::Map: {
      XmlRpc::XmlRpcValue v = emptyStruct();
      for (const auto& kv : node) v[kv.first.Scalar()] = toXmlRpc(kv.second);
      return v;
    }
    default:
      return XmlRpc::XmlRpcValue();
  }
}

YamlParams::YamlParams() : root_(emptyStruct()) {}

YamlParams& YamlParams::load(const std::string& path, const std::string& ns, const std::string& source_at) {
  YAML::Node file;
  try {
    file = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ParamError(path + ": cannot read YAML: " + e.what(), {});
  }
  if (!file.IsMap()) throw ParamError(path + ": must hold a dictionary of parameters", {});
  for (const auto& kv : file) {
    const std::string key = ns.empty() ? kv.first.Scalar() : ns + "/" + kv.first.Scalar();
    set(key, toXmlRpc(kv.second));
  }
  std::string at = ns;
  if (!source_at.empty()) at = at.empty() ? source_at : at + "/" + source_at;
  return set(at.empty() ? "config_file" : at + "/config_file", XmlRpc::XmlRpcValue(path));
}

YamlParams& YamlParams::set(const std::string& key, const XmlRpc::XmlRpcValue& value) {
  const std::vector<std::string> parts = splitKey(key);
  if (parts.empty()) return *this;
  XmlRpc::XmlRpcValue* node = &root_;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct) *node = emptyStruct();
    node = &(*node)[parts[i]];
  }
  if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct) *node = emptyStruct();
  // rosparam load merges dictionaries into what is there; anything else replaces it.
  XmlRpc::XmlRpcValue& slot = (*node)[parts.back()];
  if (slot.getType() == XmlRpc::XmlRpcValue::TypeStruct && value.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
    XmlRpc::XmlRpcValue copy = value;
    for (auto it = copy.begin(); it != copy.end(); ++it) set(key + "/" + it->first, it->second);
  } else {
    slot = value;
  }
  return *this;
}

YamlParams& YamlParams::erase(const std::string& key) {
  const std::vector<std::string> parts = splitKey(key);
  if (parts.empty()) return *this;
  std::string parent;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) parent += (i ? "/" : "") + parts[i];
  XmlRpc::XmlRpcValue* p = parent.empty() ? &root_ : find(parent);
  if (p && p->getType() == XmlRpc::XmlRpcValue::TypeStruct && p->hasMember(parts.back())) {
    // XmlRpcValue has no erase: rebuild the struct without the member.
    XmlRpc::XmlRpcValue rebuilt = emptyStruct();
    for (auto it = p->begin(); it != p->end(); ++it) {
      if (it->first != parts.back()) rebuilt[it->first] = it->second;
    }
    *p = rebuilt;
  }
  return *this;
}

XmlRpc::XmlRpcValue* YamlParams::find(const std::string& key) {
  XmlRpc::XmlRpcValue* node = &root_;
  for (const std::string& part : splitKey(key)) {
    if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct || !node->hasMember(part)) return nullptr;
    node = &(*node)[part];
  }
  return node;
}

ParamTree YamlParams::tree(const std::string& root_name, ParamTree::Log log) const {
  return ParamTree(root_, root_name, std::move(log));
}

}  // namespace xystage_params
