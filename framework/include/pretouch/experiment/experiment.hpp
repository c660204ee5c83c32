#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pretouch/config/config.hpp"
#include "pretouch/core/hash.hpp"
#include "pretouch/engine/engine.hpp"

namespace pretouch {

/// A published result to print beside a measured row (e.g. the paper's Table I).
struct ReferenceRow {
  std::string source;             ///< e.g. "Jiang & Smith, Table I".
  int trials = 0, successes = 0;  ///< 0 trials: none given.
  double probes_per_grasp = -1;   ///< < 0: none given.
};

/// One scene of an experiment: a scene file for the simulated hardware.
struct ExperimentScene {
  std::string name;  ///< The file's stem; unique in the experiment.
  std::string file;  ///< Resolved path.
  int trials = 0;    ///< Trials per variant on this scene.
  ReferenceRow reference;
  std::uint64_t hash = 0;  ///< Of the scene file's text.
  SourceMark mark;
};

/// One variant: a config file and `--set`-style overrides of it.
struct ExperimentVariant {
  std::string name;
  std::string config_file;        ///< Resolved path.
  std::vector<std::string> sets;  ///< "key.path=YAML", applied in order.
  std::vector<SourceMark> set_marks;
  std::uint64_t config_hash = 0;  ///< Of the merged, overridden config (without the scene).
  std::string plugins;            ///< "planner=weighted_pca 1.0.0, ..." as configured.
  SourceMark mark;
};

/// An experiment file (`configs/experiments/*.yaml`, documented in docs/experiments.md): every
/// variant runs on every scene; trial k of a (variant, scene) has the same seed in every variant,
/// so variants are compared on the same object poses and the same noise. Copyable value.
struct Experiment {
  std::string name;
  std::string file;
  std::uint64_t seed = 1;
  std::vector<ExperimentVariant> variants;
  std::vector<ExperimentScene> scenes;
  /// Identity of what is compared: the name, the seed, each variant's merged config and each
  /// scene's file (not the trial counts, so a run can be extended with more trials).
  std::uint64_t id = 0;

  /// The seed of trial `index` (0-based) of every (variant, scene).
  std::uint64_t trialSeed(int index) const { return seed + static_cast<std::uint64_t>(index); }
};

/// One trial of an experiment.
struct TrialKey {
  int variant = 0, scene = 0, index = 0;
  std::uint64_t seed = 0;
  bool operator==(const TrialKey& o) const {
    return variant == o.variant && scene == o.scene && index == o.index;
  }
};

/// A variant's config with a scene set, ready for an Engine, with the registry it was checked
/// against (the engine needs it alive).
struct VariantSetup {
  std::shared_ptr<PluginRegistry> registry;
  std::vector<Config> per_scene;  ///< Indexed like Experiment::scenes.
};

/// Reads and checks an experiment file: keys, types, that every scene and config file exists,
/// unique names. Throws ConfigError with every problem (FILE:LINE:COLUMN, did-you-mean).
/// `trials_override` > 0 replaces every scene's trial count.
PRETOUCH_API Experiment loadExperiment(const std::string& path, int trials_override = 0);

/// Builds and validates every variant's config on every scene (as `pretouch run` would), so a bad
/// override fails before the first trial; fills each variant's config_hash and the experiment's
/// id. Diagnostics from an override point at its line in the experiment file. Throws ConfigError.
PRETOUCH_API std::vector<VariantSetup> prepareExperiment(Experiment& experiment,
                                                         const PluginPolicy& policy);

/// Every trial, in the order they run: trial index outermost, then scene, then variant (so the
/// variants of one seed finish close together and an interrupted run stays paired).
PRETOUCH_API std::vector<TrialKey> experimentTrials(const Experiment& experiment);

/// The trials of shard `shard` (1-based) of `shards`: every shards-th trial of experimentTrials.
PRETOUCH_API std::vector<TrialKey> shardTrials(const std::vector<TrialKey>& all, int shard,
                                               int shards);

/// A config tree as canonical text (no marks): equal trees give equal text.
PRETOUCH_API std::string canonicalText(const ConfigNode& node);

}  // namespace pretouch
