// Conversions between xystage_msgs and the ROS-free model core.
#pragma once

#include <xystage_msgs/DesignEvaluation.h>
#include <xystage_msgs/DesignParameters.h>
#include <xystage_msgs/Material.h>
#include <xystage_msgs/Mode.h>

#include "xystage_model/design.h"
#include "xystage_model/stage_model.h"

namespace xystage_model {
/// True when every field is zero (the services' "use the configured material / bounds").
bool isZero(const xystage_msgs::Material& material);
bool isZero(const xystage_msgs::DesignParameters& design);

Material fromMsg(const xystage_msgs::Material& material);
HingeSection fromMsg(const xystage_msgs::DesignParameters& design);
xystage_msgs::DesignParameters toMsg(const HingeSection& section);
xystage_msgs::Mode toMsg(const Mode& mode);
xystage_msgs::DesignEvaluation toMsg(const DesignEvaluation& evaluation);

}  // namespace xystage_model
