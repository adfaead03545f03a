#include "trms/yaml_util.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include <yaml-cpp/eventhandler.h>

#include "trms/errors.h"
#include "trms/io.h"

namespace trms {

namespace {
// Counts documents and remembers where the last one starts; ignores the rest.
struct DocumentCounter : YAML::EventHandler {
  int documents = 0;
  YAML::Mark last_start;
  void OnDocumentStart(const YAML::Mark& m) override {
    ++documents;
    last_start = m;
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};
}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  const std::string text = ReadFile(path);
  CheckNestingDepth(text, path, /*yaml=*/true);
  YAML::Node root;
  try {
    root = YAML::Load(text);
    // One document: a second one after '---' would be silently ignored.
    // Not YAML::LoadAll: on a stray flow terminator (",1]") yaml-cpp 0.7's
    // parser reports empty documents without end (found by fuzzing), so at
    // most two documents are asked for.
    if (root && !root.IsNull()) {
      std::istringstream in(text);
      YAML::Parser parser(in);
      DocumentCounter counter;
      for (int i = 0; i < 2 && parser.HandleNextDocument(counter); ++i) {
      }
      if (counter.documents > 1) {
        const YAML::Mark& m = counter.last_start;
        throw InputError(path + (m.line >= 0 ? ":" + std::to_string(m.line + 1) : std::string()) +
                         ": a second YAML document (after '---'): one document per file");
      }
    }
  } catch (const YAML::Exception& e) {
    throw InputError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " +
                     Printable(e.msg));
  }
  if (!root || root.IsNull()) throw InputError(path + ": empty file");
  return root;
}

std::string YamlWhere(const std::string& path, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return path;
  return path + ":" + std::to_string(mark.line + 1);
}

double YamlNumber(const std::string& path, const YAML::Node& node, const std::string& key) {
  if (!node || !node.IsScalar()) {
    throw InputError(YamlWhere(path, node) + ": " + key + ": expected a number");
  }
  const std::string text = node.Scalar();
  // YAML's spellings of the non-finite floats.
  for (const char* nf : {".nan", ".NaN", ".NAN", ".inf", ".Inf", ".INF", "-.inf", "-.Inf", "-.INF",
                         "+.inf", "nan", "inf", "-inf"}) {
    if (text == nf) {
      throw InputError(YamlWhere(path, node) + ": " + key + " = '" + text + "': not finite");
    }
  }
  const std::string shown = Printable(text);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0') {
    throw InputError(YamlWhere(path, node) + ": " + key + " = '" + shown + "': not a number");
  }
  if (!std::isfinite(v)) {
    throw InputError(YamlWhere(path, node) + ": " + key + " = '" + shown + "': not finite");
  }
  return v;
}

std::vector<double> YamlNumbers(const std::string& path, const YAML::Node& node,
                                const std::string& key) {
  if (!node || !node.IsSequence()) {
    throw InputError(YamlWhere(path, node) + ": " + key + ": expected a list of numbers");
  }
  std::vector<double> out;
  for (size_t i = 0; i < node.size(); ++i) {
    out.push_back(YamlNumber(path, node[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

void YamlRejectUnknownKeys(const std::string& path, const YAML::Node& map,
                           const std::vector<std::string>& allowed, const std::string& where) {
  if (!map.IsMap()) throw InputError(YamlWhere(path, map) + ": " + where + ": expected a map");
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) {
      throw InputError(YamlWhere(path, kv.first) + ": " + where + ": a key must be a name");
    }
    const std::string key = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      std::string known;
      for (const auto& a : allowed) known += (known.empty() ? "" : ", ") + a;
      throw InputError(YamlWhere(path, kv.first) + ": " + where + ": unknown key '" +
                       Printable(key) + "' (allowed: " + known + ")");
    }
  }
}

}  // namespace trms
