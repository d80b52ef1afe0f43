#include "xystage_model/config.h"

#include <array>
#include <map>
#include <vector>

#include "xystage_params/config_error.h"

namespace xystage_model {
namespace {
using xystage_params::element;
using xystage_params::Section;

HingeSection readSection(const Section& s) {
  HingeSection h;
  s.get("hinge_length", h.length);
  s.get("hinge_width", h.width);
  s.get("hinge_thickness", h.thickness);
  return h;
}

Eigen::Vector3d vector3(const Section& s, const std::string& key, const std::string& field = "") {
  std::array<double, 3> v{};
  s.get(key, v, field);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

/// [center_x, center_y, size_x, size_y] in m; the box's depth is the plate thickness (= hinge width).
Box rectangle(const Section& s, const std::string& key, const std::string& field, double sign) {
  std::array<double, 4> r{};
  s.get(key, r, field);
  Box box;
  box.center = Eigen::Vector3d(r[0], r[1], 0.0);
  box.size = Eigen::Vector3d(r[2], r[3], 0.0);
  box.depth_is_hinge_width = true;
  box.sign = sign;
  return box;
}
}  // namespace

void ModelConfig::validate() const {
  using xystage_params::nested;
  nested("parameters.material.", [&] { parameters.material.validate(); });
  nested("parameters.section.", [&] { parameters.section.validate(); });
  nested("design.", [&] { design.validate(); });
  nested("optimizer.", [&] { optimizer.validate(); });
}

Mechanism loadMechanism(const xystage_params::ParamTree& tree, const std::string& path) {
  if (tree.find(path) == nullptr) {
    throw xystage_params::ParamError(
        tree.describe(path, false) + ": missing (load config/stage_geometry.yaml into the node's namespace)",
        {tree.fullKey(path)});
  }
  xystage_params::Bindings b;
  const Section g = tree.section(path, &b);

  std::map<std::string, int> index;
  std::vector<Body> bodies;
  const int body_count = g.size("bodies");
  for (int i = 0; i < body_count; ++i) {
    const std::string name = element("bodies", i);
    const Section s = g.child(name, name + ".");
    Body body;
    s.get("name", body.name);
    index.emplace(body.name, i);  // a duplicate is refused by the Mechanism, naming both fields
    const int boxes = s.size("boxes");
    for (int j = 0; j < boxes; ++j) {
      body.boxes.push_back(rectangle(s, element("boxes", j), element(name + ".boxes", j), 1.0));
    }
    if (s.has("holes")) {  // holes follow the boxes in Body::boxes
      const int holes = s.size("holes");
      for (int j = 0; j < holes; ++j) {
        const int k = static_cast<int>(body.boxes.size());
        body.boxes.push_back(rectangle(s, element("holes", j), element(name + ".boxes", k), -1.0));
      }
    }
    bodies.push_back(body);
  }
  // Body names -> indices (mapping, so refused here: the Mechanism only sees indices).
  const auto bodyRef = [&](const Section& s, const std::string& key, bool allow_ground) {
    std::string name;
    s.get(key, name);
    if (allow_ground && name == "ground") return Hinge::kGround;
    const auto it = index.find(name);
    if (it == index.end()) {
      s.fail(key, "unknown body '" + name + "' (one of bodies[]/name" + (allow_ground ? ", or ground)" : ")"));
    }
    return it->second;
  };

  std::vector<Hinge> hinges;
  const int hinge_count = g.size("hinges");
  for (int i = 0; i < hinge_count; ++i) {
    const std::string name = element("hinges", i);
    const Section s = g.child(name, name + ".");
    Hinge h;
    s.get("name", h.name);
    h.from = bodyRef(s, "from", true);
    h.to = bodyRef(s, "to", false);
    h.root = vector3(s, "root");
    h.orientation = rotationXYZ(vector3(s, "angles", name + ".orientation"));
    hinges.push_back(h);
  }

  std::vector<Input> inputs;
  const int input_count = g.size("inputs");
  for (int i = 0; i < input_count; ++i) {
    const std::string name = element("inputs", i);
    const Section s = g.child(name, name + ".");
    Input in;
    in.body = bodyRef(s, "body", false);
    in.direction = vector3(s, "direction");
    inputs.push_back(in);
  }
  // The stage's own rule (a Mechanism may have any number of inputs): one PZT per axis.
  if (inputs.size() != 2) {
    g.fail("inputs", "must list exactly two PZT inputs (x and y), got " + std::to_string(inputs.size()));
  }
  const int end_effector = bodyRef(g, "end_effector", false);
  try {
    return Mechanism(bodies, hinges, end_effector, inputs);
  } catch (const xystage_params::ConfigError& e) {
    throw tree.explain(e, b);
  }
}

ModelConfig loadModelConfig(const xystage_params::ParamTree& tree, const std::string& path) {
  xystage_params::Bindings b;
  const Section root = tree.section(path, &b);
  ModelConfig c;
  const Section mat = root.child("material", "parameters.material.");
  Material& m = c.parameters.material;
  mat.get("youngs_modulus", m.youngs_modulus);
  mat.get("poisson_ratio", m.poisson_ratio);
  mat.get("density", m.density);
  mat.get("yield_strength", m.yield_strength);
  c.parameters.section = readSection(root.child("design", "parameters.section."));
  bool shear = true;
  root.get("shear_terms", shear, "parameters.shear");
  c.parameters.shear = shear ? ShearTerms::kIncluded : ShearTerms::kNeglected;

  const Section dc = root.child("design_checks", "design.limits.");
  const Section pzt = dc.child("actuator", "design.actuator.");
  Actuator& a = c.design.actuator;
  pzt.get("stiffness", a.stiffness);
  pzt.get("nominal_stroke", a.nominal_stroke);
  pzt.get("preload", a.preload);
  pzt.get("push_force", a.push_force);
  DesignLimits& l = c.design.limits;
  dc.get("safety_factor", l.safety_factor);
  dc.get("stress_concentration_factor", l.stress_concentration_factor);
  dc.get("min_workspace", l.min_workspace);
  dc.get("max_force_fraction", l.max_force_fraction);
  dc.get("min_frequency_ratio", l.min_frequency_ratio);
  dc.get("min_length_over_thickness", l.min_length_over_thickness);
  dc.get("min_translational_frequency", l.min_translational_frequency);
  dc.get("min_end_effector_energy_fraction", l.min_end_effector_energy_fraction);
  l.lower_bound = readSection(dc.child("lower_bound"));
  l.upper_bound = readSection(dc.child("upper_bound"));

  const Section opt = root.child("optimization", "optimizer.");
  OptimizerConfig& o = c.optimizer;
  opt.get("algorithm", o.algorithm);
  opt.get("relative_tolerance", o.relative_tolerance);
  opt.get("max_evaluations", o.max_evaluations);
  opt.get("constraint_tolerance", o.constraint_tolerance);
  opt.get("active_tolerance", o.active_tolerance);
  opt.optional("time_budget", o.time_budget);  // s of wall time per optimize_design call
  const int starts = opt.size("start_points");
  for (int i = 0; i < starts; ++i) {
    const std::string name = element("start_points", i);
    o.start_points.push_back(readSection(opt.child(name, "optimizer." + name + ".")));
  }
  tree.validate(c, b);
  return c;
}

xystage_params::YamlParams modelFiles(const std::string& geometry_file, const std::string& model_file) {
  xystage_params::YamlParams p;
  p.load(model_file);
  p.load(geometry_file, "", "stage_geometry");
  return p;
}

}  // namespace xystage_model
