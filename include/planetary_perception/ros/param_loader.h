// Loading a node's private parameters into the core config structs, with the same checks as the
// config files: the private namespace is converted to YAML and read by a ConfigReader, so a
// misspelt parameter or a bad value stops the node with a message naming it.
#pragma once

#include <functional>
#include <string>

#include <ros/node_handle.h>
#include <xmlrpcpp/XmlRpcValue.h>
#include <yaml-cpp/yaml.h>

#include "planetary_perception/common/config.h"

namespace planetary_perception::glue {

/// XmlRpc (ROS parameter server) value to YAML. Throws ConfigError for a value YAML cannot hold.
YAML::Node toYaml(const XmlRpc::XmlRpcValue& value);

/// All parameters under the node handle's namespace (e.g. "~") as one YAML map; empty map if none.
YAML::Node privateParameters(const ros::NodeHandle& pnh);

/// Reads Config::fromConfig(reader) from the private parameters and rejects unknown keys.
/// Throws ConfigError; keys are named as ROS parameters (/node/key/sub).
template <typename Config>
Config loadConfig(const ros::NodeHandle& pnh) {
  ConfigReader reader(privateParameters(pnh), pnh.getNamespace(), '/');
  Config config = Config::fromConfig(reader);
  reader.finish();
  return config;
}

/// Runs a node's body, turning a ConfigError (or any other exception escaping start-up) into
/// ROS_FATAL and exit code 1, so that a bad parameter stops the node with its name.
int runNode(const std::function<void()>& body);

}  // namespace planetary_perception::glue
