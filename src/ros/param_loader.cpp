#include "planetary_perception/ros/param_loader.h"

#include <ros/ros.h>

namespace planetary_perception::glue {

YAML::Node toYaml(const XmlRpc::XmlRpcValue& value_in) {
  XmlRpc::XmlRpcValue value = value_in;  // XmlRpcValue's accessors are not const
  switch (value.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return YAML::Node(static_cast<bool>(value));
    case XmlRpc::XmlRpcValue::TypeInt:
      return YAML::Node(static_cast<int>(value));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      // Keep a double written as 1.0 readable as a double, and never lose digits.
      YAML::Emitter out;
      out.SetDoublePrecision(17);
      out << static_cast<double>(value);
      return YAML::Load(out.c_str());
    }
    case XmlRpc::XmlRpcValue::TypeString:
      return YAML::Node(static_cast<std::string>(value));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node node(YAML::NodeType::Sequence);
      for (int i = 0; i < value.size(); ++i) node.push_back(toYaml(value[i]));
      return node;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node node(YAML::NodeType::Map);
      for (auto it = value.begin(); it != value.end(); ++it) node[it->first] = toYaml(it->second);
      return node;
    }
    default:
      throw ConfigError("parameter of a type configuration cannot hold (date, binary or invalid)");
  }
}

YAML::Node privateParameters(const ros::NodeHandle& pnh) {
  XmlRpc::XmlRpcValue all;
  if (!pnh.getParam(pnh.getNamespace(), all) || all.getType() != XmlRpc::XmlRpcValue::TypeStruct)
    return YAML::Node(YAML::NodeType::Map);
  return toYaml(all);
}

int runNode(const std::function<void()>& body) {
  // Keeps the node up while the body unwinds: when the last NodeHandle goes, roscpp shuts down
  // and takes rosconsole with it, and the ROS_FATAL below would print nothing.
  ros::NodeHandle keep_alive;
  try {
    body();
    return 0;
  } catch (const ConfigError& e) {
    ROS_FATAL("%s: invalid configuration: %s", ros::this_node::getName().c_str(), e.what());
  } catch (const std::exception& e) {
    ROS_FATAL("%s: cannot start: %s", ros::this_node::getName().c_str(), e.what());
  }
  return 1;
}

}  // namespace planetary_perception::glue
