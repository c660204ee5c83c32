#include "pretouch/experiment/experiment.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "../config/section_reader.hpp"

namespace fs = std::filesystem;

namespace pretouch {
namespace {

using detail::Diags;
using detail::SectionReader;

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Whether `path` is a readable regular file; otherwise a diagnostic at `mark` saying what it is.
bool checkFile(const std::string& path, const SourceMark& mark, const std::string& key,
               const char* what, Diags& d) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    d.push_back({mark, key, std::string("no ") + what + " file '" + path + "'"});
    return false;
  }
  if (!fs::is_regular_file(path, ec)) {
    d.push_back({mark, key, "'" + path + "' is not a file (a " + what + " file is YAML)"});
    return false;
  }
  return true;
}

void readReference(const ConfigNode* node, const std::string& path, ReferenceRow& ref, Diags& d) {
  if (!node) return;
  SectionReader r(node, path, d);
  r.text("source", ref.source);
  r.integer("trials", ref.trials, 1, 1e6);
  r.integer("successes", ref.successes, 0, 1e6);
  r.real("probes_per_grasp", ref.probes_per_grasp, 0.0, 1e3);
  r.finish();
  if (ref.successes > ref.trials) d.push_back({node->key_mark, path, "successes exceed trials"});
}

void readScenes(const ConfigNode* node, int default_trials, Experiment& e, Diags& d) {
  if (!node || !node->isSequence() || node->items.empty()) {
    d.push_back({node ? node->mark : SourceMark{e.file, 1, 1}, "scenes",
                 "expected a list of scene files (e.g. - ../scenes/coffee_press.yaml)"});
    return;
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < node->items.size(); ++i) {
    const ConfigNode& item = node->items[i];
    const std::string path = "scenes[" + std::to_string(i) + "]";
    ExperimentScene s;
    s.trials = default_trials;
    s.mark = item.mark;
    const ConfigNode* file = &item;
    if (item.isMap()) {  // {file, trials, reference}
      SectionReader r(&item, path, d);
      file = r.take("file");
      r.integer("trials", s.trials, 1, 1e6);
      readReference(r.take("reference"), path + ".reference", s.reference, d);
      r.finish();
      if (!file) {
        d.push_back({item.mark, path + ".file", "missing; name the scene file"});
        continue;
      }
    }
    if (!file->isScalar() || file->scalar.empty()) {
      d.push_back({file->mark, path, "expected a scene file path or {file, trials, reference}"});
      continue;
    }
    s.file = detail::resolvePath(file->scalar, *file);
    s.name = fs::path(s.file).stem().string();
    if (!names.insert(s.name).second)
      d.push_back({file->mark, path, "a second scene named '" + s.name + "'"});
    if (checkFile(s.file, file->mark, path, "scene", d)) s.hash = fnv1a64(readText(s.file));
    e.scenes.push_back(std::move(s));
  }
}

void readVariants(const ConfigNode* node, Experiment& e, Diags& d) {
  if (!node || !node->isSequence() || node->items.empty()) {
    d.push_back({node ? node->mark : SourceMark{e.file, 1, 1}, "variants",
                 "expected a list of variants (- name: default, config: ../default.yaml)"});
    return;
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < node->items.size(); ++i) {
    const ConfigNode& item = node->items[i];
    const std::string path = "variants[" + std::to_string(i) + "]";
    ExperimentVariant v;
    v.mark = item.mark;
    SectionReader r(&item, path, d);
    r.text("name", v.name);
    const ConfigNode* config = r.take("config");
    const ConfigNode* sets = r.take("set");
    r.finish();
    if (!item.isMap()) continue;
    if (v.name.empty())
      d.push_back({item.mark, path + ".name", "missing; give every variant a name"});
    else if (!names.insert(v.name).second)
      d.push_back({item.find("name")->mark, path + ".name", "a second variant '" + v.name + "'"});
    if (!config || !config->isScalar() || config->scalar.empty()) {
      d.push_back({config ? config->mark : item.mark, path + ".config",
                   "missing; name the variant's config file (e.g. ../default.yaml)"});
    } else {
      v.config_file = detail::resolvePath(config->scalar, *config);
      checkFile(v.config_file, config->mark, path + ".config", "config", d);
    }
    if (sets && !sets->isNull()) {
      if (!sets->isSequence()) {
        d.push_back({sets->mark, path + ".set", "expected a list of key.path=YAML overrides"});
      } else {
        for (const auto& s : sets->items) {
          if (!s.isScalar() || s.scalar.find('=') == std::string::npos || s.scalar[0] == '=') {
            d.push_back({s.mark, path + ".set",
                         "expected key.path=YAML (e.g. loop.max_probes=0), as with --set"});
            continue;
          }
          v.sets.push_back(s.scalar);
          v.set_marks.push_back(s.mark);
        }
      }
    }
    e.variants.push_back(std::move(v));
  }
}

/// Re-marks diagnostics that point at the pseudo file of an override to the override's line.
void remark(std::vector<Diagnostic>& diags, const SourceMark& at, const std::string& prefix) {
  for (auto& dg : diags) {
    if (fs::path(dg.mark.file).filename().string() == "--set") dg.mark = at;
    dg.message = prefix + dg.message;
  }
}

std::string pluginList(const Config& c, const PluginRegistry& registry) {
  std::string out;
  auto add = [&](const char* role, const PluginConfig& p) {
    if (!p.enabled()) return;
    const PluginInfo* info = registry.find(p.kind, p.name);
    out += (out.empty() ? "" : ", ") + std::string(role) + "=" + p.name +
           (info ? " " + info->version : "");
  };
  add("hardware", c.hardware);
  add("depth_sensor", c.depth_sensor);
  for (const auto& p : c.priors) add("prior", p);
  add("planner", c.planner);
  add("stability", c.stability);
  add("pretouch_sensor", c.pretouch_sensor);
  add("motion", c.motion);
  return out;
}

}  // namespace

std::string canonicalText(const ConfigNode& n) {
  auto quote = [](const std::string& s) {
    std::string q = "\"";
    for (char c : s) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
    return q + "\"";
  };
  switch (n.kind) {
    case ConfigNode::Kind::null:
      return "~";
    case ConfigNode::Kind::scalar:
      return quote(n.scalar);
    case ConfigNode::Kind::sequence: {
      std::string s = "[";
      for (std::size_t i = 0; i < n.items.size(); ++i)
        s += (i ? "," : "") + canonicalText(n.items[i]);
      return s + "]";
    }
    case ConfigNode::Kind::map: {
      std::string s = "{";
      for (std::size_t i = 0; i < n.entries.size(); ++i)
        s += (i ? "," : "") + quote(n.entries[i].first) + ":" + canonicalText(n.entries[i].second);
      return s + "}";
    }
  }
  return "";
}

Experiment loadExperiment(const std::string& path, int trials_override) {
  Diags d;
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw ConfigError({{SourceMark{path, 0, 0}, "",
                        "is a directory; name an experiment file (e.g. "
                        "configs/experiments/table1.yaml)"}});
  const ConfigNode tree = loadYamlFile(path);
  Experiment e;
  e.file = path;
  e.name = fs::path(path).stem().string();
  int trials = 10;
  SectionReader top(&tree, "", d);
  top.text("name", e.name);
  top.integer("seed", e.seed, 1, 9.0e15);
  top.integer("trials", trials, 1, 1e6);
  const ConfigNode* scenes = top.take("scenes");
  const ConfigNode* variants = top.take("variants");
  top.finish();
  if (!tree.isMap() && !tree.isNull()) throw ConfigError(d);
  readScenes(scenes, trials, e, d);
  readVariants(variants, e, d);
  if (!d.empty()) throw ConfigError(d);
  if (trials_override > 0)
    for (auto& s : e.scenes) s.trials = trials_override;
  return e;
}

std::vector<VariantSetup> prepareExperiment(Experiment& e, const PluginPolicy& policy) {
  Diags d;
  std::vector<VariantSetup> out;
  std::uint64_t id = fnv1a64(e.name + "\n" + std::to_string(e.seed) + "\n");
  const std::string dir = fs::path(e.file).parent_path().string();
  for (auto& v : e.variants) {
    VariantSetup setup;
    ConfigNode tree;
    try {
      tree = loadYamlFile(v.config_file);
      for (std::size_t k = 0; k < v.sets.size(); ++k) {
        const std::string& s = v.sets[k];
        const auto eq = s.find('=');
        try {
          setByPath(tree, s.substr(0, eq), s.substr(eq + 1), "--set", dir.empty() ? "." : dir);
        } catch (ConfigError& err) {
          auto diags = err.diagnostics();
          remark(diags, v.set_marks[k], "in variant '" + v.name + "': ");
          throw ConfigError(diags);
        }
      }
      setup.registry = std::make_shared<PluginRegistry>(pluginDirsFor(tree, v.config_file, policy));
    } catch (const ConfigError& err) {
      auto diags = err.diagnostics();
      d.insert(d.end(), diags.begin(), diags.end());
      continue;
    }
    v.config_hash = fnv1a64(canonicalText(tree));
    id = fnv1a64(v.name + "=" + hashText(v.config_hash) + "\n", id);
    for (const auto& s : e.scenes) {
      ConfigNode scened = tree;
      try {
        setByPath(scened, "hardware.params.scene", "\"" + s.file + "\"", "--scene", ".");
        setup.per_scene.push_back(buildConfig(scened, v.config_file, *setup.registry));
      } catch (const ConfigError& err) {
        auto diags = err.diagnostics();
        SourceMark at = v.set_marks.empty() ? v.mark : v.set_marks.front();
        remark(diags, at, "in variant '" + v.name + "' on scene '" + s.name + "': ");
        d.insert(d.end(), diags.begin(), diags.end());
        break;  // the same problem would repeat on every scene
      }
    }
    if (!setup.per_scene.empty()) v.plugins = pluginList(setup.per_scene.front(), *setup.registry);
    out.push_back(std::move(setup));
  }
  for (const auto& s : e.scenes) id = fnv1a64(s.name + "=" + hashText(s.hash) + "\n", id);
  if (!d.empty()) throw ConfigError(d);
  e.id = id;
  return out;
}

std::vector<TrialKey> experimentTrials(const Experiment& e) {
  std::vector<TrialKey> out;
  int most = 0;
  for (const auto& s : e.scenes) most = std::max(most, s.trials);
  for (int k = 0; k < most; ++k)
    for (int s = 0; s < static_cast<int>(e.scenes.size()); ++s) {
      if (k >= e.scenes[static_cast<std::size_t>(s)].trials) continue;
      for (int v = 0; v < static_cast<int>(e.variants.size()); ++v)
        out.push_back(TrialKey{v, s, k, e.trialSeed(k)});
    }
  return out;
}

std::vector<TrialKey> shardTrials(const std::vector<TrialKey>& all, int shard, int shards) {
  std::vector<TrialKey> out;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(shards)) == shard - 1) out.push_back(all[i]);
  return out;
}

}  // namespace pretouch
