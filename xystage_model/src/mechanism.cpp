#include "xystage_model/mechanism.h"

#include <cmath>
#include <map>
#include <stdexcept>

#include "xystage_params/config_error.h"

namespace xystage_model {
MassProperties Body::massProperties(double plate_thickness, double density) const {
  MassProperties out;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  struct Part {
    double mass;
    Eigen::Vector3d center;
    Eigen::Matrix3d inertia;  // about its own centre, base axes
  };
  std::vector<Part> parts;
  for (const Box& box : boxes) {
    Eigen::Vector3d size = box.size;
    if (box.depth_is_hinge_width) {
      size.z() = plate_thickness;
    }
    const double mass = box.sign * density * size.x() * size.y() * size.z();
    const Eigen::Vector3d sq = size.cwiseProduct(size);
    const Eigen::Vector3d local(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y());
    const Eigen::Matrix3d inertia = box.orientation * (mass / 12.0 * local).asDiagonal() * box.orientation.transpose();
    parts.push_back({mass, box.center, inertia});
    out.mass += mass;
    first_moment += mass * box.center;
  }
  if (!(out.mass > 0.0)) {
    throw std::invalid_argument("body '" + name + "' has no positive mass");
  }
  out.center = first_moment / out.mass;
  for (const Part& p : parts) {
    const Eigen::Vector3d d = p.center - out.center;
    out.inertia += p.inertia + p.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

// The geometry's rules, naming the fields of the data as the loader binds them to keys ("bodies[2].name",
// "hinges[0].to", "inputs[1].direction"): the loader reports them as the user's keys and file.
Mechanism::Mechanism(std::vector<Body> bodies, std::vector<Hinge> hinges, int end_effector, std::vector<Input> inputs)
    : bodies_(std::move(bodies)), hinges_(std::move(hinges)), end_effector_(end_effector), inputs_(std::move(inputs)) {
  using xystage_params::element;
  using xystage_params::require;
  using xystage_params::requireRelated;
  const int n = static_cast<int>(bodies_.size());
  require(n > 0, "bodies", "the mechanism has no bodies");
  std::map<std::string, int> names;
  for (int i = 0; i < n; ++i) {
    const Body& b = bodies_[i];
    const std::string field = element("bodies", i);
    require(!b.name.empty() && b.name != "ground", field + ".name", "'" + b.name + "' is empty or reserved");
    const auto [it, inserted] = names.emplace(b.name, i);
    requireRelated(inserted, {field + ".name", element("bodies", it->second) + ".name"},
                   "body name '" + b.name + "' is used twice");
    require(!b.boxes.empty(), field + ".boxes", "body '" + b.name + "' needs at least one box");
    for (std::size_t j = 0; j < b.boxes.size(); ++j) {
      const Box& box = b.boxes[j];
      require(box.size.x() > 0.0 && box.size.y() > 0.0 && box.center.allFinite(),
              element(field + ".boxes", static_cast<int>(j)), "sizes must be > 0 (and the centre finite)");
    }
  }
  for (std::size_t i = 0; i < hinges_.size(); ++i) {
    const Hinge& h = hinges_[i];
    const std::string field = element("hinges", static_cast<int>(i));
    require(h.to >= 0 && h.to < n, field + ".to", "body index out of range");
    require(h.from >= Hinge::kGround && h.from < n, field + ".from", "body index out of range");
    requireRelated(h.from != h.to, {field + ".from", field + ".to"}, "a hinge cannot join a body to itself");
    require(h.root.allFinite(), field + ".root", "must be finite");
    require((h.orientation.transpose() * h.orientation).isIdentity(1e-9), field + ".orientation",
            "the hinge axes must be orthonormal");
  }
  require(end_effector_ >= 0 && end_effector_ < n, "end_effector", "body index out of range");
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    Input& in = inputs_[i];
    const std::string field = element("inputs", static_cast<int>(i));
    require(in.body >= 0 && in.body < n, field + ".body", "body index out of range");
    require(in.direction.allFinite() && in.direction.norm() >= 1e-12, field + ".direction",
            "must be finite and not zero");
    in.direction.normalize();
  }
}

int Mechanism::bodyIndex(const std::string& name) const {
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    if (bodies_[i].name == name) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

Mechanism Mechanism::transformed(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) const {
  std::vector<Body> bodies = bodies_;
  for (Body& b : bodies) {
    for (Box& box : b.boxes) {
      box.center = rotation * box.center + translation;
      box.orientation = rotation * box.orientation;
    }
  }
  std::vector<Hinge> hinges = hinges_;
  for (Hinge& h : hinges) {
    h.root = rotation * h.root + translation;
    h.orientation = rotation * h.orientation;
  }
  std::vector<Input> inputs = inputs_;
  for (Input& in : inputs) {
    in.direction = rotation * in.direction;
  }
  return Mechanism(bodies, hinges, end_effector_, inputs);
}

Mechanism Mechanism::withFreedBase(const Box& base_box) const {
  std::vector<Body> bodies = bodies_;
  bodies.push_back(Body{"freed_base", {base_box}});
  const int base = static_cast<int>(bodies.size()) - 1;
  std::vector<Hinge> hinges = hinges_;
  for (Hinge& h : hinges) {
    if (h.from == Hinge::kGround) {
      h.from = base;
    }
  }
  return Mechanism(bodies, hinges, end_effector_, inputs_);
}

std::vector<MassProperties> bodyMassProperties(const Mechanism& mechanism, const ModelParameters& p) {
  std::vector<MassProperties> out;
  out.reserve(mechanism.bodies().size());
  for (const Body& b : mechanism.bodies()) {
    out.push_back(b.massProperties(p.section.width, p.material.density));
  }
  return out;
}

Eigen::MatrixXd assembleStiffness(const Mechanism& mechanism, const ModelParameters& p) {
  const std::vector<MassProperties> props = bodyMassProperties(mechanism, p);
  const Matrix6d k0 = hingeStiffness(p.section, p.material, p.shear);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(mechanism.dof(), mechanism.dof());
  for (const Hinge& h : mechanism.hinges()) {
    // Both bodies' motions are carried to the hinge tip; the hinge resists their difference there.
    const Eigen::Vector3d tip = h.tip(p.section.length);
    const Matrix6d j_to = screwTransform(tip - props[h.to].center, h.orientation);
    const Matrix6d kj_to = k0 * j_to.transpose();
    k.block<6, 6>(6 * h.to, 6 * h.to) += j_to * kj_to;  // Eq. (23)
    if (h.from != Hinge::kGround) {
      const Matrix6d j_from = screwTransform(tip - props[h.from].center, h.orientation);
      k.block<6, 6>(6 * h.from, 6 * h.from) += j_from * k0 * j_from.transpose();
      const Matrix6d coupling = j_from * kj_to;  // Eq. (28)
      k.block<6, 6>(6 * h.from, 6 * h.to) -= coupling;
      k.block<6, 6>(6 * h.to, 6 * h.from) -= coupling.transpose();
    }
  }
  return k;
}

Eigen::MatrixXd assembleMass(const Mechanism& mechanism, const ModelParameters& p) {
  const std::vector<MassProperties> props = bodyMassProperties(mechanism, p);
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(mechanism.dof(), mechanism.dof());
  for (std::size_t i = 0; i < props.size(); ++i) {
    double mass = props[i].mass;
    if (static_cast<int>(i) == mechanism.endEffector()) {
      mass += p.payload_mass;
    }
    m.block<3, 3>(6 * i, 6 * i) = mass * Eigen::Matrix3d::Identity();
    m.block<3, 3>(6 * i + 3, 6 * i + 3) = props[i].inertia;
  }
  return m;
}

}  // namespace xystage_model
