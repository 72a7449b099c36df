// A nodelet manager for the tests: `nodelet manager`'s ROS API (~load_nodelet, ~unload_nodelet, ~list, bonds
// with the `nodelet load` processes), whose factory creates the test-only probes itself and every other
// type through pluginlib. The probes then share a manager with the production nodelets without being
// exported from the package, which an installed package must not carry.
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <bondcpp/bond.h>
#include <nodelet/NodeletList.h>
#include <nodelet/NodeletLoad.h>
#include <nodelet/NodeletUnload.h>
#include <nodelet/loader.h>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>

#include "pointer_probe_nodelets.h"

namespace {

class TestManager {
 public:
  TestManager()
      : plugins_("nodelet", "nodelet::Nodelet"),
        loader_([this](const std::string& type) { return create(type); }),
        nh_("~") {
    load_ = nh_.advertiseService("load_nodelet", &TestManager::loadCb, this);
    unload_ = nh_.advertiseService("unload_nodelet", &TestManager::unloadCb, this);
    list_ = nh_.advertiseService("list", &TestManager::listCb, this);
  }

 private:
  boost::shared_ptr<nodelet::Nodelet> create(const std::string& type) {
    if (auto probe = stm_test::makeProbeNodelet(type)) return probe;
    return plugins_.createInstance(type);
  }

  bool loadCb(nodelet::NodeletLoad::Request& req, nodelet::NodeletLoad::Response& res) {
    nodelet::M_string remappings;
    for (size_t i = 0; i < req.remap_source_args.size() && i < req.remap_target_args.size(); ++i)
      remappings[ros::names::resolve(req.remap_source_args[i])] = ros::names::resolve(req.remap_target_args[i]);
    res.success = loader_.load(req.name, req.type, remappings, req.my_argv);
    if (res.success && !req.bond_id.empty()) {
      // As `nodelet manager` does: the nodelet lives as long as its `nodelet load` process.
      auto bond = std::make_shared<bond::Bond>(nh_.getNamespace() + "/bond", req.bond_id);
      const std::string name = req.name;
      bond->setBrokenCallback([this, name] { loader_.unload(name); });
      bond->start();
      std::lock_guard<std::mutex> lock(mutex_);
      bonds_[req.name] = bond;
    }
    return true;
  }

  bool unloadCb(nodelet::NodeletUnload::Request& req, nodelet::NodeletUnload::Response& res) {
    res.success = loader_.unload(req.name);
    std::lock_guard<std::mutex> lock(mutex_);
    bonds_.erase(req.name);
    return true;
  }

  bool listCb(nodelet::NodeletList::Request&, nodelet::NodeletList::Response& res) {
    res.nodelets = loader_.listLoadedNodelets();
    return true;
  }

  pluginlib::ClassLoader<nodelet::Nodelet> plugins_;
  nodelet::Loader loader_;
  ros::NodeHandle nh_;
  ros::ServiceServer load_, unload_, list_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<bond::Bond>> bonds_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "test_nodelet_manager");
  TestManager manager;
  ros::spin();
  return 0;
}
