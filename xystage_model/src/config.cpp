#include "xystage_model/config.h"

#include "xystage_params/config_error.h"

#include <cmath>
#include <map>

namespace xystage_model {
const char* const kStringTag = "!";

namespace {
std::string join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "/" + key;
}

std::string indexed(const std::string& prefix, std::size_t i) {
  return prefix + "[" + std::to_string(i) + "]";
}

YAML::Node child(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  if (!map.IsMap()) {
    throw ConfigError(prefix, "expected a map");
  }
  const YAML::Node node = map[key];
  if (!node.IsDefined() || node.IsNull()) {
    throw ConfigError(join(prefix, key), "missing");
  }
  return node;
}

double asNumber(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar() || node.Tag() == kStringTag) {
    throw ConfigError(key, "expected a number");
  }
  double value = 0.0;
  if (!YAML::convert<double>::decode(node, value) || !std::isfinite(value)) {
    throw ConfigError(key, "expected a finite number, got '" + node.Scalar() + "'");
  }
  return value;
}

double number(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  return asNumber(child(map, key, prefix), join(prefix, key));
}

double positive(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  const double v = number(map, key, prefix);
  if (v <= 0.0) {
    throw ConfigError(join(prefix, key), "must be > 0");
  }
  return v;
}

std::string text(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  const YAML::Node node = child(map, key, prefix);
  if (!node.IsScalar()) {
    throw ConfigError(join(prefix, key), "expected a string");
  }
  return node.Scalar();
}

bool flag(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  const YAML::Node node = child(map, key, prefix);
  bool value = false;
  if (!node.IsScalar() || node.Tag() == kStringTag || !YAML::convert<bool>::decode(node, value)) {
    throw ConfigError(join(prefix, key), "expected true or false");
  }
  return value;
}

YAML::Node sequence(const YAML::Node& map, const std::string& key, const std::string& prefix) {
  const YAML::Node node = child(map, key, prefix);
  if (!node.IsSequence()) {
    throw ConfigError(join(prefix, key), "expected a list");
  }
  return node;
}

Eigen::VectorXd vector(const YAML::Node& map, const std::string& key, const std::string& prefix, std::size_t size) {
  const YAML::Node node = sequence(map, key, prefix);
  const std::string name = join(prefix, key);
  if (node.size() != size) {
    throw ConfigError(name, "expected " + std::to_string(size) + " numbers");
  }
  Eigen::VectorXd v(size);
  for (std::size_t i = 0; i < size; ++i) {
    v(i) = asNumber(node[i], indexed(name, i));
  }
  return v;
}

Box rectangle(const YAML::Node& node, const std::string& key, double sign) {
  if (!node.IsSequence() || node.size() != 4) {
    throw ConfigError(key, "expected [center_x, center_y, size_x, size_y] in m");
  }
  Box box;
  box.center = Eigen::Vector3d(asNumber(node[0], indexed(key, 0)), asNumber(node[1], indexed(key, 1)), 0.0);
  box.size = Eigen::Vector3d(asNumber(node[2], indexed(key, 2)), asNumber(node[3], indexed(key, 3)), 0.0);
  if (box.size.x() <= 0.0 || box.size.y() <= 0.0) {
    throw ConfigError(key, "sizes must be > 0");
  }
  box.depth_is_hinge_width = true;
  box.sign = sign;
  return box;
}

HingeSection section(const YAML::Node& map, const std::string& prefix) {
  return {positive(map, "hinge_length", prefix), positive(map, "hinge_width", prefix),
          positive(map, "hinge_thickness", prefix)};
}
}  // namespace

Mechanism loadMechanism(const YAML::Node& geometry, const std::string& prefix) {
  std::map<std::string, int> index;
  std::vector<Body> bodies;
  const YAML::Node body_list = sequence(geometry, "bodies", prefix);
  for (std::size_t i = 0; i < body_list.size(); ++i) {
    const std::string key = indexed(join(prefix, "bodies"), i);
    Body body;
    body.name = text(body_list[i], "name", key);
    if (body.name == "ground" || !index.emplace(body.name, static_cast<int>(i)).second) {
      throw ConfigError(join(key, "name"), "'" + body.name + "' is reserved or used twice");
    }
    const YAML::Node boxes = sequence(body_list[i], "boxes", key);
    for (std::size_t j = 0; j < boxes.size(); ++j) {
      body.boxes.push_back(rectangle(boxes[j], indexed(join(key, "boxes"), j), 1.0));
    }
    if (body_list[i]["holes"].IsDefined()) {
      const YAML::Node holes = sequence(body_list[i], "holes", key);
      for (std::size_t j = 0; j < holes.size(); ++j) {
        body.boxes.push_back(rectangle(holes[j], indexed(join(key, "holes"), j), -1.0));
      }
    }
    if (body.boxes.empty()) {
      throw ConfigError(join(key, "boxes"), "needs at least one box");
    }
    bodies.push_back(body);
  }
  const auto bodyRef = [&](const YAML::Node& map, const std::string& field, const std::string& key, bool allow_ground) {
    const std::string name = text(map, field, key);
    if (allow_ground && name == "ground") {
      return Hinge::kGround;
    }
    const auto it = index.find(name);
    if (it == index.end()) {
      throw ConfigError(join(key, field), "unknown body '" + name + "'");
    }
    return it->second;
  };

  std::vector<Hinge> hinges;
  const YAML::Node hinge_list = sequence(geometry, "hinges", prefix);
  for (std::size_t i = 0; i < hinge_list.size(); ++i) {
    const std::string key = indexed(join(prefix, "hinges"), i);
    Hinge h;
    h.name = text(hinge_list[i], "name", key);
    h.from = bodyRef(hinge_list[i], "from", key, true);
    h.to = bodyRef(hinge_list[i], "to", key, false);
    if (h.from == h.to) {
      throw ConfigError(key, "a hinge cannot join a body to itself");
    }
    h.root = vector(hinge_list[i], "root", key, 3);
    h.orientation = rotationXYZ(vector(hinge_list[i], "angles", key, 3));
    hinges.push_back(h);
  }

  std::vector<Input> inputs;
  const YAML::Node input_list = sequence(geometry, "inputs", prefix);
  for (std::size_t i = 0; i < input_list.size(); ++i) {
    const std::string key = indexed(join(prefix, "inputs"), i);
    Input in;
    in.body = bodyRef(input_list[i], "body", key, false);
    in.direction = vector(input_list[i], "direction", key, 3);
    if (in.direction.norm() < 1e-12) {
      throw ConfigError(join(key, "direction"), "must not be zero");
    }
    inputs.push_back(in);
  }
  if (inputs.size() != 2) {
    throw ConfigError(join(prefix, "inputs"), "expected exactly two PZT inputs (x and y)");
  }
  const int ee = bodyRef(geometry, "end_effector", prefix, false);
  try {
    return Mechanism(bodies, hinges, ee, inputs);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(prefix, e.what());
  }
}

ModelConfig loadModelConfig(const YAML::Node& root, const std::string& prefix) {
  ModelConfig c;
  const std::string mat_key = join(prefix, "material");
  const YAML::Node mat = child(root, "material", prefix);
  Material& m = c.parameters.material;
  m.youngs_modulus = positive(mat, "youngs_modulus", mat_key);
  m.poisson_ratio = number(mat, "poisson_ratio", mat_key);
  m.density = positive(mat, "density", mat_key);
  m.yield_strength = positive(mat, "yield_strength", mat_key);
  try {
    m.validate();
  } catch (const xystage_params::ConfigError& e) {
    throw ConfigError(join(mat_key, e.fields().front()), e.rule());  // the field's own key
  } catch (const std::invalid_argument& e) {
    throw ConfigError(mat_key, e.what());
  }
  c.parameters.section = section(child(root, "design", prefix), join(prefix, "design"));
  c.parameters.shear = flag(root, "shear_terms", prefix) ? ShearTerms::kIncluded : ShearTerms::kNeglected;

  const std::string dc_key = join(prefix, "design_checks");
  const YAML::Node dc = child(root, "design_checks", prefix);
  const std::string pzt_key = join(dc_key, "actuator");
  const YAML::Node pzt = child(dc, "actuator", dc_key);
  Actuator& a = c.design.actuator;
  a.stiffness = positive(pzt, "stiffness", pzt_key);
  a.nominal_stroke = positive(pzt, "nominal_stroke", pzt_key);
  a.preload = number(pzt, "preload", pzt_key);
  a.push_force = positive(pzt, "push_force", pzt_key);
  DesignLimits& l = c.design.limits;
  l.safety_factor = positive(dc, "safety_factor", dc_key);
  l.stress_concentration_factor = positive(dc, "stress_concentration_factor", dc_key);
  l.min_workspace = positive(dc, "min_workspace", dc_key);
  l.max_force_fraction = positive(dc, "max_force_fraction", dc_key);
  l.min_frequency_ratio = positive(dc, "min_frequency_ratio", dc_key);
  l.min_length_over_thickness = positive(dc, "min_length_over_thickness", dc_key);
  l.min_translational_frequency = positive(dc, "min_translational_frequency", dc_key);
  l.min_end_effector_energy_fraction = number(dc, "min_end_effector_energy_fraction", dc_key);
  if (l.min_end_effector_energy_fraction < 0.0 || l.min_end_effector_energy_fraction > 1.0) {
    throw ConfigError(join(dc_key, "min_end_effector_energy_fraction"), "must lie in [0, 1]");
  }
  l.lower_bound = section(child(dc, "lower_bound", dc_key), join(dc_key, "lower_bound"));
  l.upper_bound = section(child(dc, "upper_bound", dc_key), join(dc_key, "upper_bound"));

  const std::string opt_key = join(prefix, "optimization");
  const YAML::Node opt = child(root, "optimization", prefix);
  OptimizerConfig& o = c.optimizer;
  o.algorithm = text(opt, "algorithm", opt_key);
  o.relative_tolerance = positive(opt, "relative_tolerance", opt_key);
  o.max_evaluations = static_cast<int>(positive(opt, "max_evaluations", opt_key));
  o.constraint_tolerance = positive(opt, "constraint_tolerance", opt_key);
  o.active_tolerance = positive(opt, "active_tolerance", opt_key);
  if (opt["time_budget"]) {  // optional: s of wall time per optimize_design call
    o.time_budget = positive(opt, "time_budget", opt_key);
  }
  const YAML::Node starts = sequence(opt, "start_points", opt_key);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    o.start_points.push_back(section(starts[i], indexed(join(opt_key, "start_points"), i)));
  }
  if (o.start_points.empty()) {
    throw ConfigError(join(opt_key, "start_points"), "needs at least one start point");
  }
  if (o.start_points.size() > kMaxStartPoints) {
    throw ConfigError(join(opt_key, "start_points"), "at most " + std::to_string(kMaxStartPoints) + " start points");
  }
  return c;
}

YAML::Node loadYamlFile(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path, std::string("cannot read YAML: ") + e.what());
  }
}

}  // namespace xystage_model
