#include "pretouch/config/config_node.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace pretouch {

std::string SourceMark::str() const {
  std::ostringstream os;
  // Values from the command line (--set, --scene) carry a pseudo file in the working directory
  // so that their relative paths resolve there; name the option, not that path.
  const std::string name = fs::path(file).filename().string();
  const bool option = name.rfind("--", 0) == 0;
  os << (file.empty() ? "<config>" : option ? name : file);
  if (line > 0 && !option) os << ":" << line << ":" << column;
  return os.str();
}

std::string Diagnostic::format() const {
  std::string s = mark.str() + ": ";
  if (!key_path.empty()) s += key_path + ": ";
  return s + message;
}

namespace {
std::string joinDiagnostics(const std::vector<Diagnostic>& d) {
  std::string s;
  for (std::size_t i = 0; i < d.size(); ++i) s += (i ? "\n" : "") + d[i].format();
  return s.empty() ? "invalid configuration" : s;
}

SourceMark markOf(const YAML::Mark& m, const std::string& file, const SourceMark& fallback) {
  if (m.is_null() || m.line < 0) return fallback;
  return SourceMark{file, m.line + 1, m.column + 1};
}

// Limits that keep hostile or broken input from exhausting the stack or memory: yaml-cpp's
// parser recurses once per nesting level, and aliases can expand a small text exponentially.
constexpr std::size_t kMaxConfigBytes = 1 << 20;
constexpr int kMaxNesting = 64;
constexpr std::size_t kMaxNodes = 200000;

// Deepest nesting of flow collections and of block indentation, without parsing.
int nestingDepth(const std::string& text) {
  int flow = 0, deepest = 0;
  char quote = 0;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      line_start = i + 1;
      quote = 0;  // a quote left open is a syntax error the parser reports
      continue;
    }
    if (quote) {
      if (c == quote) quote = 0;
      continue;
    }
    if (c == '"' || c == '\'')
      quote = c;
    else if (c == '#')
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
    else if (c == '[' || c == '{')
      deepest = std::max(deepest, ++flow);
    else if (c == ']' || c == '}')
      flow = std::max(0, flow - 1);
    else if (c != ' ' && c != '-' && i > line_start &&
             (i - line_start) / 2 > static_cast<std::size_t>(deepest) &&
             text.find_first_not_of(" -", line_start) == i)
      deepest = static_cast<int>((i - line_start) / 2);
  }
  return deepest;
}

// Converts yaml-cpp's tree into ours, keeping marks and rejecting duplicate keys.
ConfigNode convert(const YAML::Node& n, const std::string& file, const SourceMark& fallback,
                   std::vector<Diagnostic>& errors, std::size_t& budget) {
  if (budget == 0) {
    if (errors.empty() || errors.back().message.rfind("too many", 0) != 0)
      errors.push_back({fallback, "",
                        "too many values (aliases expanded past " + std::to_string(kMaxNodes) +
                            " nodes); a config file this large is not supported"});
    return {};
  }
  --budget;
  ConfigNode out;
  out.mark = markOf(n.Mark(), file, fallback);
  out.key_mark = out.mark;
  switch (n.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      out.kind = ConfigNode::Kind::null;
      break;
    case YAML::NodeType::Scalar:
      out.kind = ConfigNode::Kind::scalar;
      out.scalar = n.Scalar();
      break;
    case YAML::NodeType::Sequence:
      out.kind = ConfigNode::Kind::sequence;
      for (const auto& item : n) out.items.push_back(convert(item, file, out.mark, errors, budget));
      break;
    case YAML::NodeType::Map: {
      out.kind = ConfigNode::Kind::map;
      std::set<std::string> seen;
      for (const auto& kv : n) {
        const SourceMark key_mark = markOf(kv.first.Mark(), file, out.mark);
        if (!kv.first.IsScalar()) {
          errors.push_back({key_mark, "", "map keys must be plain words"});
          continue;
        }
        const std::string key = kv.first.Scalar();
        if (!seen.insert(key).second) {
          errors.push_back({key_mark, key, "duplicate key; each key may appear once in a map"});
          continue;
        }
        ConfigNode value = convert(kv.second, file, key_mark, errors, budget);
        value.key_mark = key_mark;
        out.entries.emplace_back(key, std::move(value));
      }
      break;
    }
  }
  return out;
}

std::vector<std::string> includeList(const ConfigNode& doc, std::vector<Diagnostic>& errors) {
  std::vector<std::string> out;
  const ConfigNode* inc = doc.find("include");
  if (!inc) return out;
  if (inc->isScalar()) {
    out.push_back(inc->scalar);
  } else if (inc->isSequence()) {
    for (const auto& i : inc->items) {
      if (i.isScalar())
        out.push_back(i.scalar);
      else
        errors.push_back({i.mark, "include", "expected a file path"});
    }
  } else {
    errors.push_back({inc->mark, "include", "expected a file path or a list of file paths"});
  }
  return out;
}

ConfigNode loadRecursive(const std::string& path, std::vector<std::string>& stack,
                         const SourceMark& included_from) {
  std::error_code ec;
  const std::string canonical = fs::weakly_canonical(fs::path(path), ec).string();
  if (std::find(stack.begin(), stack.end(), canonical) != stack.end()) {
    std::string chain;
    for (const auto& s : stack) chain += fs::path(s).filename().string() + " -> ";
    chain += fs::path(canonical).filename().string();
    throw ConfigError(
        {{included_from, "include", "include loop: " + chain + "; remove one of them"}});
  }
  const SourceMark where = included_from.file.empty() ? SourceMark{path, 0, 0} : included_from;
  // A directory opens as an empty stream on Linux and would read as an empty config.
  if (fs::is_directory(path, ec))
    throw ConfigError({{where, "", "'" + path + "' is a directory; name a YAML file in it"}});
  if (!fs::exists(path, ec))
    throw ConfigError({{where, "",
                        "no such file '" + path +
                            "'; check the path (relative paths are relative to the including "
                            "file)"}});
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError({{where, "", "cannot read '" + path + "' (permissions?)"}});
  std::stringstream ss;
  ss << in.rdbuf();
  ConfigNode doc = parseYaml(ss.str(), path);
  if (doc.isNull()) {
    doc.kind = ConfigNode::Kind::map;
    doc.mark = SourceMark{path, 1, 1};
  }
  if (!doc.isMap()) throw ConfigError({{doc.mark, "", "a config file must be a map of sections"}});

  std::vector<Diagnostic> errors;
  const auto includes = includeList(doc, errors);
  if (!errors.empty()) throw ConfigError(errors);
  if (includes.empty()) return doc;

  stack.push_back(canonical);
  ConfigNode merged;
  merged.kind = ConfigNode::Kind::map;
  merged.mark = doc.mark;
  const fs::path dir = fs::path(path).parent_path();
  const ConfigNode* inc = doc.find("include");
  for (std::size_t i = 0; i < includes.size(); ++i) {
    const SourceMark from = inc->isSequence() ? inc->items[i].mark : inc->mark;
    fs::path p(includes[i]);
    if (p.is_relative()) p = dir / p;
    ConfigNode sub = loadRecursive(p.string(), stack, from);
    mergeInto(merged, sub);
  }
  stack.pop_back();
  doc.entries.erase(std::remove_if(doc.entries.begin(), doc.entries.end(),
                                   [](const auto& e) { return e.first == "include"; }),
                    doc.entries.end());
  mergeInto(merged, doc);
  return merged;
}
}  // namespace

ConfigError::ConfigError(std::vector<Diagnostic> diagnostics)
    : Error(joinDiagnostics(diagnostics)), diagnostics_(std::move(diagnostics)) {}
ConfigError::~ConfigError() = default;

const ConfigNode* ConfigNode::find(const std::string& key) const {
  for (const auto& e : entries)
    if (e.first == key) return &e.second;
  return nullptr;
}
ConfigNode* ConfigNode::find(const std::string& key) {
  for (auto& e : entries)
    if (e.first == key) return &e.second;
  return nullptr;
}
std::string ConfigNode::directory() const {
  if (mark.file.empty()) return "";
  return fs::path(mark.file).parent_path().string();
}

ConfigNode parseYaml(const std::string& text, const std::string& file) {
  if (text.size() > kMaxConfigBytes)
    throw ConfigError(
        {{SourceMark{file, 0, 0}, "", "file is larger than 1 MiB; is this really a config?"}});
  if (nestingDepth(text) > kMaxNesting)
    throw ConfigError(
        {{SourceMark{file, 0, 0}, "",
          "nesting deeper than " + std::to_string(kMaxNesting) + " levels; flatten the document"}});
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    SourceMark m{file, e.mark.is_null() ? 0 : e.mark.line + 1,
                 e.mark.is_null() ? 0 : e.mark.column + 1};
    throw ConfigError(
        {{m, "", "YAML syntax error: " + e.msg + "; check indentation, colons and quotes"}});
  }
  std::vector<Diagnostic> errors;
  std::size_t budget = kMaxNodes;
  ConfigNode n = convert(root, file, SourceMark{file, 1, 1}, errors, budget);
  if (!errors.empty()) throw ConfigError(errors);
  return n;
}

ConfigNode loadYamlFile(const std::string& path) {
  std::vector<std::string> stack;
  return loadRecursive(path, stack, SourceMark{});
}

namespace {

// A plugin section ({name, params}) that an override gives another plugin's name starts without
// the parameters it had: they were the replaced plugin's, which the new one would refuse (a
// preset that includes default.yaml and names another planner).
void dropParamsOfAnotherPlugin(ConfigNode& section, const ConfigNode& new_name) {
  const ConfigNode* old = section.find("name");
  if (!section.isMap() || !old || !old->isScalar() || !new_name.isScalar() ||
      old->scalar == new_name.scalar)
    return;
  auto& e = section.entries;
  e.erase(std::remove_if(e.begin(), e.end(), [](const auto& kv) { return kv.first == "params"; }),
          e.end());
}

}  // namespace

void mergeInto(ConfigNode& base, const ConfigNode& over) {
  if (base.isMap() && over.isMap())
    if (const ConfigNode* name = over.find("name")) dropParamsOfAnotherPlugin(base, *name);
  if (!base.isMap() || !over.isMap()) {
    const SourceMark key_mark = base.key_mark.line ? base.key_mark : over.key_mark;
    base = over;
    if (!over.key_mark.line) base.key_mark = key_mark;
    return;
  }
  for (const auto& [key, value] : over.entries) {
    if (ConfigNode* existing = base.find(key))
      mergeInto(*existing, value);
    else
      base.entries.emplace_back(key, value);
  }
}

void setByPath(ConfigNode& tree, const std::string& key_path, const std::string& yaml_value,
               const std::string& origin, const std::string& directory) {
  // The mark's file decides where relative paths resolve: a file name inside `directory`.
  const std::string pseudo_file = (fs::path(directory.empty() ? "." : directory) / origin).string();
  ConfigNode value = parseYaml(yaml_value, pseudo_file);
  ConfigNode* node = &tree;
  std::stringstream ss(key_path);
  std::string key, walked;
  std::vector<std::string> keys;
  while (std::getline(ss, key, '.')) keys.push_back(key);
  if (keys.empty() || std::find(keys.begin(), keys.end(), "") != keys.end())
    throw ConfigError(
        {{SourceMark{origin, 0, 0}, key_path, "expected a key path like hardware.params.scene"}});
  if (keys.front() == "include")
    throw ConfigError({{SourceMark{origin, 0, 0}, key_path,
                        "include cannot be set from outside a file (it is resolved when the file "
                        "is read); write a config that includes both instead"}});
  ConfigNode* parent = nullptr;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    walked += (i ? "." : "") + keys[i];
    if (node->isNull()) {
      node->kind = ConfigNode::Kind::map;
      node->mark = SourceMark{pseudo_file, 0, 0};
    }
    // A scalar on the way is a plugin section's shorthand (`planner: cgal_hull`): going into it
    // (`planner.params.k`) means its long form, {name: cgal_hull, params: ...}.
    if (node->isScalar() && i > 0) {
      ConfigNode name = *node;
      name.key_mark = name.mark;
      node->kind = ConfigNode::Kind::map;
      node->scalar.clear();
      node->entries.clear();
      node->entries.emplace_back("name", name);
    }
    if (!node->isMap())
      throw ConfigError({{node->mark, walked, "is not a map; cannot set " + key_path}});
    ConfigNode* child = node->find(keys[i]);
    if (!child) {
      node->entries.emplace_back(keys[i], ConfigNode{});
      child = &node->entries.back().second;
      child->mark = child->key_mark = SourceMark{pseudo_file, 0, 0};
    }
    parent = node;
    node = child;
  }
  if (parent && keys.back() == "name") {
    dropParamsOfAnotherPlugin(*parent, value);
    node = parent->find("name");  // the erase may have moved it
  }
  const SourceMark key_mark = node->key_mark;
  *node = value;
  node->key_mark = key_mark;
}

std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  };
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& c : candidates) {
    const std::size_t d = distance(word, c);
    if (d < best_d) best_d = d, best = c;
  }
  // A plausible typo: at most a third of the word changed (and at least one edit allowed).
  const std::size_t limit = std::max<std::size_t>(2, word.size() / 3);
  if (best_d <= limit) return best;
  // A prefix also counts ("step" for "step_m").
  for (const auto& c : candidates)
    if (!word.empty() && (c.rfind(word, 0) == 0 || word.rfind(c, 0) == 0)) return c;
  return "";
}

}  // namespace pretouch
