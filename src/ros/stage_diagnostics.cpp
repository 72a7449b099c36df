#include "stereo_terrain_mapping/ros/stage_diagnostics.h"

namespace stm {

StageDiagnostics::StageDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name,
                                   const std::string& hardware_id, std::mutex* mutex, double period_s)
    : updater_(nh, pnh, node_name), mutex_(mutex) {
  updater_.setHardwareID(hardware_id);
  timer_ = nh.createWallTimer(ros::WallDuration(period_s), [this](const ros::WallTimerEvent&) {
    if (mutex_) {
      std::lock_guard<std::mutex> lock(*mutex_);
      updater_.force_update();
    } else {
      updater_.force_update();
    }
  });
}

}  // namespace stm
