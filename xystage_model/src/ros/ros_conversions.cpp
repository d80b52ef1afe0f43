#include "xystage_model/ros/ros_conversions.h"

#include <string>


namespace xystage_model {
bool isZero(const xystage_msgs::Material& m) {
  return m.youngs_modulus == 0.0 && m.poisson_ratio == 0.0 && m.density == 0.0 && m.yield_strength == 0.0;
}

bool isZero(const xystage_msgs::DesignParameters& d) {
  return d.hinge_length == 0.0 && d.hinge_width == 0.0 && d.hinge_thickness == 0.0;
}

Material fromMsg(const xystage_msgs::Material& m) {
  Material out;
  out.youngs_modulus = m.youngs_modulus;
  out.poisson_ratio = m.poisson_ratio;
  out.density = m.density;
  out.yield_strength = m.yield_strength;
  return out;
}

HingeSection fromMsg(const xystage_msgs::DesignParameters& d) {
  return {d.hinge_length, d.hinge_width, d.hinge_thickness};
}

xystage_msgs::DesignParameters toMsg(const HingeSection& s) {
  xystage_msgs::DesignParameters d;
  d.hinge_length = s.length;
  d.hinge_width = s.width;
  d.hinge_thickness = s.thickness;
  return d;
}

xystage_msgs::Mode toMsg(const Mode& mode) {
  xystage_msgs::Mode m;
  m.frequency = mode.frequency;
  m.dominant_motion = motionName(mode.dominant_motion);
  for (int i = 0; i < 6; ++i) {
    m.end_effector_shape[i] = mode.end_effector_shape(i);
  }
  return m;
}

xystage_msgs::DesignEvaluation toMsg(const DesignEvaluation& ev) {
  xystage_msgs::DesignEvaluation m;
  m.design = toMsg(ev.section);
  for (int i = 0; i < 6; ++i) {
    m.output_stiffness[i] = ev.output_stiffness(i);
  }
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 2; ++c) {
      m.input_output_compliance[2 * r + c] = ev.input_output.direct(r, c);
    }
  }
  m.natural_frequencies = ev.natural_frequencies;
  m.translational_frequency = ev.translational_frequency;
  m.rotational_frequency = ev.rotational_frequency;
  m.max_stress = ev.max_stress;
  m.nominal_stress = ev.nominal_stress;
  m.workspace = ev.workspace;
  m.max_driving_force = ev.max_driving_force;
  for (const ConstraintResult& c : ev.constraints) {
    xystage_msgs::DesignConstraint dc;
    dc.name = c.name;
    dc.value = c.value;
    dc.limit = c.limit;
    dc.unit = c.unit;
    dc.satisfied = c.satisfied;
    dc.active = c.active;
    m.constraints.push_back(dc);
  }
  m.feasible = ev.feasible;
  return m;
}

}  // namespace xystage_model
