#pragma once

#include <string>
#include <utility>
#include <vector>

#include "pretouch/core/error.hpp"
#include "pretouch/core/export.hpp"

namespace pretouch {

/// Where something stands in a config file; line and column are 1-based.
struct SourceMark {
  std::string file;
  int line = 0;
  int column = 0;
  std::string str() const;  ///< "file:line:column"
};

/// One problem found in a config: where, which key, what is wrong and what is expected.
struct Diagnostic {
  SourceMark mark;
  std::string key_path;  ///< e.g. "planner.params.step_m"
  std::string message;
  /// "FILE:LINE:COLUMN: key.path: message"
  std::string format() const;
};

/// Thrown when a config cannot be used; carries every problem found, not just the first.
class PRETOUCH_API ConfigError : public Error {
 public:
  explicit ConfigError(std::vector<Diagnostic> diagnostics);
  ~ConfigError() override;
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

/// A YAML document as a plain tree that remembers, for every node, the file and position it
/// came from - also after `include:` merged several files. Copyable value.
struct ConfigNode {
  enum class Kind { null, scalar, sequence, map };
  Kind kind = Kind::null;
  std::string scalar;
  std::vector<ConfigNode> items;                            ///< kind == sequence
  std::vector<std::pair<std::string, ConfigNode>> entries;  ///< kind == map, in file order
  SourceMark mark;                                          ///< Where the value starts.
  SourceMark key_mark;  ///< Where its key starts, for map entries (else == mark).

  bool isMap() const { return kind == Kind::map; }
  bool isScalar() const { return kind == Kind::scalar; }
  bool isSequence() const { return kind == Kind::sequence; }
  bool isNull() const { return kind == Kind::null; }
  const ConfigNode* find(const std::string& key) const;
  ConfigNode* find(const std::string& key);
  /// The directory of the file this node came from ("" for in-memory text).
  std::string directory() const;
};

/// Parses YAML text (`file` names it in marks). Throws ConfigError on syntax errors and on
/// duplicate keys. Does not follow `include:`.
PRETOUCH_API ConfigNode parseYaml(const std::string& text, const std::string& file);

/// Reads a YAML file and resolves `include:` (a path or list of paths, relative to the including
/// file): the included documents are merged first, in order, then this file's keys override them
/// (maps merge key by key; scalars and sequences replace; a plugin section whose `name` the
/// override changes loses the replaced plugin's `params`). Throws ConfigError on unreadable files,
/// syntax errors and include loops.
PRETOUCH_API ConfigNode loadYamlFile(const std::string& path);

/// Merges `over` into `base` (maps key by key, everything else replaces). A map with a `name`
/// that `over` changes (a plugin section naming another plugin) drops its `params` first.
PRETOUCH_API void mergeInto(ConfigNode& base, const ConfigNode& over);

/// Sets `key.path` (dots between map keys) in `tree` to the YAML value `yaml_value`, creating maps
/// on the way; the new node's mark names `origin` (e.g. "--set") so errors point at the command
/// line. Relative paths in it resolve against `directory`. Throws ConfigError if a key on the way
/// is not a map.
PRETOUCH_API void setByPath(ConfigNode& tree, const std::string& key_path,
                            const std::string& yaml_value, const std::string& origin,
                            const std::string& directory);

/// The closest of `candidates` to `word` by edit distance, or "" if none is close enough to be
/// a plausible typo.
PRETOUCH_API std::string closestMatch(const std::string& word,
                                      const std::vector<std::string>& candidates);

}  // namespace pretouch
