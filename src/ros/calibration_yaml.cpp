#include "stereo_terrain_mapping/ros/calibration_yaml.h"

#include <stdexcept>

#include <xmlrpcpp/XmlRpcException.h>
#include <yaml-cpp/yaml.h>

#include "stereo_terrain_mapping/core/common/rotation.h"

namespace stm {
namespace {

Eigen::Vector3d vec3(const YAML::Node& n, const std::string& what) {
  if (!n || !n.IsSequence() || n.size() != 3) throw std::runtime_error(what + ": expected a list of 3 numbers");
  return {n[0].as<double>(), n[1].as<double>(), n[2].as<double>()};
}

double xmlDouble(XmlRpc::XmlRpcValue& v, const std::string& what) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  throw std::runtime_error(what + ": expected a number");
}

Eigen::Vector3d xmlVec3(XmlRpc::XmlRpcValue& v, const std::string& what) {
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() != 3)
    throw std::runtime_error(what + ": expected a list of 3 numbers");
  return {xmlDouble(v[0], what + "[0]"), xmlDouble(v[1], what + "[1]"), xmlDouble(v[2], what + "[2]")};
}

const StaticTransform& find(const HeadCalibration& c, const std::string& parent, const std::string& child) {
  for (const StaticTransform& t : c.transforms)
    if (t.parent == parent && t.child == child) return t;
  throw std::runtime_error("calibration has no transform " + parent + " -> " + child);
}

}  // namespace

HeadCalibration loadCalibrationYaml(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("cannot read calibration " + path + ": " + e.what());
  }
  HeadCalibration c;
  const YAML::Node list = root["static_transforms"];
  if (!list || !list.IsSequence()) throw std::runtime_error(path + ": missing list 'static_transforms'");
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string what = path + ": static_transforms[" + std::to_string(i) + "]";
    StaticTransform t;
    if (!list[i]["parent"] || !list[i]["child"]) throw std::runtime_error(what + ": needs parent and child");
    t.parent = list[i]["parent"].as<std::string>();
    t.child = list[i]["child"].as<std::string>();
    t.T_parent_child = transformFromXyzRpy(vec3(list[i]["xyz"], what + ".xyz"), vec3(list[i]["rpy"], what + ".rpy"));
    c.transforms.push_back(t);
  }
  if (root["ptu_pan_to_tilt_xyz"]) c.pan_to_tilt_m = vec3(root["ptu_pan_to_tilt_xyz"], path + ": ptu_pan_to_tilt_xyz");
  return c;
}

std::vector<StaticTransform> staticTransformsFromXmlRpc(XmlRpc::XmlRpcValue& list) {
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray) throw std::runtime_error("static_transforms: expected a list");
  std::vector<StaticTransform> out;
  for (int i = 0; i < list.size(); ++i) {
    const std::string what = "static_transforms[" + std::to_string(i) + "]";
    XmlRpc::XmlRpcValue& e = list[i];
    if (e.getType() != XmlRpc::XmlRpcValue::TypeStruct || !e.hasMember("parent") || !e.hasMember("child") ||
        !e.hasMember("xyz") || !e.hasMember("rpy"))
      throw std::runtime_error(what + ": needs parent, child, xyz and rpy");
    // XmlRpcValue's casts throw XmlRpcException, no std::exception, on a wrong type: check each key's type
    // first and name it (a numeric `parent: 1` took the manager down).
    for (const char* key : {"parent", "child"})
      if (e[key].getType() != XmlRpc::XmlRpcValue::TypeString)
        throw std::runtime_error(what + "." + key + ": expected a frame name (a string)");
    StaticTransform t;
    t.parent = static_cast<std::string>(e["parent"]);
    t.child = static_cast<std::string>(e["child"]);
    t.T_parent_child = transformFromXyzRpy(xmlVec3(e["xyz"], what + ".xyz"), xmlVec3(e["rpy"], what + ".rpy"));
    out.push_back(t);
  }
  return out;
}

bool headCalibrationFromParams(const ros::NodeHandle& pnh, HeadCalibration* calibration, std::string* why) {
  XmlRpc::XmlRpcValue list;
  if (!pnh.getParam("static_transforms", list)) {
    *why = "no " + pnh.getNamespace() + "/static_transforms (load config/calibration.yaml into the nodelet)";
    return false;
  }
  try {
    HeadCalibration c;
    c.transforms = staticTransformsFromXmlRpc(list);
    std::vector<double> o;
    if (pnh.getParam("ptu_pan_to_tilt_xyz", o) && o.size() == 3) c.pan_to_tilt_m = Eigen::Vector3d(o[0], o[1], o[2]);
    *calibration = c;
    return true;
  } catch (const std::exception& e) {
    *why = std::string("calibration unusable: ") + e.what();
    return false;
  } catch (const XmlRpc::XmlRpcException& e) {
    *why = "calibration unusable: " + e.getMessage();
    return false;
  }
}

CameraHeadConfig cameraHeadFromCalibration(const HeadCalibration& c) {
  CameraHeadConfig h;
  h.T_base_ptu_base = find(c, "base_link", "ptu_base_link").T_parent_child;
  h.T_ptu_tilt_camera = find(c, "ptu_tilt_link", "camera_link").T_parent_child;
  h.T_camera_left_optical = find(c, "camera_link", "camera_left_optical_frame").T_parent_child;
  h.T_camera_right_optical = find(c, "camera_link", "camera_right_optical_frame").T_parent_child;
  h.pan_to_tilt_m = c.pan_to_tilt_m;
  return h;
}

}  // namespace stm
