#pragma once

#include "pretouch/plugin/shape_prior.hpp"

namespace pretouch::plugins {

/// The transparency prior (the paper's Section IV-C): a transparent part returns no depth, and
/// neither does the table behind it, so the table shows a "shadow" with no visible occluder.
///  1. Shadows: the table plane is resampled on a grid at map resolution over the table's
///     extent; a grid point is a shadow point when its pixel lies inside the table's image
///     footprint (table pixels on both sides along its row and its column), is within range, and
///     has no return. Shadow points are clustered on the grid (`shadow_link_cells`), small
///     clusters dropped (`min_shadow_cells`).
///  2. From every sensed occupied object cell (the opaque parts: a base, a cap, a label) a column
///     of cells rises and falls along the table normal, up to `extent_m`; a cell at distance x
///     from the occupied cell holds p0 exp(-decay_per_m x), p0 the occupied cell's occupancy.
///  3. Rays from the sensor to the shadow points: the cells where they cross a column are the
///     transparent surface, and take that column's p.
///  4. A shadow none of whose rays meets a column was cast by an object the sensor saw nothing
///     of (all glass). If the shadow begins where the table returned, on the side towards the
///     sensor (shadowBase()), an object stands there, somewhere on the rays into the shadow:
///     columns rise from every shadow point for as long as the ray from the sensor through them
///     still ends in the shadow (beyond, the table returned behind them: nothing is there), p at
///     height x being `shadow_seed_p` exp(-decay_per_m x), and step 3's rays meet them above
///     the table. This is every place the glass can be: the whole shadow at the table, tapering
///     with height, more than the object (the shadow cannot tell its back from its top); the
///     probes carve it. `shadow_seed_p` 0.5 turns this off. Only shadow points within
///     `depth_per_width` times the shadow's width behind its near edge raise columns (see
///     priors::DepthBound): a tall glass's shadow runs twice its depth back from its foot.
///
/// How it combines with the sensor (`rule`):
///  - `set` (default, the paper): a cell takes p unless the sensor's value is further from 0.5.
///  - `add_log_odds` (the authors' later code): l += logit(p), clamped.
/// Cells the sensor saw free or occupied are never written (a prior never raises a free cell
/// above 0.5; occupied cells already say more).
///
/// Needs an organised frame (pixels say where returns were expected); an unorganised one gives
/// nothing. Immutable after construction; apply() is const and reentrant.
class TransparencyPrior final : public ShapePrior {
 public:
  explicit TransparencyPrior(const ParamSet& params);
  static ParamSchema schema();

  PriorStats apply(const DepthFrame& frame, const TabletopSegmentation& scene,
                   OccupancyMap& map) const override;

  /// Shadow points on the table plane (world frame) grouped into clusters; exposed for tests.
  std::vector<std::vector<Vec3>> findShadows(const DepthFrame& frame,
                                             const TabletopSegmentation& scene,
                                             double grid_m) const;
  /// The points of one shadow (as findShadows() gives it) where its object would stand: those
  /// whose neighbour `grid_m` towards the sensor's foot on the table returned the table (not an
  /// object in front, not another shadow). Exposed for tests.
  std::vector<Vec3> shadowBase(const DepthFrame& frame, const TabletopSegmentation& scene,
                               const std::vector<Vec3>& shadow, double grid_m) const;

 private:
  /// The parameters, each declared once (see ParamBinder).
  struct Settings {
    double decay_per_m = 4.0;
    double extent_m = 0.20;
    double min_p = 0.5;
    int min_shadow_cells = 20;
    int shadow_link_cells = 2;
    double shadow_seed_p = 0.8;
    double depth_per_width = 1.0;
    PriorRule rule = PriorRule::set;
    void bind(ParamBinder& b);
  };
  Settings s_;
};

}  // namespace pretouch::plugins
