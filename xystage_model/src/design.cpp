// The design checks of Sec. IV.A at one design point (evaluateDesign) and their normalised form; the
// optimiser is in design_optimizer.cpp, the configs' rules in design_config.cpp.
#include "xystage_model/design.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace xystage_model {
namespace {
constexpr double kSatisfiedRelativeTolerance = 1e-6;

ConstraintResult upperLimit(const std::string& name, double value, double limit, const std::string& unit) {
  ConstraintResult c;
  c.name = name;
  c.value = value;
  c.limit = limit;
  c.unit = unit;
  c.satisfied = value <= limit + kSatisfiedRelativeTolerance * std::abs(limit);
  return c;
}

// "value >= limit" is stated as "-value <= -limit" (the DesignConstraint convention).
ConstraintResult lowerLimit(const std::string& name, double value, double limit, const std::string& unit) {
  return upperLimit(name, -value, -limit, unit);
}
}  // namespace

DesignEvaluation evaluateDesign(const Mechanism& mechanism, const ModelParameters& parameters,
                                const DesignConfig& config) {
  config.validate();
  const StageModel model(mechanism, parameters);
  const HingeSection& s = parameters.section;
  const Material& mat = parameters.material;
  const DesignLimits& lim = config.limits;
  const Actuator& pzt = config.actuator;
  DesignEvaluation ev;
  ev.section = s;

  const int ee = mechanism.endEffector();
  ev.output_stiffness = model.outputStiffness(ee).diagonal();
  ev.input_output = model.inputOutputCompliance();

  ev.stage_modes = stageModes(model.modes(), lim.min_end_effector_energy_fraction);
  for (const Mode& m : ev.stage_modes) {
    ev.natural_frequencies.push_back(m.frequency);
  }
  const double min_fraction = lim.min_end_effector_energy_fraction;
  const Mode* translational = lowestMode(ev.stage_modes, {Motion::kX, Motion::kY}, min_fraction);
  const Mode* rotational =
      lowestMode(ev.stage_modes, {Motion::kThetaX, Motion::kThetaY, Motion::kThetaZ}, min_fraction);
  ev.translational_frequency = translational ? translational->frequency : 0.0;
  ev.rotational_frequency = rotational ? rotational->frequency : 0.0;

  // Eq. (34) per input: the PZT pushes its input body against the stage's stiffness along the input.
  std::vector<Eigen::VectorXd> axis_loads;
  ev.workspace = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < 2; ++k) {
    const double compliance = model.inputCompliance(k);
    const double stiffness = 1.0 / compliance;
    const double stroke = (pzt.stiffness * pzt.nominal_stroke - pzt.preload) / (stiffness + pzt.stiffness);
    const double force = stiffness * stroke;
    const double transmission = ev.input_output.direct(k, k) / compliance;  // end-effector per input motion
    if (k == 0) {
      ev.input_stiffness = stiffness;
      ev.input_stroke = stroke;
    }
    ev.workspace = std::min(ev.workspace, stroke * transmission);
    ev.max_driving_force = std::max(ev.max_driving_force, force);
    const Input& in = mechanism.inputs()[k];
    Eigen::VectorXd load = Eigen::VectorXd::Zero(mechanism.dof());
    load.segment<3>(6 * in.body) = force * in.direction;
    axis_loads.push_back(load);
  }

  // Eq. (33), sigma = M / W, with M the largest in-plane bending moment of any hinge (at either end) at
  // full stroke; for a guided leaf this is 3 delta E t / l^2. W = b t^2 / 6. Load cases: each axis alone
  // (the paper's case) and both axes together (the corner of the workspace).
  const Matrix6d k0 = hingeStiffness(s, mat, parameters.shear);
  const std::vector<Eigen::VectorXd> cases{axis_loads[0], axis_loads[1], axis_loads[0] + axis_loads[1]};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const Eigen::VectorXd q = model.statics(cases[c]);
    double case_moment = 0.0;
    for (std::size_t h = 0; h < mechanism.hinges().size(); ++h) {
      const Vector6d deflection = model.hingeDeflection(q, h);
      const Vector6d wrench = k0 * deflection;  // at the tip, hinge frame
      const double moment = std::max(std::abs(wrench(5)), std::abs(wrench(5) + s.length * wrench(1)));
      ev.max_hinge_deflection = std::max(ev.max_hinge_deflection, std::abs(deflection(1)));
      if (moment > case_moment) {
        case_moment = moment;
        if (c == 2) {
          ev.most_stressed_hinge = mechanism.hinges()[h].name;
        }
      }
    }
    const double stress = 6.0 * case_moment / (s.width * s.thickness * s.thickness);
    if (c < 2) {
      ev.single_axis_stress = std::max(ev.single_axis_stress, stress);
    }
    ev.nominal_stress = std::max(ev.nominal_stress, stress);
  }
  ev.max_stress = lim.stress_concentration_factor * ev.nominal_stress;
  ev.allowable_stress = mat.yield_strength / lim.safety_factor;

  const double ratio = ev.translational_frequency > 0.0 ? ev.rotational_frequency / ev.translational_frequency : 0.0;
  ev.constraints = {
      upperLimit("max_stress", ev.max_stress, ev.allowable_stress, "Pa"),
      lowerLimit("workspace", ev.workspace, lim.min_workspace, "m"),
      upperLimit("max_driving_force", ev.max_driving_force, lim.max_force_fraction * pzt.push_force, "N"),
      lowerLimit("frequency_ratio", ratio, lim.min_frequency_ratio, "1"),
      lowerLimit("l_over_t", s.length / s.thickness, lim.min_length_over_thickness, "1"),
      lowerLimit("translational_frequency", ev.translational_frequency, lim.min_translational_frequency, "Hz"),
      lowerLimit("hinge_length_min", s.length, lim.lower_bound.length, "m"),
      upperLimit("hinge_length_max", s.length, lim.upper_bound.length, "m"),
      lowerLimit("hinge_width_min", s.width, lim.lower_bound.width, "m"),
      upperLimit("hinge_width_max", s.width, lim.upper_bound.width, "m"),
      lowerLimit("hinge_thickness_min", s.thickness, lim.lower_bound.thickness, "m"),
      upperLimit("hinge_thickness_max", s.thickness, lim.upper_bound.thickness, "m"),
  };
  ev.feasible =
      std::all_of(ev.constraints.begin(), ev.constraints.end(), [](const ConstraintResult& c) { return c.satisfied; });
  return ev;
}

std::vector<double> normalisedConstraints(const DesignEvaluation& ev, const DesignConfig& config) {
  const DesignLimits& lim = config.limits;
  const double ratio = ev.translational_frequency > 0.0 ? ev.rotational_frequency / ev.translational_frequency : 0.0;
  return {
      ev.max_stress / ev.allowable_stress - 1.0,
      1.0 - ev.workspace / lim.min_workspace,
      ev.max_driving_force / (lim.max_force_fraction * config.actuator.push_force) - 1.0,
      1.0 - ratio / lim.min_frequency_ratio,
      1.0 - ev.section.length / ev.section.thickness / lim.min_length_over_thickness,
      1.0 - ev.translational_frequency / lim.min_translational_frequency,
  };
}

}  // namespace xystage_model
