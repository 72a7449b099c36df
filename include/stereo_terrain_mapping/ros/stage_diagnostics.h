// One stage's /diagnostics: a diagnostic_updater published on a wall-clock timer, so that it keeps reporting
// while no input arrives or a bag is paused (diagnostic_updater's own update() runs on ROS time and stops
// with a paused clock), with the stage's mutex held while its tasks read the counters. The same for every
// nodelet, instead of five copies of the timer and one stage on ROS time.
#pragma once

#include <mutex>
#include <string>

#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/node_handle.h>
#include <ros/wall_timer.h>

namespace stm {

class StageDiagnostics {
 public:
  // mutex: held while the tasks run (null when they read atomics only). period_s: wall-clock seconds.
  StageDiagnostics(ros::NodeHandle& nh, ros::NodeHandle& pnh, const std::string& node_name,
                   const std::string& hardware_id, std::mutex* mutex, double period_s = 0.5);

  void add(const std::string& task, const diagnostic_updater::TaskFunction& f) { updater_.add(task, f); }
  template <class T>
  void add(const std::string& task, T* owner, void (T::*f)(diagnostic_updater::DiagnosticStatusWrapper&)) {
    updater_.add(task, owner, f);
  }
  void setHardwareID(const std::string& id) { updater_.setHardwareID(id); }

 private:
  diagnostic_updater::Updater updater_;
  std::mutex* mutex_;
  ros::WallTimer timer_;
};

}  // namespace stm
