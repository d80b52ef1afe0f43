// model_node: serves the stiffness-matrix model of the stage (/xystage/model/...). A thin wrapper: it
// loads the geometry and model parameters from its private namespace, builds the core's StageModel
// once, and answers get_compliance, get_modes, compute_statics, evaluate_design and optimize_design.
// A bad request gets success = false and a reason; the node keeps serving. optimize_design (seconds per
// call) has its own callback queue served by its own thread, so the other services answer while it runs.
#include <cmath>
#include <sstream>
#include <string>

#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <xystage_msgs/ComputeStatics.h>
#include <xystage_msgs/EvaluateDesign.h>
#include <xystage_msgs/GetCompliance.h>
#include <xystage_msgs/GetModes.h>
#include <xystage_msgs/OptimizeDesign.h>

#include "xystage_model/config.h"
#include "xystage_model/design.h"
#include "xystage_model/ros/ros_conversions.h"
#include "xystage_model/stage_model.h"
#include "xystage_params/ros/ros_param_tree.h"

namespace xystage_model {
namespace {
constexpr unsigned kDefaultModeCount = 6;

bool finite(double v) {
  return std::isfinite(v);
}
}  // namespace

class ModelServer {
 public:
  /// Throws xystage_params::ParamError (naming the full key and its file) when the configuration is missing
  /// or malformed. `tree`: the private namespace, fetched once.
  ModelServer(ros::NodeHandle pnh, const xystage_params::ParamTree& tree)
      : pnh_(pnh),
        optimize_nh_(pnh),
        mechanism_(loadMechanism(tree, "stage_geometry")),
        config_(loadModelConfig(tree, "")),
        model_(mechanism_, config_.parameters) {
    services_.push_back(pnh_.advertiseService("get_compliance", &ModelServer::getCompliance, this));
    services_.push_back(pnh_.advertiseService("get_modes", &ModelServer::getModes, this));
    services_.push_back(pnh_.advertiseService("compute_statics", &ModelServer::computeStatics, this));
    services_.push_back(pnh_.advertiseService("evaluate_design", &ModelServer::evaluateDesign, this));
    // Only reads mechanism_ and config_ (const after construction), so it needs no lock against the others.
    optimize_nh_.setCallbackQueue(&optimize_queue_);
    services_.push_back(optimize_nh_.advertiseService("optimize_design", &ModelServer::optimizeDesign, this));
    optimize_spinner_.start();
    const HingeSection& s = config_.parameters.section;
    ROS_INFO("model: %zu bodies, %zu hinges, design l = %.4g m, b = %.4g m, t = %.4g m; serving in %s",
             mechanism_.bodies().size(), mechanism_.hinges().size(), s.length, s.width, s.thickness,
             pnh_.getNamespace().c_str());
  }

 private:
  int bodyOrEndEffector(const std::string& name, std::string& error) const {
    if (name.empty()) {
      return mechanism_.endEffector();
    }
    const int index = mechanism_.bodyIndex(name);
    if (index < 0) {
      error = "unknown body '" + name + "'";
    }
    return index;
  }

  // Material of a request: all zero = the configured one; otherwise it must be physical.
  bool requestMaterial(const xystage_msgs::Material& msg, Material& out, std::string& error) const {
    if (isZero(msg)) {
      out = config_.parameters.material;
      return true;
    }
    out = fromMsg(msg);
    try {
      out.validate();
    } catch (const std::invalid_argument& e) {
      error = std::string("material: ") + e.what();
      return false;
    }
    return true;
  }

  // A request's section must be valid and plausible (design.h: 1e-5 .. 1 m each, t < l).
  static bool requestSection(const xystage_msgs::DesignParameters& msg, const std::string& what, HingeSection& out,
                             std::string& error) {
    out = fromMsg(msg);
    try {
      out.validate();
    } catch (const std::invalid_argument& e) {
      error = what + ": " + e.what();
      return false;
    }
    error = implausibleSection(out, what);
    return error.empty();
  }

  bool getCompliance(xystage_msgs::GetCompliance::Request& req, xystage_msgs::GetCompliance::Response& res) {
    const int body = bodyOrEndEffector(req.body, res.message);
    if (body < 0) {
      res.success = false;
      return true;
    }
    const Matrix6d k = model_.outputStiffness(body);
    const Matrix6d c = model_.bodyCompliance(body);
    for (int r = 0; r < 6; ++r) {
      for (int col = 0; col < 6; ++col) {
        res.output_stiffness[6 * r + col] = k(r, col);
        res.output_compliance[6 * r + col] = c(r, col);
      }
    }
    const InputOutputCompliance io = model_.inputOutputCompliance();
    for (int r = 0; r < 2; ++r) {
      for (int col = 0; col < 2; ++col) {
        res.input_output_compliance[2 * r + col] = io.direct(r, col);
      }
    }
    res.theta_z_per_equal_force = io.theta_z_per_equal_force;
    res.success = true;
    return true;
  }

  bool getModes(xystage_msgs::GetModes::Request& req, xystage_msgs::GetModes::Response& res) {
    if (!finite(req.payload_mass) || req.payload_mass < 0.0) {
      res.success = false;
      res.message = "payload_mass must be finite and >= 0 kg (got " + std::to_string(req.payload_mass) + ")";
      return true;
    }
    ModelParameters p = config_.parameters;
    p.payload_mass = req.payload_mass;
    const std::vector<Mode> stage =
        stageModes(StageModel(mechanism_, p).modes(), config_.design.limits.min_end_effector_energy_fraction);
    const unsigned wanted = req.count == 0 ? kDefaultModeCount : req.count;
    for (std::size_t i = 0; i < stage.size() && i < wanted; ++i) {
      res.modes.push_back(toMsg(stage[i]));
    }
    if (res.modes.size() < wanted) {
      res.message = "only " + std::to_string(res.modes.size()) + " stage modes (end-effector kinetic-energy share >= " +
                    std::to_string(config_.design.limits.min_end_effector_energy_fraction) + ")";
    }
    res.success = true;
    return true;
  }

  bool computeStatics(xystage_msgs::ComputeStatics::Request& req, xystage_msgs::ComputeStatics::Response& res) {
    res.success = false;
    if (req.bodies.size() != req.wrenches.size()) {
      res.message = "bodies and wrenches differ in length (" + std::to_string(req.bodies.size()) + " vs " +
                    std::to_string(req.wrenches.size()) + ")";
      return true;
    }
    Eigen::VectorXd load = Eigen::VectorXd::Zero(mechanism_.dof());
    for (std::size_t i = 0; i < req.bodies.size(); ++i) {
      const int body = mechanism_.bodyIndex(req.bodies[i]);
      if (body < 0) {
        res.message = "unknown body '" + req.bodies[i] + "'";
        return true;
      }
      const geometry_msgs::Wrench& w = req.wrenches[i];
      Vector6d screw;
      screw << w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z;
      if (!screw.allFinite()) {
        res.message = "wrench " + std::to_string(i) + " has a non-finite component";
        return true;
      }
      load.segment<6>(6 * body) += screw;
    }
    std::vector<int> query;
    if (req.query_bodies.empty()) {
      query.push_back(mechanism_.endEffector());
    }
    for (const std::string& name : req.query_bodies) {
      const int body = mechanism_.bodyIndex(name);
      if (body < 0) {
        res.message = "unknown query body '" + name + "'";
        return true;
      }
      query.push_back(body);
    }
    const Eigen::VectorXd q = model_.statics(load);
    for (int body : query) {
      for (int k = 0; k < 6; ++k) {
        res.displacements.push_back(q(6 * body + k));
      }
    }
    res.success = true;
    return true;
  }

  bool evaluateDesign(xystage_msgs::EvaluateDesign::Request& req, xystage_msgs::EvaluateDesign::Response& res) {
    ModelParameters p = config_.parameters;
    res.success = requestSection(req.design, "design", p.section, res.message) &&
                  requestMaterial(req.material, p.material, res.message);
    if (!res.success) {
      return true;
    }
    try {
      res.evaluation = toMsg(xystage_model::evaluateDesign(mechanism_, p, config_.design));
    } catch (const std::exception& e) {
      res.success = false;
      res.message = e.what();
    }
    return true;
  }

  bool optimizeDesign(xystage_msgs::OptimizeDesign::Request& req, xystage_msgs::OptimizeDesign::Response& res) {
    res.success = false;
    ModelParameters p = config_.parameters;
    DesignConfig design = config_.design;
    OptimizerConfig optimizer = config_.optimizer;
    if (!requestMaterial(req.material, p.material, res.message)) {
      return true;
    }
    if (!isZero(req.lower_bound) || !isZero(req.upper_bound)) {
      if (!requestSection(req.lower_bound, "lower_bound", design.limits.lower_bound, res.message) ||
          !requestSection(req.upper_bound, "upper_bound", design.limits.upper_bound, res.message)) {
        return true;
      }
    }
    if (!req.start_points.empty()) {
      optimizer.start_points.clear();
      for (std::size_t i = 0; i < req.start_points.size(); ++i) {
        HingeSection s;
        if (!requestSection(req.start_points[i], "start_points[" + std::to_string(i) + "]", s, res.message)) {
          return true;
        }
        optimizer.start_points.push_back(s);
      }
    }
    try {  // the configs' rules (OptimizerConfig::validate: at most kMaxStartPoints, ...) refuse by throwing
      const OptimizationResult r = xystage_model::optimizeDesign(mechanism_, p, design, optimizer);
      res.algorithm = r.algorithm;
      res.evaluations = static_cast<uint32_t>(r.total_evaluations);
      std::ostringstream notes;  // NLopt failures and the time budget, appended to either answer
      for (std::size_t i = 0; i < r.runs.size(); ++i) {
        if (r.runs[i].failed) {
          notes << "; start point " << i << ": NLopt failed: " << r.runs[i].status;
        }
      }
      if (r.budget_exhausted) {
        notes << "; time budget of " << optimizer.time_budget << " s (optimization/time_budget) ran out after "
              << r.runs.size() << " of " << optimizer.start_points.size() << " start points";
      }
      if (r.best < 0) {
        res.message = "no start point reached a feasible design" + notes.str();
        return true;
      }
      const OptimizationRun& best = r.runs[r.best];
      res.optimum = toMsg(best.optimum);
      res.evaluation = toMsg(best.evaluation);
      res.converged = best.converged;
      res.active_constraints = best.active_constraints;
      std::ostringstream summary;
      summary << r.runs.size() << " start points; best " << best.evaluation.translational_frequency << " Hz ("
              << best.status << ")" << notes.str();
      res.message = summary.str();
      res.success = true;
    } catch (const std::exception& e) {
      res.message = e.what();
    }
    return true;
  }

  ros::NodeHandle pnh_;
  ros::NodeHandle optimize_nh_;  ///< pnh_'s namespace, callbacks on optimize_queue_
  ros::CallbackQueue optimize_queue_;
  ros::AsyncSpinner optimize_spinner_{1, &optimize_queue_};
  Mechanism mechanism_;
  ModelConfig config_;
  StageModel model_;
  std::vector<ros::ServiceServer> services_;
};

}  // namespace xystage_model

int main(int argc, char** argv) {
  ros::init(argc, argv, "model");
  // Outlives the server: destroying the last NodeHandle shuts roscpp (and its logging) down.
  ros::NodeHandle private_nh("~");
  try {
    // Defaults used (optimization/time_budget) are logged with their value.
    const xystage_params::ParamTree tree = xystage_params::fetchParamTree(private_nh, "model");
    xystage_model::ModelServer server(private_nh, tree);
    ros::spin();
  } catch (const xystage_params::ParamError& e) {
    // The full key with the file it came from (config_file beside each rosparam load, launch/model.launch).
    ROS_FATAL("model: refusing to start: %s", e.what());
    return 1;
  } catch (const std::exception& e) {
    ROS_FATAL("model: refusing to start: %s", e.what());
    return 1;
  }
  return 0;
}
