// `pretouch report RESULTS.db -o DIR`: a results database that `pretouch bench` wrote, as one
// self-contained web page (DIR/index.html: inline CSS and SVG, no script, nothing fetched) and
// two CSV files beside it (DIR/summary.csv, one row per variant and scene; DIR/trials.csv, one row
// per trial).
//
// Per scene the page shows the success rate of every variant with its Wilson 95 % interval (and
// the published row of the experiment file, if any), histograms of probes and iterations per
// trial, the mean time per stage, the outcome counts, and the trials that did not grasp with a
// link to their picture when `bench --record-failures` kept one. The plots are drawn by hand
// like `pretouch plot` draws a trial; the same database gives the same files.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "markup.hpp"
#include "pretouch/experiment/results_store.hpp"

namespace fs = std::filesystem;

namespace pretouch::cli {
namespace {

/// Input that is not ours (missing, not a results file): exit code 2. Anything else that fails
/// (the output cannot be written) is exit code 1.
struct BadInput : Error {
  using Error::Error;
};

struct ReportOptions {
  std::string db, out, records;
};

// ---- text -----------------------------------------------------------------------------------

std::string percent(double rate) {
  return num(100.0 * rate, 0) + " %";
}

/// A number for a CSV cell: enough digits to compute with, none to spare.
std::string real(double v) {
  if (!std::isfinite(v)) return "";
  char b[48];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

/// A CSV field (RFC 4180): quoted when it holds a separator, a quote or a line break.
std::string csv(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}

/// A relative path as a URL path: every byte but unreserved ones and '/' percent-encoded, so a
/// name with a space, '#' or '?' still links to its file.
std::string href(const fs::path& rel) {
  static const char* hex = "0123456789ABCDEF";
  std::string o;
  for (unsigned char c : rel.generic_string()) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~' || c == '/') {
      o += static_cast<char>(c);
    } else {
      o += '%';
      o += hex[c >> 4];
      o += hex[c & 15];
    }
  }
  return o;
}

/// An id for an HTML anchor: letters, digits, '-' and '_' of `name`.
std::string anchor(const std::string& name) {
  std::string o = "scene-";
  for (unsigned char c : name) o += std::isalnum(c) || c == '-' || c == '_' ? c : '_';
  return o;
}

/// `s` cut to `n` characters with "..." (the whole text goes in a tooltip).
std::string clip(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  std::size_t cut = n - 3;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;  // UTF-8
  return s.substr(0, cut) + "...";
}

/// About how wide `s` is at the charts' 12 px sans-serif (no fonts are measured: the page must
/// look the same with whatever font the reader has, so boxes leave room).
double textWidth(const std::string& s) {
  return 6.8 * static_cast<double>(s.size());
}

// ---- colours --------------------------------------------------------------------------------

/// Variant colours: the Okabe-Ito palette (distinct for the common colour-vision deficiencies),
/// yellow last since it is faint on white; then darker repeats.
std::string variantColour(std::size_t i) {
  static const char* palette[] = {"#0072b2", "#e69f00", "#009e73", "#cc79a7",
                                  "#56b4e9", "#d55e00", "#7f7f7f", "#f0e442"};
  static const char* dark[] = {"#003f63", "#8a5f00", "#005a42", "#7a3f67"};
  if (i < 8) return palette[i];
  return dark[(i - 8) % 4];
}

/// The stages of a trial, in the order they run, as stored in the trial table.
struct Stage {
  const char* name;
  double StageTimes::*time;
  const char* colour;
};
// Setup stages in blues and oranges, loop stages in greens, ochre, red and grey: neighbours in
// the stacked bar always differ in hue or lightness.
const Stage kStages[] = {
    {"capture", &StageTimes::capture_s, "#4e79a7"},
    {"integrate", &StageTimes::integrate_s, "#a0cbe8"},
    {"segment", &StageTimes::segment_s, "#f28e2b"},
    {"priors", &StageTimes::priors_s, "#ffbe7d"},
    {"plan", &StageTimes::plan_s, "#59a14f"},
    {"stability", &StageTimes::stability_s, "#8cd17d"},
    {"motion", &StageTimes::motion_s, "#b6992d"},
    {"probe", &StageTimes::probe_s, "#e15759"},
    {"grasp", &StageTimes::grasp_s, "#79706e"},
};

/// Every outcome in the order docs/experiments.md lists them; outcomes a newer pretouch may store
/// come after, by name.
std::vector<std::string> outcomeColumns(const std::vector<StoredTrial>& trials) {
  std::vector<std::string> out;
  for (auto o :
       {TrialOutcome::grasped, TrialOutcome::failed_grasp, TrialOutcome::object_disturbed,
        TrialOutcome::no_stable_grasp, TrialOutcome::no_reachable_probe, TrialOutcome::fault})
    out.push_back(toString(o));
  std::set<std::string> extra;
  for (const auto& t : trials)
    if (std::find(out.begin(), out.end(), t.outcome) == out.end()) extra.insert(t.outcome);
  out.insert(out.end(), extra.begin(), extra.end());
  return out;
}

// ---- the data of the page -------------------------------------------------------------------

/// One variant on one scene.
struct Cell {
  const SummaryRow* summary = nullptr;  ///< Null: no trial stored yet.
  std::vector<const StoredTrial*> trials;
  StageTimes mean;     ///< Mean seconds per stage over the trials with a record.
  int timed = 0;       ///< Trials with a record (a worker that died has no times).
  double total_s = 0;  ///< Sum of `mean`.
};

struct Data {
  std::string db, experiment, experiment_file, experiment_id, seed;
  std::vector<StoredRun> runs;
  std::vector<StoredVariant> variants;
  std::vector<StoredScene> scenes;
  std::vector<StoredTrial> trials;
  std::vector<SummaryRow> summary;
  std::vector<std::string> outcomes;
  /// cells[scene][variant], indexed like `scenes` and `variants`.
  std::vector<std::vector<Cell>> cells;
  /// The trial picture (or record directory) of each failed trial, relative to the report's
  /// directory; keyed by ResultsStore::trialKey.
  std::map<std::string, std::string> pictures, record_dirs;
};

template <class T>
std::size_t indexOf(std::vector<T>& list, const std::string& name) {
  for (std::size_t i = 0; i < list.size(); ++i)
    if (list[i].name == name) return i;
  list.emplace_back();
  list.back().name = name;
  return list.size() - 1;
}

Data readData(const std::string& path) {
  Data d;
  d.db = path;
  try {
    const ResultsStore store(path, ResultsStore::ReadOnly{});
    d.experiment = store.meta("experiment");
    d.experiment_file = store.meta("experiment_file");
    d.experiment_id = store.meta("experiment_id");
    d.seed = store.meta("seed");
    d.runs = store.runs();
    d.variants = store.variants();
    d.scenes = store.scenes();
    d.trials = store.trials();
    d.summary = store.summary();
  } catch (const Error& e) {
    throw BadInput(e.what());
  }
  d.outcomes = outcomeColumns(d.trials);
  // Trials of a variant or scene missing from its table (a hand-edited file) still show.
  for (const auto& t : d.trials) indexOf(d.variants, t.variant), indexOf(d.scenes, t.scene);
  d.cells.assign(d.scenes.size(), std::vector<Cell>(d.variants.size()));
  for (const auto& r : d.summary)
    d.cells[indexOf(d.scenes, r.scene)][indexOf(d.variants, r.variant)].summary = &r;
  for (const auto& t : d.trials) {
    Cell& c = d.cells[indexOf(d.scenes, t.scene)][indexOf(d.variants, t.variant)];
    c.trials.push_back(&t);
    if (t.elapsed_s <= 0) continue;
    ++c.timed;
    for (const auto& st : kStages) c.mean.*st.time += t.times.*st.time;
  }
  for (auto& row : d.cells)
    for (auto& c : row) {
      if (c.timed == 0) continue;
      for (const auto& st : kStages) {
        c.mean.*st.time /= c.timed;
        c.total_s += c.mean.*st.time;
      }
    }
  return d;
}

/// Finds the record `bench --record-failures DIR` kept of each failed trial, as paths relative to
/// the report's directory `out`.
void findRecords(Data& d, const std::string& records, const fs::path& out) {
  if (records.empty()) return;
  std::error_code ec;
  if (!fs::is_directory(records, ec))
    throw BadInput("--records " + records +
                   ": no such directory; pass the DIR of `pretouch bench --record-failures DIR`");
  const fs::path base = fs::weakly_canonical(out, ec);
  for (const auto& t : d.trials) {
    if (t.outcome == toString(TrialOutcome::grasped)) continue;
    const fs::path dir = fs::path(records) / t.variant / t.scene /
                         ("trial_" + std::to_string(t.index) + "_seed_" + std::to_string(t.seed));
    if (!fs::is_directory(dir, ec)) continue;
    const std::string key = ResultsStore::trialKey(t.variant, t.scene, t.index);
    const fs::path rel_dir = fs::weakly_canonical(dir, ec).lexically_relative(base);
    d.record_dirs[key] = rel_dir.generic_string();
    if (fs::is_regular_file(dir / "trial.svg", ec))
      d.pictures[key] = (rel_dir / "trial.svg").generic_string();
  }
}

// ---- SVG ------------------------------------------------------------------------------------

class Svg {
 public:
  Svg(const std::string& cls, double width, double height, const std::string& label) {
    o << "<svg class=\"" << cls << "\" xmlns=\"http://www.w3.org/2000/svg\" width=\""
      << num(width, 0) << "\" height=\"" << num(height, 0) << "\" viewBox=\"0 0 " << num(width, 0)
      << " " << num(height, 0) << "\" role=\"img\" aria-label=\"" << esc(label) << "\">\n";
  }
  std::string done() {
    o << "</svg>\n";
    return o.str();
  }
  void line(double x1, double y1, double x2, double y2, const std::string& attrs) {
    o << "<line x1=\"" << num(x1) << "\" y1=\"" << num(y1) << "\" x2=\"" << num(x2) << "\" y2=\""
      << num(y2) << "\" " << attrs << "/>\n";
  }
  void rect(double x, double y, double w, double h, const std::string& attrs,
            const std::string& tooltip = "") {
    o << "<rect x=\"" << num(x) << "\" y=\"" << num(y) << "\" width=\"" << num(std::max(w, 0.0))
      << "\" height=\"" << num(std::max(h, 0.0)) << "\" " << attrs;
    if (tooltip.empty())
      o << "/>\n";
    else
      o << "><title>" << esc(tooltip) << "</title></rect>\n";
  }
  void text(double x, double y, const std::string& s, const std::string& attrs = "",
            const std::string& tooltip = "") {
    o << "<text x=\"" << num(x) << "\" y=\"" << num(y) << "\"" << (attrs.empty() ? "" : " ")
      << attrs << ">" << esc(s);
    if (!tooltip.empty()) o << "<title>" << esc(tooltip) << "</title>";
    o << "</text>\n";
  }
  std::ostringstream o;
};

struct LegendItem {
  std::string label;
  std::string kind;  ///< "box" (filled with colour), "interval" or "diamond".
  std::string colour;
};

/// Where each legend entry goes when entries are laid out in rows from (x, y) within `width`;
/// the last element is the bottom of the legend.
std::vector<std::pair<double, double>> legendLayout(double x, double y, double width,
                                                    const std::vector<LegendItem>& items) {
  std::vector<std::pair<double, double>> at;
  double cx = x, cy = y + 12;
  for (const auto& it : items) {
    const double w = 18 + textWidth(it.label) + 16;
    if (cx > x && cx + w > x + width) cx = x, cy += 18;
    at.push_back({cx, cy});
    cx += w;
  }
  at.push_back({x, cy + 8});
  return at;
}

double legendHeight(double width, const std::vector<LegendItem>& items) {
  return legendLayout(0, 0, width, items).back().second;
}

void drawLegend(Svg& s, double x, double y, double width, const std::vector<LegendItem>& items) {
  const auto at = legendLayout(x, y, width, items);
  s.o << "<g class=\"legend\">\n";
  for (std::size_t i = 0; i < items.size(); ++i) {
    const LegendItem& it = items[i];
    const double sx = at[i].first, sy = at[i].second - 9;
    if (it.kind == "interval") {
      s.line(sx, sy + 5, sx + 13, sy + 5, "stroke=\"#222\" stroke-width=\"1.5\"");
      s.line(sx, sy + 1, sx, sy + 9, "stroke=\"#222\" stroke-width=\"1.5\"");
      s.line(sx + 13, sy + 1, sx + 13, sy + 9, "stroke=\"#222\" stroke-width=\"1.5\"");
    } else if (it.kind == "diamond") {
      s.o << "<path d=\"M" << num(sx + 6.5) << " " << num(sy - 1) << "l6 6l-6 6l-6 -6z\" fill=\""
          << it.colour << "\" stroke=\"#222\" stroke-width=\"1.5\"/>\n";
    } else {
      s.rect(sx, sy, 13, 10, "fill=\"" + it.colour + "\"");
    }
    s.text(sx + 18, at[i].second, it.label);
  }
  s.o << "</g>\n";
}

/// A round tick step (1, 2 or 5 times a power of ten) giving at most `ticks` steps up to `max`.
double niceStep(double max, int ticks) {
  if (!(max > 0)) return 1.0;
  const double raw = max / ticks, mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * mag >= raw) return m * mag;
  return 10.0 * mag;
}

/// Decimals that show a tick step exactly.
int decimalsOf(double step) {
  int d = 0;
  while (d < 6 && std::abs(step * std::pow(10.0, d) - std::round(step * std::pow(10.0, d))) > 1e-6)
    ++d;
  return d;
}

/// A vertical axis at the left of the plot area (x0, y0, w, h) from 0 to `top`: gridlines, ticks,
/// labels and the axis title.
void valueAxisY(Svg& s, double x0, double y0, double w, double h, double top, double step,
                const std::string& title) {
  const int dec = decimalsOf(step);
  for (double v = 0; v <= top + step * 1e-6; v += step) {
    const double y = y0 + h - v / top * h;
    s.line(x0, y, x0 + w, y, "class=\"grid\" stroke=\"#e3e3e3\"");
    s.line(x0 - 4, y, x0, y, "stroke=\"#444\"");
    s.text(x0 - 7, y + 4, num(v, dec), "text-anchor=\"end\"");
  }
  s.line(x0, y0, x0, y0 + h, "stroke=\"#444\"");
  const double cx = x0 - 38, cy = y0 + h / 2;
  s.o << "<text x=\"" << num(cx) << "\" y=\"" << num(cy) << "\" text-anchor=\"middle\" "
      << "transform=\"rotate(-90 " << num(cx) << " " << num(cy) << ")\">" << esc(title)
      << "</text>\n";
}

/// A horizontal axis under the plot area from 0 to `right` (values) with gridlines over `h`.
void valueAxisX(Svg& s, double x0, double y0, double w, double h, double right, double step,
                const std::string& title, const std::string& unit = "") {
  const int dec = decimalsOf(step);
  for (double v = 0; v <= right + step * 1e-6; v += step) {
    const double x = x0 + v / right * w;
    s.line(x, y0, x, y0 + h, "class=\"grid\" stroke=\"#e3e3e3\"");
    s.line(x, y0 + h, x, y0 + h + 4, "stroke=\"#444\"");
    s.text(x, y0 + h + 17, unit == "%" ? num(100 * v, 0) + " %" : num(v, dec),
           "text-anchor=\"middle\"");
  }
  s.line(x0, y0 + h, x0 + w, y0 + h, "stroke=\"#444\"");
  s.text(x0 + w / 2, y0 + h + 34, title, "text-anchor=\"middle\"");
}

constexpr double kWide = 1040;   ///< Width of the full-width charts (px).
constexpr double kNarrow = 515;  ///< Width of the half-width charts.
constexpr double kLabelW = 190;  ///< Room for variant names left of horizontal bars.
constexpr std::size_t kLabelChars = 26;

/// The variant's name left of its row of a horizontal bar chart.
void rowLabel(Svg& s, double y, const std::string& name) {
  s.text(kLabelW - 10, y, clip(name, kLabelChars), "text-anchor=\"end\"", name);
}

/// Success rate per variant: a bar to the rate, the Wilson interval as an error bar, the counts
/// beside it; the published row (if the scene has one) as a diamond with its own interval.
std::string successChart(const Data& d, std::size_t scene) {
  const StoredScene& sc = d.scenes[scene];
  const bool ref = sc.reference.trials > 0;
  const std::size_t rows = d.variants.size() + (ref ? 1 : 0);
  const double plot_w = 560, row_h = 30, legend_h = 30, top = 12 + legend_h;
  const double height = top + rows * row_h + 48;
  Svg s("chart success-rate", kWide, height, "success rate per variant on " + sc.name);
  std::vector<LegendItem> legend{{"success rate (grasped / trials)", "box", "#9a9a9a"},
                                 {"Wilson 95 % interval", "interval", ""}};
  if (ref) legend.push_back({"published: " + sc.reference.source, "diamond", "#ffffff"});
  drawLegend(s, kLabelW, 6, kWide - kLabelW, legend);
  const double x0 = kLabelW, plot_h = rows * row_h;
  valueAxisX(s, x0, top, plot_w, plot_h, 1.0, 0.2, "success rate", "%");
  auto X = [&](double rate) { return x0 + rate * plot_w; };
  auto interval = [&](double lo, double hi, double y, const std::string& cls) {
    const std::string st = "stroke=\"#222\" stroke-width=\"1.5\"";
    s.o << "<g class=\"" << cls << "\">\n";
    s.line(X(lo), y, X(hi), y, st);
    s.line(X(lo), y - 6, X(lo), y + 6, st);
    s.line(X(hi), y - 6, X(hi), y + 6, st);
    s.o << "</g>\n";
  };
  for (std::size_t v = 0; v < d.variants.size(); ++v) {
    const double y = top + v * row_h, mid = y + row_h / 2;
    rowLabel(s, mid + 4, d.variants[v].name);
    const SummaryRow* r = d.cells[scene][v].summary;
    if (!r) {
      s.text(x0 + 6, mid + 4, "no trials stored", "fill=\"#777\"");
      continue;
    }
    const std::string tip = d.variants[v].name + ": " + std::to_string(r->successes) + "/" +
                            std::to_string(r->trials) + " grasped, 95 % interval [" +
                            num(r->ci95_low, 3) + ", " + num(r->ci95_high, 3) + "]";
    // At least a sliver, so a variant that never grasped still shows its colour at 0.
    s.rect(x0, mid - 8, std::max(r->success_rate * plot_w, 3.0), 16,
           "class=\"bar\" data-variant=\"" + esc(d.variants[v].name) + "\" fill=\"" +
               variantColour(v) + "\"",
           tip);
    interval(r->ci95_low, r->ci95_high, mid, "interval");
    s.text(x0 + plot_w + 14, mid + 4,
           std::to_string(r->successes) + "/" + std::to_string(r->trials) + " = " +
               percent(r->success_rate) + "  [" + percent(r->ci95_low) + ", " +
               percent(r->ci95_high) + "]");
  }
  if (ref) {
    const double y = top + d.variants.size() * row_h, mid = y + row_h / 2;
    const double rate = static_cast<double>(sc.reference.successes) / sc.reference.trials;
    double lo, hi;
    wilsonInterval(sc.reference.successes, sc.reference.trials, &lo, &hi);
    s.line(x0, y + 1, x0 + plot_w, y + 1, "stroke=\"#bbb\" stroke-dasharray=\"3 3\"");
    s.text(kLabelW - 10, mid + 4, "published", "text-anchor=\"end\" font-style=\"italic\"",
           sc.reference.source);
    interval(lo, hi, mid, "interval reference");
    s.o << "<path class=\"reference\" d=\"M" << num(X(rate)) << " " << num(mid - 7)
        << "l7 7l-7 7l-7 -7z\" fill=\"#ffffff\" stroke=\"#222\" stroke-width=\"1.5\"><title>"
        << esc(sc.reference.source + ": " + std::to_string(sc.reference.successes) + "/" +
               std::to_string(sc.reference.trials))
        << "</title></path>\n";
    std::string t = std::to_string(sc.reference.successes) + "/" +
                    std::to_string(sc.reference.trials) + " = " + percent(rate) + "  [" +
                    percent(lo) + ", " + percent(hi) + "]";
    s.text(x0 + plot_w + 14, mid + 4, t, "font-style=\"italic\"");
  }
  return s.done();
}

/// A count per trial (probes, iterations) of every variant as one histogram: a group of bars per
/// value (or range of values), one bar per variant in its colour.
std::string histogram(const Data& d, std::size_t scene, const std::string& cls,
                      const std::string& what, int StoredTrial::*field) {
  const auto& cells = d.cells[scene];
  int max_v = 0;
  for (const auto& c : cells)
    for (const auto* t : c.trials) max_v = std::max(max_v, t->*field);
  // At most 16 groups: wider bins for long tails.
  const int bin_w = std::max(1, static_cast<int>(std::ceil((max_v + 1) / 16.0)));
  const int bins = max_v / bin_w + 1;
  std::vector<std::vector<int>> count(cells.size(), std::vector<int>(bins, 0));
  int max_count = 0;
  for (std::size_t v = 0; v < cells.size(); ++v)
    for (const auto* t : cells[v].trials)
      max_count = std::max(max_count, ++count[v][std::max(0, t->*field) / bin_w]);

  std::vector<LegendItem> legend;
  for (std::size_t v = 0; v < d.variants.size(); ++v)
    legend.push_back({clip(d.variants[v].name, kLabelChars), "box", variantColour(v)});
  const double x0 = 56, plot_w = kNarrow - x0 - 14;
  // Lay the legend out once to learn its height.
  const double legend_h = legendHeight(plot_w, legend);
  const double top = 8 + legend_h + 6, plot_h = 170;
  const double height = top + plot_h + 48;
  Svg s("chart histogram " + cls, kNarrow, height, what + " per trial on " + d.scenes[scene].name);
  drawLegend(s, x0, 4, plot_w, legend);
  const double step = niceStep(std::max(max_count, 1), 5);
  const double y_top = std::max(step, std::ceil(std::max(max_count, 1) / step) * step);
  const double group_w = plot_w / bins;
  // Every other group on a faint band, so that with many variants each bar's group is plain.
  for (int b = 1; b < bins; b += 2)
    s.rect(x0 + b * group_w, top, group_w, plot_h, "class=\"band\" fill=\"#f5f5f5\"");
  valueAxisY(s, x0, top, plot_w, plot_h, y_top, std::max(1.0, step), "trials");
  const double bar_w = std::min(28.0, group_w * 0.84 / std::max<std::size_t>(1, cells.size()));
  // Labels at least a gap apart: the widest label ("30-32" with wide bins) sets the spacing.
  const std::string widest =
      bin_w == 1 ? std::to_string(max_v)
                 : std::to_string((bins - 1) * bin_w) + "-" + std::to_string(bins * bin_w - 1);
  const int label_every =
      std::max(1, static_cast<int>(std::ceil((textWidth(widest) + 10) / group_w)));
  for (int b = 0; b < bins; ++b) {
    const double gx = x0 + b * group_w;
    const double left = gx + (group_w - bar_w * cells.size()) / 2;
    const std::string range =
        bin_w == 1 ? std::to_string(b)
                   : std::to_string(b * bin_w) + "-" + std::to_string((b + 1) * bin_w - 1);
    for (std::size_t v = 0; v < cells.size(); ++v) {
      const int n = count[v][b];
      if (n == 0) continue;
      const double h = n / y_top * plot_h;
      s.rect(left + v * bar_w, top + plot_h - h, bar_w - 1, h,
             "class=\"bar\" data-variant=\"" + esc(d.variants[v].name) + "\" fill=\"" +
                 variantColour(v) + "\"",
             d.variants[v].name + ": " + std::to_string(n) + " trial" + (n == 1 ? "" : "s") +
                 " with " + range + " " + what);
    }
    if (b % label_every == 0) {
      s.line(gx + group_w / 2, top + plot_h, gx + group_w / 2, top + plot_h + 4, "stroke=\"#444\"");
      s.text(gx + group_w / 2, top + plot_h + 17, range, "text-anchor=\"middle\"");
    }
  }
  s.line(x0, top + plot_h, x0 + plot_w, top + plot_h, "stroke=\"#444\"");
  s.text(x0 + plot_w / 2, top + plot_h + 36, what + " per trial", "text-anchor=\"middle\"");
  return s.done();
}

/// Mean time per stage per variant as stacked horizontal bars, with the total at the end.
std::string stageChart(const Data& d, std::size_t scene) {
  const auto& cells = d.cells[scene];
  double max_total = 0;
  for (const auto& c : cells) max_total = std::max(max_total, c.total_s);
  // Milliseconds for fast trials, seconds otherwise.
  const bool ms = max_total < 1.0;
  const double unit = ms ? 1000.0 : 1.0;
  const double step = niceStep(std::max(max_total * unit, 1e-3), 6);
  const double right = std::max(step, std::ceil(max_total * unit / step) * step);
  std::vector<LegendItem> legend;
  for (const auto& st : kStages) legend.push_back({st.name, "box", st.colour});
  const double plot_w = 640, row_h = 30;
  const double legend_h = legendHeight(kWide - kLabelW, legend);
  const double top = 8 + legend_h + 6, plot_h = cells.size() * row_h;
  const double height = top + plot_h + 48;
  Svg s("chart stages", kWide, height, "mean time per stage on " + d.scenes[scene].name);
  drawLegend(s, kLabelW, 4, kWide - kLabelW, legend);
  valueAxisX(s, kLabelW, top, plot_w, plot_h, right, step,
             std::string("mean time per trial (") + (ms ? "ms" : "s") + ")");
  for (std::size_t v = 0; v < cells.size(); ++v) {
    const Cell& c = cells[v];
    const double mid = top + v * row_h + row_h / 2;
    rowLabel(s, mid + 4, d.variants[v].name);
    if (c.timed == 0) {
      s.text(kLabelW + 6, mid + 4, c.trials.empty() ? "no trials stored" : "no times recorded",
             "fill=\"#777\"");
      continue;
    }
    double x = kLabelW;
    for (const auto& st : kStages) {
      const double w = c.mean.*st.time * unit / right * plot_w;
      if (w <= 0) continue;
      s.rect(x, mid - 8, w, 16,
             std::string("class=\"segment\" data-stage=\"") + st.name + "\" fill=\"" + st.colour +
                 "\"",
             d.variants[v].name + ", " + st.name + ": " + num(c.mean.*st.time * 1000, 1) +
                 " ms per trial");
      x += w;
    }
    s.text(kLabelW + plot_w + 14, mid + 4,
           (ms ? num(c.total_s * 1000, 0) + " ms" : num(c.total_s, 2) + " s") + "  (" +
               std::to_string(c.timed) + " trial" + (c.timed == 1 ? "" : "s") + ")");
  }
  return s.done();
}

// ---- HTML -----------------------------------------------------------------------------------

const char* kCss = R"css(
body { font-family: sans-serif; font-size: 14px; color: #222; background: #fff;
       max-width: 1100px; margin: 20px auto; padding: 0 16px; line-height: 1.4; }
h1 { font-size: 24px; margin: 0 0 6px; }
h2 { font-size: 19px; margin: 34px 0 8px; padding-top: 10px; border-top: 2px solid #ccc; }
h3 { font-size: 15px; margin: 20px 0 6px; }
table { border-collapse: collapse; margin: 6px 0 10px; }
th, td { border: 1px solid #d0d0d0; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f2f2f2; font-weight: 600; }
td.n { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td.v, th.v { white-space: nowrap; }
td.plugins { font-size: 12px; color: #444; }
table.outcomes, table.failed { font-size: 13px; }
td.zero { color: #bbb; }
tr.reference td { font-style: italic; background: #fafafa; }
code { font-family: monospace; font-size: 13px; background: #f4f4f4; padding: 0 3px; }
.meta { color: #555; }
.swatch { display: inline-block; width: 12px; height: 12px; margin-right: 6px;
          vertical-align: -1px; }
.charts { display: flex; flex-wrap: wrap; gap: 10px; }
.charts figure { margin: 0; }
figure { margin: 0 0 6px; }
figcaption { color: #555; font-size: 13px; max-width: 1040px; }
svg { display: block; max-width: 100%; height: auto; }
svg text { font-family: sans-serif; font-size: 12px; }
details summary { cursor: pointer; margin: 4px 0; }
.note { color: #666; font-size: 13px; }
)css";

std::string swatch(const std::string& colour) {
  return "<span class=\"swatch\" style=\"background:" + colour + "\"></span>";
}

std::string td(const std::string& s, const std::string& cls = "") {
  return "<td" + (cls.empty() ? "" : " class=\"" + cls + "\"") + ">" + s + "</td>";
}

std::string tdCount(int n) {
  return td(std::to_string(n), n == 0 ? "n zero" : "n");
}

void header(std::ostream& h, const Data& d) {
  h << "<h1>Experiment <code>" << esc(d.experiment.empty() ? "(unnamed)" : d.experiment)
    << "</code></h1>\n<p class=\"meta\">seed " << esc(d.seed) << " &middot; experiment file <code>"
    << esc(d.experiment_file) << "</code> &middot; experiment id <code>" << esc(d.experiment_id)
    << "</code> &middot; results <code>" << esc(d.db) << "</code> &middot; " << d.trials.size()
    << " trial" << (d.trials.size() == 1 ? "" : "s") << " stored</p>\n";

  h << "<h3>Runs</h3>\n<table class=\"runs\"><tr><th>run</th><th>started (UTC)</th><th>git "
       "describe</th><th>host</th><th>pretouch</th><th>shard</th><th>jobs</th><th>trials</"
       "th><th>wall time</th><th>command line</th></tr>\n";
  for (const auto& r : d.runs)
    h << "<tr>" << td(std::to_string(r.id), "n") << td(esc(r.info.started_at))
      << td("<code>" + esc(r.info.git_describe) + "</code>") << td(esc(r.info.host))
      << td(esc(r.info.framework_version)) << td(esc(r.info.shard))
      << td(std::to_string(r.info.jobs), "n") << td(std::to_string(r.trials_run), "n")
      << td(r.wall_s > 0 ? num(r.wall_s, 1) + " s" : "unfinished", "n")
      << td("<code>" + esc(r.info.command_line) + "</code>") << "</tr>\n";
  h << "</table>\n";

  h << "<h3>Variants</h3>\n<table class=\"variants\"><tr><th>variant</th><th>config</"
       "th><th>overrides</th><th>plugins</th><th>config hash</th></tr>\n";
  for (std::size_t v = 0; v < d.variants.size(); ++v) {
    const auto& x = d.variants[v];
    std::string sets;
    for (const auto& s : x.sets)
      sets += (sets.empty() ? "" : "<br>") + ("<code>" + esc(s) + "</code>");
    h << "<tr>" << td(swatch(variantColour(v)) + esc(x.name), "v")
      << td("<code>" + esc(x.config_file) + "</code>") << td(sets.empty() ? "none" : sets)
      << td(esc(x.plugins), "plugins") << td("<code>" + esc(x.config_hash) + "</code>")
      << "</tr>\n";
  }
  h << "</table>\n";

  h << "<h3>Scenes</h3>\n<table class=\"scenes\"><tr><th>scene</th><th>file</th><th>trials "
       "per variant</th><th>published</th></tr>\n";
  for (const auto& s : d.scenes) {
    std::string ref = "none";
    if (s.reference.trials > 0) {
      ref = esc(s.reference.source) + ": " + std::to_string(s.reference.successes) + "/" +
            std::to_string(s.reference.trials) + " grasped";
      if (s.reference.probes_per_grasp >= 0)
        ref += ", " + num(s.reference.probes_per_grasp, 2) + " probes per grasp";
    }
    h << "<tr>" << td("<a href=\"#" + anchor(s.name) + "\">" + esc(s.name) + "</a>")
      << td("<code>" + esc(s.file) + "</code>") << td(std::to_string(s.trials), "n") << td(ref)
      << "</tr>\n";
  }
  h << "</table>\n";
}

/// Success rates at a glance: a scene per row, a variant per column.
void overview(std::ostream& h, const Data& d) {
  h << "<h3>Success rate at a glance</h3>\n<table class=\"overview\"><tr><th>scene</th>";
  for (std::size_t v = 0; v < d.variants.size(); ++v)
    h << "<th class=\"v\">" << swatch(variantColour(v)) << esc(d.variants[v].name) << "</th>";
  h << "</tr>\n";
  for (std::size_t s = 0; s < d.scenes.size(); ++s) {
    h << "<tr>"
      << td("<a href=\"#" + anchor(d.scenes[s].name) + "\">" + esc(d.scenes[s].name) + "</a>");
    for (std::size_t v = 0; v < d.variants.size(); ++v) {
      const SummaryRow* r = d.cells[s][v].summary;
      h << (r ? td(std::to_string(r->successes) + "/" + std::to_string(r->trials) + " (" +
                       percent(r->success_rate) + ")",
                   "n")
              : td("-", "n zero"));
    }
    h << "</tr>\n";
  }
  h << "</table>\n";
}

void outcomeTable(std::ostream& h, const Data& d, std::size_t scene) {
  h << "<table class=\"outcomes\"><tr><th>variant</th><th>trials</th>";
  // Outcome names break after their underscores, so the table fits the page.
  for (const auto& o : d.outcomes) {
    std::string name = esc(o);
    for (std::size_t i = name.find('_'); i != std::string::npos; i = name.find('_', i + 6))
      name.replace(i, 1, "_<wbr>");
    h << "<th>" << name << "</th>";
  }
  h << "<th>success rate [95 % interval]</th><th>mean probes</th><th>probes per grasp</"
       "th><th>disturbed</th><th>mean iterations</th></tr>\n";
  for (std::size_t v = 0; v < d.variants.size(); ++v) {
    const SummaryRow* r = d.cells[scene][v].summary;
    h << "<tr data-variant=\"" << esc(d.variants[v].name) << "\">"
      << td(swatch(variantColour(v)) + esc(d.variants[v].name), "v");
    if (!r) {
      h << "<td colspan=\"" << d.outcomes.size() + 6 << "\">no trials stored</td></tr>\n";
      continue;
    }
    h << tdCount(r->trials);
    for (const auto& o : d.outcomes) {
      const auto it = r->outcomes.find(o);
      h << tdCount(it == r->outcomes.end() ? 0 : it->second);
    }
    h << td(num(r->success_rate, 2) + " [" + num(r->ci95_low, 2) + ", " + num(r->ci95_high, 2) +
                "]",
            "n")
      << td(num(r->mean_probes, 2), "n")
      << td(r->successes ? num(r->mean_probes_per_grasp, 2) : "-", "n") << tdCount(r->disturbed)
      << td(num(r->mean_iterations, 2), "n") << "</tr>\n";
  }
  const ReferenceRow& ref = d.scenes[scene].reference;
  if (ref.trials > 0) {
    double lo, hi;
    wilsonInterval(ref.successes, ref.trials, &lo, &hi);
    h << "<tr class=\"reference\">" << td("published: " + esc(ref.source))
      << td(std::to_string(ref.trials), "n");
    for (const auto& o : d.outcomes)
      h << (o == "grasped" ? td(std::to_string(ref.successes), "n") : td(""));
    h << td(num(static_cast<double>(ref.successes) / ref.trials, 2) + " [" + num(lo, 2) + ", " +
                num(hi, 2) + "]",
            "n")
      << td("") << td(ref.probes_per_grasp >= 0 ? num(ref.probes_per_grasp, 2) : "", "n") << td("")
      << td("") << "</tr>\n";
  }
  h << "</table>\n";
}

void failedTrials(std::ostream& h, const Data& d, std::size_t scene, bool have_records) {
  std::vector<std::pair<std::size_t, const StoredTrial*>> failed;
  for (std::size_t v = 0; v < d.variants.size(); ++v)
    for (const auto* t : d.cells[scene][v].trials)
      if (t->outcome != toString(TrialOutcome::grasped)) failed.push_back({v, t});
  h << "<h3>Trials that did not grasp</h3>\n";
  if (failed.empty()) {
    h << "<p class=\"note\">Every trial grasped.</p>\n";
    return;
  }
  // Long lists fold (a <details> opens without script).
  h << "<details class=\"failed\"" << (failed.size() <= 30 ? " open" : "") << "><summary>"
    << failed.size() << " trial" << (failed.size() == 1 ? "" : "s") << "</summary>\n"
    << "<table class=\"failed\"><tr><th>variant</th><th>trial</th><th>seed</th><th>outcome</"
       "th><th>probes</th><th>reason</th><th>picture</th></tr>\n";
  for (const auto& [v, t] : failed) {
    const std::string key = ResultsStore::trialKey(t->variant, t->scene, t->index);
    std::string picture = "not recorded";
    if (const auto p = d.pictures.find(key); p != d.pictures.end())
      picture = "<a class=\"picture\" href=\"" + href(p->second) + "\">trial.svg</a>";
    else if (const auto r = d.record_dirs.find(key); r != d.record_dirs.end())
      picture = "<a class=\"record\" href=\"" + href(r->second) + "/\">record</a> (no picture)";
    else if (!have_records)
      picture = "-";
    h << "<tr>" << td(swatch(variantColour(v)) + esc(t->variant), "v")
      << td(std::to_string(t->index), "n") << td(std::to_string(t->seed), "n")
      << td(esc(t->outcome)) << tdCount(t->probes) << td(esc(t->reason)) << td(picture)
      << "</tr>\n";
  }
  h << "</table>\n</details>\n";
  if (!have_records)
    h << "<p class=\"note\">Run <code>pretouch bench ... --record-failures DIR</code> and "
         "<code>pretouch report ... --records DIR</code> to link each trial's picture.</p>\n";
}

/// The verdict of `judge` on a trial, or null.
const StoredVerdict* verdictOf(const StoredTrial& t, const std::string& judge) {
  for (const auto& v : t.verdicts)
    if (v.judge == judge) return &v;
  return nullptr;
}

/// Where the hardware judged grasps two ways (the sim's `judge: both`): per variant, how often
/// the geometric judge agreed with the physics judge, and the trials where they differ, with
/// both reasons. Nothing when no trial of the scene has both verdicts.
void judgeAgreement(std::ostream& h, const Data& d, std::size_t scene) {
  struct Row {
    std::size_t v = 0;
    int both = 0, agree = 0, geometric = 0, physics = 0;
    std::vector<const StoredTrial*> differ;
  };
  std::vector<Row> rows;
  for (std::size_t v = 0; v < d.variants.size(); ++v) {
    Row r;
    r.v = v;
    for (const auto* t : d.cells[scene][v].trials) {
      const StoredVerdict* g = verdictOf(*t, "geometric");
      const StoredVerdict* p = verdictOf(*t, "physics");
      if (!g || !p) continue;
      ++r.both;
      r.geometric += g->success;
      r.physics += p->success;
      if (g->success == p->success)
        ++r.agree;
      else
        r.differ.push_back(t);
    }
    if (r.both > 0) rows.push_back(r);
  }
  if (rows.empty()) return;
  h << "<h3>Geometric judge against the physics judge</h3>\n"
    << "<table class=\"judges\"><tr><th>variant</th><th>grasps judged both ways</th>"
       "<th>geometric success</th><th>physics success</th><th>agreement</th></tr>\n";
  for (const Row& r : rows)
    h << "<tr>" << td(swatch(variantColour(r.v)) + esc(d.variants[r.v].name), "v")
      << tdCount(r.both) << tdCount(r.geometric) << tdCount(r.physics)
      << td(std::to_string(r.agree) + " (" + percent(static_cast<double>(r.agree) / r.both) + ")",
            "n")
      << "</tr>\n";
  h << "</table>\n";
  std::size_t differ = 0;
  for (const Row& r : rows) differ += r.differ.size();
  if (differ == 0) {
    h << "<p class=\"note\">The judges agree on every grasp.</p>\n";
    return;
  }
  h << "<details class=\"failed\"" << (differ <= 30 ? " open" : "") << "><summary>" << differ
    << " grasp" << (differ == 1 ? "" : "s") << " where they differ</summary>\n"
    << "<table class=\"failed\"><tr><th>variant</th><th>trial</th><th>seed</th><th>geometric"
       "</th><th>physics</th><th>physics numbers</th></tr>\n";
  for (const Row& r : rows)
    for (const auto* t : r.differ) {
      const StoredVerdict* g = verdictOf(*t, "geometric");
      const StoredVerdict* p = verdictOf(*t, "physics");
      auto verdict = [](const StoredVerdict* v) {
        return std::string(v->success ? "success: " : "failure: ") + v->reason;
      };
      h << "<tr>" << td(swatch(variantColour(r.v)) + esc(t->variant), "v")
        << td(std::to_string(t->index), "n") << td(std::to_string(t->seed), "n")
        << td(esc(verdict(g))) << td(esc(verdict(p))) << td(esc(p->numbers)) << "</tr>\n";
    }
  h << "</table>\n</details>\n";
}

std::string renderHtml(const Data& d, bool have_records) {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
    << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
    << "<title>pretouch report: " << esc(d.experiment) << "</title>\n<style>" << kCss
    << "</style>\n</head>\n<body>\n";
  header(h, d);
  if (d.trials.empty()) {
    h << "<p class=\"note\">No trial is stored yet.</p>\n</body>\n</html>\n";
    return h.str();
  }
  overview(h, d);
  for (std::size_t s = 0; s < d.scenes.size(); ++s) {
    const StoredScene& sc = d.scenes[s];
    h << "<section class=\"scene\" id=\"" << anchor(sc.name) << "\">\n<h2>Scene <code>"
      << esc(sc.name) << "</code></h2>\n<p class=\"meta\"><code>" << esc(sc.file)
      << "</code></p>\n";
    h << "<h3>Success rate</h3>\n<figure>" << successChart(d, s)
      << "<figcaption>Grasped trials over all trials of each variant, with the Wilson score "
         "interval at 95 %. Variants ran on the same seeds (paired).</figcaption></figure>\n";
    h << "<div class=\"charts\">\n<figure><h3>Probes per trial</h3>"
      << histogram(d, s, "probes", "probes", &StoredTrial::probes)
      << "</figure>\n<figure><h3>Iterations per trial</h3>"
      << histogram(d, s, "iterations", "iterations", &StoredTrial::iterations)
      << "</figure>\n</div>\n";
    h << "<h3>Mean time per stage</h3>\n<figure>" << stageChart(d, s)
      << "<figcaption>Seconds per trial in each stage (setup: capture, integrate, segment, "
         "priors; then every iteration's plan, stability, motion, probe and grasp), averaged "
         "over the trials that returned a record.</figcaption></figure>\n";
    h << "<h3>Outcomes</h3>\n";
    outcomeTable(h, d, s);
    judgeAgreement(h, d, s);
    failedTrials(h, d, s, have_records);
    h << "</section>\n";
  }
  h << "</body>\n</html>\n";
  return h.str();
}

// ---- CSV ------------------------------------------------------------------------------------

std::string summaryCsv(const Data& d) {
  std::ostringstream c;
  c << "variant,scene,trials,successes,success_rate,ci95_low,ci95_high,mean_probes,"
       "mean_probes_per_grasp,mean_iterations,disturbed";
  for (const auto& o : d.outcomes) c << "," << csv(o);
  for (const auto& st : kStages) c << ",mean_" << st.name << "_s";
  c << ",mean_total_s,reference_source,reference_trials,reference_successes,"
       "reference_probes_per_grasp\n";
  for (std::size_t s = 0; s < d.scenes.size(); ++s)
    for (std::size_t v = 0; v < d.variants.size(); ++v) {
      const Cell& cell = d.cells[s][v];
      const SummaryRow* r = cell.summary;
      if (!r) continue;
      c << csv(r->variant) << "," << csv(r->scene) << "," << r->trials << "," << r->successes << ","
        << real(r->success_rate) << "," << real(r->ci95_low) << "," << real(r->ci95_high) << ","
        << real(r->mean_probes) << "," << (r->successes ? real(r->mean_probes_per_grasp) : "")
        << "," << real(r->mean_iterations) << "," << r->disturbed;
      for (const auto& o : d.outcomes) {
        const auto it = r->outcomes.find(o);
        c << "," << (it == r->outcomes.end() ? 0 : it->second);
      }
      for (const auto& st : kStages) c << "," << (cell.timed ? real(cell.mean.*st.time) : "");
      c << "," << (cell.timed ? real(cell.total_s) : "");
      const ReferenceRow& ref = d.scenes[s].reference;
      if (ref.trials > 0)
        c << "," << csv(ref.source) << "," << ref.trials << "," << ref.successes << ","
          << (ref.probes_per_grasp >= 0 ? real(ref.probes_per_grasp) : "") << "\n";
      else
        c << ",,,,\n";
    }
  return c.str();
}

std::string trialsCsv(const Data& d) {
  std::ostringstream c;
  c << "variant,scene,trial,seed,outcome,reason,probes,iterations,disturbances,grasp_executed,"
       "judge_success,judge_disturbed,judge_reason,frame_returns,cells_after_depth,"
       "cells_after_priors,run,elapsed_s,wall_s";
  for (const auto& st : kStages) c << "," << st.name << "_s";
  c << ",picture,geometric_success,physics_success,physics_reason,physics_numbers\n";
  for (const auto& t : d.trials) {
    const auto p = d.pictures.find(ResultsStore::trialKey(t.variant, t.scene, t.index));
    c << csv(t.variant) << "," << csv(t.scene) << "," << t.index << "," << t.seed << ","
      << csv(t.outcome) << "," << csv(t.reason) << "," << t.probes << "," << t.iterations << ","
      << t.disturbances << "," << t.grasp_executed << "," << t.judge_success << ","
      << t.judge_disturbed << "," << csv(t.judge_reason) << "," << t.frame_returns << ","
      << t.cells_after_depth << "," << t.cells_after_priors << "," << t.run << ","
      << real(t.elapsed_s) << "," << real(t.wall_s);
    for (const auto& st : kStages) c << "," << real(t.times.*st.time);
    c << "," << (p == d.pictures.end() ? "" : csv(p->second));
    // Empty where the hardware judged the grasp one way only.
    const StoredVerdict* g = verdictOf(t, "geometric");
    const StoredVerdict* ph = verdictOf(t, "physics");
    c << "," << (g ? std::to_string(g->success) : "") << ","
      << (ph ? std::to_string(ph->success) : "") << "," << (ph ? csv(ph->reason) : "") << ","
      << (ph ? csv(ph->numbers) : "") << "\n";
  }
  return c.str();
}

// ---- writing --------------------------------------------------------------------------------

/// Writes every file into `dir` (created if missing) so that none is ever half-written: each goes
/// to a temporary name first and is renamed into place once all of them were written. On failure
/// the temporaries (and `dir`, if this made it) are removed and Error names the problem.
void writeFiles(const fs::path& dir,
                const std::vector<std::pair<std::string, std::string>>& files) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw Error(dir.string() + ": exists and is not a directory; choose another -o");
  for (const auto& [name, text] : files)
    if (fs::is_directory(dir / name, ec))
      throw Error((dir / name).string() + ": is a directory; choose another -o");
  const bool made = !fs::exists(dir, ec);
  if (made && !fs::create_directories(dir, ec))
    throw Error(dir.string() + ": cannot create the report's directory (" + ec.message() + ")");
  std::vector<fs::path> temps;
  auto cleanUp = [&] {
    for (const auto& t : temps) fs::remove(t, ec);
    if (made) fs::remove(dir, ec);  // only if empty: nothing of anyone else's goes
  };
  for (const auto& [name, text] : files) {
    const fs::path tmp = dir / ("." + name + ".partial");
    temps.push_back(tmp);
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f || !f.flush()) {
      cleanUp();
      throw Error((dir / name).string() +
                  ": cannot write (check the directory's permissions and free space)");
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    fs::rename(temps[i], dir / files[i].first, ec);
    if (ec) {
      const std::string msg = ec.message();
      cleanUp();
      throw Error((dir / files[i].first).string() + ": cannot write (" + msg + ")");
    }
  }
}

int report(const ReportOptions& o) {
  Data d = readData(o.db);
  const fs::path out(o.out);
  findRecords(d, o.records, out);
  const std::string html = renderHtml(d, !o.records.empty());
  writeFiles(out,
             {{"index.html", html}, {"summary.csv", summaryCsv(d)}, {"trials.csv", trialsCsv(d)}});
  std::size_t failed = 0;
  for (const auto& t : d.trials) failed += t.outcome != toString(TrialOutcome::grasped);
  std::cout << "wrote " << (out / "index.html").string() << " (" << d.scenes.size() << " scene"
            << (d.scenes.size() == 1 ? "" : "s") << " x " << d.variants.size() << " variant"
            << (d.variants.size() == 1 ? "" : "s") << ", " << d.trials.size() << " trials, "
            << failed << " not grasped";
  if (!o.records.empty()) std::cout << ", " << d.pictures.size() << " linked to their picture";
  std::cout << "), " << (out / "summary.csv").string() << ", " << (out / "trials.csv").string()
            << "\n";
  return kExitOk;
}

}  // namespace

void addReportCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "report",
      "Write a results database of `pretouch bench` as a web page (DIR/index.html) and CSV");
  auto o = std::make_shared<ReportOptions>();
  cmd->add_option("results", o->db, "Results database (pretouch bench --out)")->required();
  cmd->add_option("-o,--out", o->out, "Directory of the report (created if missing)")->required();
  cmd->add_option("--records", o->records,
                  "The DIR of `pretouch bench --record-failures DIR`: link each failed trial's "
                  "picture");
  cmd->callback([o, &exit_code] {
    try {
      exit_code = report(*o);
    } catch (const BadInput& e) {
      std::cerr << "pretouch report: " << e.what() << "\n";
      exit_code = kExitBadConfig;
    } catch (const Error& e) {
      std::cerr << "pretouch report: " << e.what() << "\n";
      exit_code = kExitFailure;
    }
  });
}

}  // namespace pretouch::cli
