#include "xystage_params/param_tree.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace xystage_params {

namespace {
std::string join(const std::string& a, const std::string& b) {
  if (a.empty()) return b;
  if (b.empty()) return a;
  return a + "/" + b;
}

std::string fieldOf(const std::string& key) {
  std::string f = key;
  std::replace(f.begin(), f.end(), '/', '.');
  return f;
}

bool number(const XmlRpc::XmlRpcValue& v, double* out) {
  XmlRpc::XmlRpcValue& m = const_cast<XmlRpc::XmlRpcValue&>(v);  // the accessors are non-const
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeDouble:
      *out = static_cast<double>(m);
      return true;
    case XmlRpc::XmlRpcValue::TypeInt:
      *out = static_cast<int>(m);
      return true;
    case XmlRpc::XmlRpcValue::TypeString:
      return parseNumber(static_cast<std::string>(m), out);
    default:
      return false;
  }
}

std::string literal(const XmlRpc::XmlRpcValue& v) {
  XmlRpc::XmlRpcValue& m = const_cast<XmlRpc::XmlRpcValue&>(v);
  std::ostringstream s;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      s << (static_cast<bool>(m) ? "true" : "false");
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      s << static_cast<int>(m);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble:
      s << static_cast<double>(m);
      break;
    case XmlRpc::XmlRpcValue::TypeString:
      s << "'" << static_cast<std::string>(m) << "'";
      break;
    case XmlRpc::XmlRpcValue::TypeArray:
      s << "[";
      for (int i = 0; i < v.size(); ++i) s << (i ? ", " : "") << literal(v[i]);
      s << "]";
      break;
    case XmlRpc::XmlRpcValue::TypeStruct:
      s << "{...}";
      break;
    default:
      s << "?";
      break;
  }
  return s.str();
}
}  // namespace

std::vector<std::string> splitKey(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(path);
  while (std::getline(in, part, '/')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

std::string describeValue(const XmlRpc::XmlRpcValue& v) {
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a boolean " + literal(v);
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an integer " + literal(v);
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a number " + literal(v);
    case XmlRpc::XmlRpcValue::TypeString:
      return "a string " + literal(v);
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list of " + std::to_string(v.size());
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a dictionary";
    default:
      return "an unsupported type";
  }
}

// ---- Bindings ----

void Bindings::bind(const std::string& field, const std::string& key) {
  std::vector<std::string>& keys = keys_[field];
  if (std::find(keys.begin(), keys.end(), key) == keys.end()) keys.push_back(key);
}

std::vector<std::string> Bindings::keysOf(const std::string& field, int* element) const {
  if (element) *element = -1;
  std::string f = field;
  while (!f.empty()) {
    const auto it = keys_.find(f);
    if (it != keys_.end()) return it->second;
    if (f.back() == ']') {  // "a.b[1]" -> "a.b", element 1
      const std::size_t open = f.rfind('[');
      if (open == std::string::npos) break;
      if (element && *element < 0) *element = std::atoi(f.c_str() + open + 1);
      f = f.substr(0, open);
      continue;
    }
    const std::size_t dot = f.find_last_of(".");
    if (dot == std::string::npos) break;
    if (element) *element = -1;  // a whole struct: no element
    f = f.substr(0, dot);
  }
  return {};
}

// ---- ParamTree ----

ParamTree::ParamTree(XmlRpc::XmlRpcValue root, std::string root_name, Log log)
    : root_(std::move(root)), root_name_(std::move(root_name)), log_(std::move(log)) {
  if (!root_name_.empty() && root_name_.back() == '/') root_name_.pop_back();
}

Section ParamTree::section(const std::string& path, Bindings* bindings, const std::string& field_prefix) const {
  return Section(this, path, field_prefix, bindings);
}

std::string ParamTree::fullKey(const std::string& path) const {
  return root_name_ + "/" + path;
}

const XmlRpc::XmlRpcValue* ParamTree::find(const std::string& path) const {
  const XmlRpc::XmlRpcValue* node = &root_;
  for (const std::string& part : splitKey(path)) {
    // "bodies[2]": the member, then elements of the list it holds (a list of dictionaries in YAML).
    const std::size_t open = part.find('[');
    const std::string name = part.substr(0, open);
    if (node->getType() != XmlRpc::XmlRpcValue::TypeStruct || !node->hasMember(name)) return nullptr;
    node = &(*node)[name];
    for (std::size_t i = open; i != std::string::npos; i = part.find('[', i + 1)) {
      const int index = std::atoi(part.c_str() + i + 1);
      if (node->getType() != XmlRpc::XmlRpcValue::TypeArray || index < 0 || index >= node->size()) return nullptr;
      node = &(*node)[index];
    }
  }
  return node;
}

std::string ParamTree::sourceOf(const std::string& path) const {
  const std::vector<std::string> parts = splitKey(path);
  auto prefix = [&](std::size_t n) {
    std::string p;
    for (std::size_t i = 0; i < n; ++i) p = join(p, parts[i]);
    return p;
  };
  // A launch argument beats the file: the nearest config_overrides entry naming the key.
  for (std::size_t n = parts.size(); n-- > 0;) {
    std::string rest;
    for (std::size_t i = n; i < parts.size(); ++i) rest = join(rest, parts[i]);
    const XmlRpc::XmlRpcValue* o = find(join(join(prefix(n), "config_overrides"), rest));
    if (o && o->getType() == XmlRpc::XmlRpcValue::TypeString)
      return static_cast<std::string>(*const_cast<XmlRpc::XmlRpcValue*>(o));
  }
  for (std::size_t n = parts.size(); n-- > 0;) {
    const XmlRpc::XmlRpcValue* f = find(join(prefix(n), "config_file"));
    if (f && f->getType() == XmlRpc::XmlRpcValue::TypeString)
      return static_cast<std::string>(*const_cast<XmlRpc::XmlRpcValue*>(f));
  }
  return "";
}

std::string ParamTree::describe(const std::string& path, bool value, int element) const {
  std::string s = fullKey(path);
  if (element >= 0) s += "[" + std::to_string(element) + "]";
  const std::string source = sourceOf(path);
  if (!source.empty()) s += " (" + source + ")";
  const XmlRpc::XmlRpcValue* v = value ? find(path) : nullptr;
  if (v) {
    if (element >= 0 && v->getType() == XmlRpc::XmlRpcValue::TypeArray && element < v->size()) {
      s += " = " + literal((*v)[element]);
    } else if (v->getType() != XmlRpc::XmlRpcValue::TypeStruct) {
      s += " = " + literal(*v);
    }
  }
  return s;
}

ParamError ParamTree::explain(const ConfigError& error, const Bindings& bindings) const {
  std::vector<std::string> parts, keys;
  for (const std::string& field : error.fields()) {
    int element = -1;
    const std::vector<std::string> paths = bindings.keysOf(field, &element);
    if (paths.empty()) parts.push_back("field " + field + " (read from no parameter)");
    for (const std::string& p : paths) {
      const std::string d = describe(p, true, element);
      if (std::find(parts.begin(), parts.end(), d) == parts.end()) parts.push_back(d);
      keys.push_back(fullKey(p));
    }
  }
  std::string what;
  for (const std::string& p : parts) what += (what.empty() ? "" : ", ") + p;
  return ParamError(what + ": " + error.rule(), keys);
}

// ---- Section ----

Section Section::child(const std::string& key, const std::string& field_prefix) const {
  return Section(tree_, join(path_, key), field_prefix, bindings_);
}

Section Section::child(const std::string& key) const {
  return child(key, field_prefix_ + fieldOf(key) + ".");
}

bool Section::has(const std::string& key) const {
  return tree_->find(join(path_, key)) != nullptr;
}

std::string Section::fullKey(const std::string& key) const {
  return tree_->fullKey(join(path_, key));
}

void Section::fail(const std::string& key, const std::string& what) const {
  throw ParamError(tree_->describe(join(path_, key), false) + ": " + what, {fullKey(key)});
}

void Section::bind(const std::string& key, const std::string& field) const {
  if (bindings_) bindings_->bind(field.empty() ? field_prefix_ + fieldOf(key) : field, join(path_, key));
}

void Section::logDefault(const std::string& key, const std::string& value) const {
  if (!tree_->log()) return;
  const std::string source = tree_->sourceOf(join(path_, key));
  tree_->log()(fullKey(key) + " not set" + (source.empty() ? "" : " in " + source) + ": using the default " + value);
}

const XmlRpc::XmlRpcValue& Section::fetch(const std::string& key) const {
  const XmlRpc::XmlRpcValue* v = tree_->find(join(path_, key));
  if (!v) fail(key, "missing (required)");
  return *v;
}

void Section::get(const std::string& key, double& out, const std::string& field) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  double d = 0.0;
  if (!number(v, &d)) fail(key, "must be a number, got " + describeValue(v));
  if (!std::isfinite(d)) fail(key, "must be a finite number, got " + describeValue(v));
  out = d;
  bind(key, field);
}

void Section::get(const std::string& key, int& out, const std::string& field) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeInt) fail(key, "must be an integer, got " + describeValue(v));
  out = static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(v));
  bind(key, field);
}

void Section::get(const std::string& key, std::uint32_t& out, const std::string& field) const {
  int i = 0;
  get(key, i, field);
  if (i < 0) fail(key, "must be an integer >= 0, got " + std::to_string(i));
  out = static_cast<std::uint32_t>(i);
}

void Section::get(const std::string& key, std::uint64_t& out, const std::string& field) const {
  std::uint32_t u = 0;
  get(key, u, field);
  out = u;
}

void Section::get(const std::string& key, bool& out, const std::string& field) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeBoolean) fail(key, "must be true or false, got " + describeValue(v));
  out = static_cast<bool>(const_cast<XmlRpc::XmlRpcValue&>(v));
  bind(key, field);
}

void Section::get(const std::string& key, std::string& out, const std::string& field) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeString) fail(key, "must be a string, got " + describeValue(v));
  out = static_cast<std::string>(const_cast<XmlRpc::XmlRpcValue&>(v));
  bind(key, field);
}

int Section::size(const std::string& key) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) fail(key, "must be a list, got " + describeValue(v));
  bind(key, "");
  return v.size();
}

void Section::get(const std::string& key, std::vector<double>& out, const std::string& field) const {
  out = list(key, -1);
  bind(key, field);
}

std::vector<double> Section::list(const std::string& key, int size) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  const std::string want = size < 0 ? "a list of numbers" : "a list of " + std::to_string(size) + " numbers";
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) fail(key, "must be " + want + ", got " + describeValue(v));
  if (size >= 0 && v.size() != size) fail(key, "must be " + want + ", got " + std::to_string(v.size()));
  std::vector<double> out(v.size());
  for (int i = 0; i < v.size(); ++i) {
    if (!number(v[i], &out[i]) || !std::isfinite(out[i])) {
      fail(key, "element " + std::to_string(i) + " must be a finite number, got " + describeValue(v[i]));
    }
  }
  return out;
}

std::vector<int> Section::intList(const std::string& key, int size) const {
  const XmlRpc::XmlRpcValue& v = fetch(key);
  const std::string want = "a list of " + std::to_string(size) + " integers";
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray) fail(key, "must be " + want + ", got " + describeValue(v));
  if (v.size() != size) fail(key, "must be " + want + ", got " + std::to_string(v.size()));
  std::vector<int> out(v.size());
  for (int i = 0; i < v.size(); ++i) {
    if (v[i].getType() != XmlRpc::XmlRpcValue::TypeInt) {
      fail(key, "element " + std::to_string(i) + " must be an integer, got " + describeValue(v[i]));
    }
    out[i] = static_cast<int>(const_cast<XmlRpc::XmlRpcValue&>(v[i]));
  }
  return out;
}

std::string Section::show(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Section::show(int v) {
  return std::to_string(v);
}

}  // namespace xystage_params
