// Helpers for the YAML readers (parameters, controllers, scenarios): every
// error names the file, the line and the key.
#pragma once

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace trms {

// Parses a YAML file; throws InputError with file:line on a syntax error, and
// on an empty file.
YAML::Node LoadYamlFile(const std::string& path);

// "file:line" of a node (1-based line), or "file" when the node has no mark.
std::string YamlWhere(const std::string& path, const YAML::Node& node);

// A finite number; throws InputError naming file:line, key and the value.
double YamlNumber(const std::string& path, const YAML::Node& node, const std::string& key);

// A list of finite numbers (a YAML sequence); throws as YamlNumber.
std::vector<double> YamlNumbers(const std::string& path, const YAML::Node& node,
                                const std::string& key);

// Throws InputError if `map` has a key outside `allowed`.
void YamlRejectUnknownKeys(const std::string& path, const YAML::Node& map,
                           const std::vector<std::string>& allowed, const std::string& where);

}  // namespace trms
