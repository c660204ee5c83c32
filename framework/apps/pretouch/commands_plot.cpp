// `pretouch plot DIR`: a picture of a trial that `pretouch run CONFIG --record DIR` recorded.
// Reads DIR/trial.json and DIR/iter_NN_cloud.pcd and writes DIR/trial.svg by hand (plain SVG 1.1,
// no dependency): one panel per iteration with a front view (world y-z, as the robot looks along
// +x, so +y is on the left) and a top view (world x-y, +x up) of the probabilistic cloud at one
// scale, the candidate's contacts and closing axis, and the probes.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <sstream>

#include "commands.hpp"
#include "markup.hpp"
#include "pretouch/engine/trial_record.hpp"

namespace fs = std::filesystem;

namespace pretouch::cli {
namespace {

/// Input that cannot be plotted (missing, malformed): exit code 2.
struct BadInput : Error {
  using Error::Error;
};

struct CloudPoint {
  Vec3 p_m;
  double p = 0.0;  ///< Occupancy probability.
};

/// One iteration as drawn: its record (the framework's trial record) and its cloud, read from
/// the iter_NN_cloud.pcd beside trial.json and perhaps subsampled.
struct Panel {
  IterationRecord rec;
  std::vector<CloudPoint> cloud;
  std::size_t cloud_cells = 0;  ///< Before subsampling.
};

struct Picture {
  TrialResult trial;
  std::vector<Panel> panels;
};

// ---- reading ------------------------------------------------------------------------------

/// Reads a PCD with fields x y z and an occupancy field (`intensity`, as savePcd writes; `p`
/// also accepted), DATA ascii.
std::vector<CloudPoint> readCloudPcd(const fs::path& path) {
  std::ifstream in(path);
  if (!in)
    throw BadInput(path.string() +
                   ": cannot read the iteration's cloud; the record is incomplete " +
                   "(re-record the trial with `pretouch run CONFIG --record DIR`)");
  auto bad = [&](std::size_t line, const std::string& what) {
    return BadInput(path.string() + ":" + std::to_string(line) + ": " + what);
  };
  std::string line;
  std::size_t n_line = 0;
  std::vector<std::string> fields;
  long points = -1;
  bool data = false;
  while (std::getline(in, line)) {
    ++n_line;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "FIELDS") {
      for (std::string f; ls >> f;) fields.push_back(f);
    } else if (key == "POINTS") {
      if (!(ls >> points) || points < 0) throw bad(n_line, "POINTS is not a count");
    } else if (key == "DATA") {
      std::string kind;
      ls >> kind;
      if (kind != "ascii")
        throw bad(n_line,
                  "DATA " + kind + " is not supported; only ascii PCD (as --record writes)");
      data = true;
      break;
    }
  }
  if (!data) throw bad(n_line, "no DATA line: not a PCD file");
  auto column = [&](std::initializer_list<const char*> names) {
    for (const char* n : names) {
      const auto it = std::find(fields.begin(), fields.end(), n);
      if (it != fields.end()) return static_cast<int>(it - fields.begin());
    }
    return -1;
  };
  const int cx = column({"x"}), cy = column({"y"}), cz = column({"z"}),
            cp = column({"intensity", "p"});
  if (cx < 0 || cy < 0 || cz < 0 || cp < 0)
    throw bad(n_line, "FIELDS must include x y z and intensity (the occupancy probability)");
  std::vector<CloudPoint> out;
  if (points > 0) out.reserve(static_cast<std::size_t>(std::min(points, 10'000'000L)));
  std::vector<double> v(fields.size());
  while (std::getline(in, line)) {
    ++n_line;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ls(line);
    for (double& x : v)
      if (!(ls >> x)) throw bad(n_line, "expected " + std::to_string(fields.size()) + " numbers");
    const CloudPoint c{Vec3(v[cx], v[cy], v[cz]), v[cp]};
    if (c.p_m.allFinite() && std::isfinite(c.p)) out.push_back(c);
  }
  if (points >= 0 && static_cast<long>(out.size()) > points)
    throw bad(n_line, "more points than POINTS says (" + std::to_string(points) + ")");
  if (points >= 0 && static_cast<long>(out.size()) < points)
    throw bad(n_line, "the file ends after " + std::to_string(out.size()) + " of " +
                          std::to_string(points) + " points (truncated?)");
  return out;
}

// ---- drawing ------------------------------------------------------------------------------

/// Viridis-like ramp over p in [0.5, 1].
std::string colourOf(double p) {
  static const std::array<std::array<double, 3>, 5> stops{
      {{68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  const double t = std::clamp((p - 0.5) / 0.5, 0.0, 1.0) * (stops.size() - 1);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - static_cast<double>(i);
  char b[8];
  std::snprintf(b, sizeof b, "#%02x%02x%02x",
                static_cast<int>(std::lround(stops[i][0] + f * (stops[i + 1][0] - stops[i][0]))),
                static_cast<int>(std::lround(stops[i][1] + f * (stops[i + 1][1] - stops[i][1]))),
                static_cast<int>(std::lround(stops[i][2] + f * (stops[i + 1][2] - stops[i][2]))));
  return b;
}

bool inside(const Box& b, const Vec3& p) {
  return (p.array() >= b.min_m.array()).all() && (p.array() <= b.max_m.array()).all();
}

constexpr int kBins = 20;  ///< Colour steps of p over [0.5, 1].

/// One orthographic view: world point -> SVG pixel. Both views use the same scale (px per m).
struct View {
  enum Kind { front, top } kind;
  double x0, y0;  ///< Top-left pixel of the plot area.
  double scale;   ///< px per metre.
  Box bounds;     ///< World box shown.
  double width() const { return (bounds.max_m.y() - bounds.min_m.y()) * scale; }
  double height() const {
    return kind == front ? (bounds.max_m.z() - bounds.min_m.z()) * scale
                         : (bounds.max_m.x() - bounds.min_m.x()) * scale;
  }
  // Horizontal: world y, +y on the left (the robot's view); vertical: z up, or x away (up).
  double px(const Vec3& p) const { return x0 + (bounds.max_m.y() - p.y()) * scale; }
  double py(const Vec3& p) const {
    return y0 + (kind == front ? bounds.max_m.z() - p.z() : bounds.max_m.x() - p.x()) * scale;
  }
  double depth(const Vec3& p) const { return kind == front ? -p.x() : p.z(); }
};

/// Tick spacing: a round number of millimetres, at least 34 px apart so labels do not touch.
double tickStep_m(double range_m, double scale_px_per_m) {
  for (double s : {0.01, 0.02, 0.05, 0.1, 0.2, 0.5})
    if (range_m / s <= 7 && s * scale_px_per_m >= 34) return s;
  return 1.0;
}

class Svg {
 public:
  std::ostringstream o;
  void line(double x1, double y1, double x2, double y2, const std::string& attrs) {
    o << "<line x1=\"" << num(x1) << "\" y1=\"" << num(y1) << "\" x2=\"" << num(x2) << "\" y2=\""
      << num(y2) << "\" " << attrs << "/>\n";
  }
  void text(double x, double y, const std::string& s, const std::string& attrs = "") {
    o << "<text x=\"" << num(x) << "\" y=\"" << num(y) << "\"" << (attrs.empty() ? "" : " ")
      << attrs << ">" << esc(s) << "</text>\n";
  }
};

void drawAxes(Svg& s, const View& v, const std::string& title) {
  const double w = v.width(), h = v.height();
  s.o << "<rect x=\"" << num(v.x0) << "\" y=\"" << num(v.y0) << "\" width=\"" << num(w)
      << "\" height=\"" << num(h) << "\" fill=\"#fafafa\" stroke=\"#888\"/>\n";
  s.text(v.x0, v.y0 - 6, title, "class=\"view-title\"");
  // Horizontal: world y in mm (decreasing to the right).
  const Box& b = v.bounds;
  const double sy = tickStep_m(b.max_m.y() - b.min_m.y(), v.scale);
  for (double y = std::ceil(b.min_m.y() / sy) * sy; y <= b.max_m.y() + 1e-9; y += sy) {
    const double X = v.px(Vec3(0, y, 0));
    s.line(X, v.y0 + h, X, v.y0 + h + 4, "stroke=\"#444\"");
    s.text(X, v.y0 + h + 15, num(y * 1000, 0), "text-anchor=\"middle\"");
  }
  s.text(v.x0 + w / 2, v.y0 + h + 30, "world y (mm), +y left", "text-anchor=\"middle\"");
  // Vertical: z or x in mm.
  const double lo = v.kind == View::front ? b.min_m.z() : b.min_m.x();
  const double hi = v.kind == View::front ? b.max_m.z() : b.max_m.x();
  const double st = tickStep_m(hi - lo, v.scale);
  for (double a = std::ceil(lo / st) * st; a <= hi + 1e-9; a += st) {
    const Vec3 p = v.kind == View::front ? Vec3(0, 0, a) : Vec3(a, 0, 0);
    const double Y = v.py(p);
    s.line(v.x0 - 4, Y, v.x0, Y, "stroke=\"#444\"");
    s.text(v.x0 - 6, Y + 4, num(a * 1000, 0), "text-anchor=\"end\"");
  }
  const double cx = v.x0 - 44, cy = v.y0 + h / 2;
  s.o << "<text x=\"" << num(cx) << "\" y=\"" << num(cy) << "\" text-anchor=\"middle\" "
      << "transform=\"rotate(-90 " << num(cx) << " " << num(cy) << ")\">"
      << (v.kind == View::front ? "world z (mm)" : "world x (mm), forward") << "</text>\n";
}

void drawCloud(Svg& s, const View& v, const std::vector<CloudPoint>& cloud, double cell_px,
               const std::string& clip) {
  // One path per colour step, low p first so that evidence (high p) is drawn on top; each point
  // is the square cap of a tiny segment (compact; zero-length ones are dropped by some viewers).
  std::array<std::string, kBins> paths;
  for (const auto& c : cloud) {
    if (!inside(v.bounds, c.p_m)) continue;  // clipped anyway; keeps the file small
    const int bin = std::clamp(static_cast<int>((c.p - 0.5) / 0.5 * kBins), 0, kBins - 1);
    // Whole pixels: half a pixel is well below a cell's size, and it keeps the file small.
    paths[bin] += "M" + num(v.px(c.p_m), 0) + " " + num(v.py(c.p_m), 0) + "h.01";
  }
  s.o << "<g class=\"cloud\" clip-path=\"url(#" << clip << ")\" fill=\"none\" stroke-width=\""
      << num(cell_px, 2) << "\" stroke-linecap=\"square\">\n";
  for (int b = 0; b < kBins; ++b)
    if (!paths[b].empty())
      s.o << "<path stroke=\"" << colourOf(0.5 + (b + 0.5) / kBins * 0.5) << "\" d=\"" << paths[b]
          << "\"/>\n";
  s.o << "</g>\n";
}

void drawCross(Svg& s, double x, double y, double r, const std::string& colour,
               const std::string& cls = "") {
  s.o << "<path" << (cls.empty() ? "" : " class=\"" + cls + "\"") << " d=\"M" << num(x - r) << " "
      << num(y - r) << "L" << num(x + r) << " " << num(y + r) << "M" << num(x - r) << " "
      << num(y + r) << "L" << num(x + r) << " " << num(y - r) << "\" stroke=\"" << colour
      << "\" stroke-width=\"2\"/>\n";
}

void drawOverlay(Svg& s, const View& v, const Panel& it, const std::string& clip) {
  s.o << "<g clip-path=\"url(#" << clip << ")\">\n";
  if (it.rec.has_candidate) {
    // Approach: pregrasp -> grasp tool origin.
    const Vec3 a = it.rec.candidate.world_T_pregrasp.translation(),
               b = it.rec.candidate.world_T_tool.translation();
    s.line(
        v.px(a), v.py(a), v.px(b), v.py(b),
        "class=\"approach\" stroke=\"#999\" stroke-width=\"1.2\" marker-end=\"url(#head-grey)\"");
    // Closing axis through the contacts' midpoint, as long as the opening.
    const Vec3 axis =
        it.rec.candidate.world_T_tool.linear() * GripperModel::closingDirection(Finger::left);
    const Vec3 mid =
        0.5 * (it.rec.candidate.contacts_world[0] + it.rec.candidate.contacts_world[1]);
    const Vec3 e0 = mid - 0.5 * it.rec.candidate.opening_m * axis,
               e1 = mid + 0.5 * it.rec.candidate.opening_m * axis;
    s.line(v.px(e0), v.py(e0), v.px(e1), v.py(e1),
           "class=\"closing-axis\" stroke=\"#c0392b\" stroke-width=\"1.5\" "
           "stroke-dasharray=\"5 3\"");
    for (int f = 0; f < 2; ++f) {
      const Vec3& c = it.rec.candidate.contacts_world[f];
      s.o << "<circle class=\"contact\" cx=\"" << num(v.px(c)) << "\" cy=\"" << num(v.py(c))
          << "\" r=\"5\" fill=\"#fff\" fill-opacity=\"0.6\" stroke=\"#c0392b\" "
             "stroke-width=\"2\"/>\n";
      s.text(v.px(c) + 7, v.py(c) - 5, f == 0 ? "L" : "R", "fill=\"#c0392b\" font-weight=\"bold\"");
    }
  }
  for (const auto& p : it.rec.probes) {
    const Vec3 a = p.motion.world_T_sensor_start.translation();
    if (!p.skipped.empty()) {
      const Vec3 b = a + p.motion.travel_m * p.motion.direction;
      s.line(v.px(a), v.py(a), v.px(b), v.py(b),
             "class=\"probe skipped\" stroke=\"#999\" stroke-width=\"1.5\" "
             "stroke-dasharray=\"2 2\" marker-end=\"url(#head-grey)\"");
      continue;
    }
    const Vec3 b = a + std::max(p.result.travelled_m, 1e-4) * p.motion.direction;
    s.line(v.px(a), v.py(a), v.px(b), v.py(b),
           "class=\"probe\" stroke=\"#1f4e99\" stroke-width=\"2\" marker-end=\"url(#head-blue)\"");
    if (p.result.disturbed) {
      drawCross(s, v.px(b), v.py(b), 6, "#e01010", "touched");
    } else if (p.result.detected) {
      const Vec3& d = p.result.detection_point_m;
      s.o << "<circle class=\"detection\" cx=\"" << num(v.px(d)) << "\" cy=\"" << num(v.py(d))
          << "\" r=\"4.5\" fill=\"#ff8c00\" stroke=\"#000\" stroke-width=\"1\"/>\n";
    } else {
      drawCross(s, v.px(b), v.py(b), 5, "#1f4e99", "nothing");
    }
  }
  s.o << "</g>\n";
}

/// At most `n` bytes of `s` (cut at a space where possible), "..." marking the cut; the full
/// text is in trial.json.
std::string shorten(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  std::size_t cut = s.rfind(' ', n);
  if (cut == std::string::npos || cut < n / 2) cut = n;
  // Do not split a UTF-8 sequence.
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut) + " ...";
}

std::string iterationTitle(const Panel& it) {
  std::string t = "iteration " + std::to_string(it.rec.index) + ": ";
  if (it.rec.has_candidate)
    t += it.rec.candidate.family + ", s_left " + num(it.rec.stability.finger[0].s, 2) +
         ", s_right " + num(it.rec.stability.finger[1].s, 2);
  else
    t += "no candidate";
  return t;
}

/// The shown world box: the bulk of the clouds (stray cells far from the object would shrink
/// the object to a few pixels, so the outer 1 % on each axis may fall outside and is clipped),
/// the contacts and the probes, padded.
Box plotBounds(const Picture& t) {
  Box b{Vec3::Constant(1e9), Vec3::Constant(-1e9)};
  auto grow = [&](const Vec3& p) {
    if (!(p.cwiseAbs().maxCoeff() < 100.0)) return;  // not a place on a table
    b.min_m = b.min_m.cwiseMin(p);
    b.max_m = b.max_m.cwiseMax(p);
  };
  std::array<std::vector<double>, 3> axes;
  for (const auto& it : t.panels)
    for (const auto& c : it.cloud)
      for (int i = 0; i < 3; ++i) axes[i].push_back(c.p_m[i]);
  if (!axes[0].empty()) {
    Vec3 lo, hi;
    for (int i = 0; i < 3; ++i) {
      auto& a = axes[i];
      const std::size_t k_lo = a.size() / 100, k_hi = a.size() - 1 - a.size() / 100;
      std::nth_element(a.begin(), a.begin() + k_lo, a.end());
      lo[i] = a[k_lo];
      std::nth_element(a.begin(), a.begin() + k_hi, a.end());
      hi[i] = a[k_hi];
    }
    grow(lo);
    grow(hi);
  }
  for (const auto& it : t.panels) {
    if (it.rec.has_candidate)
      for (const auto& c : it.rec.candidate.contacts_world) grow(c);
    for (const auto& p : it.rec.probes) {
      grow(p.motion.world_T_sensor_start.translation());
      grow(p.motion.world_T_sensor_start.translation() +
           (!p.skipped.empty() ? p.motion.travel_m : p.result.travelled_m) * p.motion.direction);
    }
  }
  if (!(b.min_m.x() <= b.max_m.x())) b = Box{Vec3(0.5, -0.15, 0.75), Vec3(0.9, 0.15, 1.0)};
  const Vec3 pad = Vec3::Constant(0.02);
  b.min_m -= pad;
  b.max_m += pad;
  // At least 10 cm along each axis, so a tiny cloud is not blown up.
  for (int i = 0; i < 3; ++i) {
    const double grow_by = std::max(0.0, 0.10 - (b.max_m[i] - b.min_m[i])) / 2;
    b.min_m[i] -= grow_by;
    b.max_m[i] += grow_by;
  }
  return b;
}

/// The cell size, from the smallest gap between distinct x coordinates (cloud points are cell
/// centres); 5 mm if it cannot be told.
double cellSize_m(const Picture& t) {
  std::vector<double> xs;
  for (const auto& it : t.panels)
    for (const auto& c : it.cloud) xs.push_back(c.p_m.x());
  std::sort(xs.begin(), xs.end());
  double best = 1e9;
  for (std::size_t i = 1; i < xs.size(); ++i)
    if (xs[i] - xs[i - 1] > 2e-4) best = std::min(best, xs[i] - xs[i - 1]);
  return best < 0.05 ? best : 0.005;
}

std::string renderSvg(const Picture& t) {
  const Box b = plotBounds(t);
  const double span_y = b.max_m.y() - b.min_m.y(), span_z = b.max_m.z() - b.min_m.z(),
               span_x = b.max_m.x() - b.min_m.x();
  constexpr double kViewPx = 280.0;
  const double scale = kViewPx / std::max({span_y, span_z, span_x});
  const double view_w = span_y * scale, view_h = std::max(span_z, span_x) * scale;
  const double cell_px = std::max(1.2, 0.9 * cellSize_m(t) * scale);

  const double left = 62, gap = 80, title_h = 56, bottom = 44;
  const double panel_w = std::max(left + view_w + gap + view_w + 20, 500.0);
  const double panel_h = title_h + view_h + bottom;
  const int n = static_cast<int>(t.panels.size());
  const int cols = std::clamp(n, 1, 3);
  const int rows = std::max(1, (n + cols - 1) / cols);
  const double header_h = 92;
  const double width = std::max(cols * panel_w + 20, 780.0),
               height = header_h + rows * panel_h + 10;

  Svg s;
  s.o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" << num(width, 0)
      << "\" height=\"" << num(height, 0) << "\" viewBox=\"0 0 " << num(width, 0) << " "
      << num(height, 0) << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
      << "<title>pretouch trial, seed " << t.trial.seed << ": " << esc(toString(t.trial.outcome))
      << "</title>\n"
      << "<defs>\n";
  for (const auto& [id, colour] : std::vector<std::pair<std::string, std::string>>{
           {"head-blue", "#1f4e99"}, {"head-grey", "#999"}})
    s.o << "<marker id=\"" << id
        << "\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"7\" markerHeight=\"7\" "
           "orient=\"auto\" markerUnits=\"userSpaceOnUse\"><path d=\"M0 0L10 5L0 10z\" fill=\""
        << colour << "\"/></marker>\n";
  // One clip rectangle per view position; views of one kind share the same size.
  std::vector<std::array<View, 2>> views;
  for (int i = 0; i < n; ++i) {
    const double px0 = 10 + (i % cols) * panel_w, py0 = header_h + (i / cols) * panel_h;
    View front{View::front, px0 + left, py0 + title_h, scale, b};
    View top{View::top, px0 + left + view_w + gap, py0 + title_h, scale, b};
    views.push_back({front, top});
    for (int k = 0; k < 2; ++k) {
      const View& v = views.back()[k];
      s.o << "<clipPath id=\"clip" << i << "_" << k << "\"><rect x=\"" << num(v.x0) << "\" y=\""
          << num(v.y0) << "\" width=\"" << num(v.width()) << "\" height=\"" << num(v.height())
          << "\"/></clipPath>\n";
    }
  }
  s.o << "</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n";

  // Header: what the trial was, the colour bar and the legend.
  s.text(10, 20,
         "pretouch trial, seed " + std::to_string(t.trial.seed) + ": " +
             std::string(toString(t.trial.outcome)) +
             (t.trial.reason.empty() ? "" : " (" + shorten(t.trial.reason, 90) + ")"),
         "font-size=\"14\" font-weight=\"bold\"");
  s.text(10, 38,
         "Probabilistic cloud after each iteration, one scale for all views; front: seen from "
         "the robot along +x; top: seen from above.",
         "fill=\"#444\"");
  const double bar_x = 10, bar_y = 50, bar_w = 200, bar_h = 12;
  for (int k = 0; k < kBins; ++k)
    s.o << "<rect x=\"" << num(bar_x + k * bar_w / kBins) << "\" y=\"" << num(bar_y)
        << "\" width=\"" << num(bar_w / kBins + 0.3) << "\" height=\"" << num(bar_h) << "\" fill=\""
        << colourOf(0.5 + (k + 0.5) / kBins * 0.5) << "\"/>\n";
  s.o << "<rect class=\"colour-bar\" x=\"" << num(bar_x) << "\" y=\"" << num(bar_y) << "\" width=\""
      << num(bar_w) << "\" height=\"" << num(bar_h) << "\" fill=\"none\" stroke=\"#444\"/>\n";
  for (double p : {0.5, 0.6, 0.7, 0.8, 0.9, 1.0}) {
    const double X = bar_x + (p - 0.5) / 0.5 * bar_w;
    s.line(X, bar_y + bar_h, X, bar_y + bar_h + 3, "stroke=\"#444\"");
    s.text(X, bar_y + bar_h + 14, num(p, 1), "text-anchor=\"middle\"");
  }
  s.text(bar_x + bar_w + 8, bar_y + 10, "occupancy p");
  double lx = bar_x + bar_w + 110;
  const double ly = bar_y + 6;
  s.o << "<circle cx=\"" << num(lx) << "\" cy=\"" << num(ly) << "\" r=\"5\" fill=\"#fff\" "
      << "stroke=\"#c0392b\" stroke-width=\"2\"/>\n";
  s.text(lx + 9, ly + 4, "contacts L/R");
  lx += 90;
  s.line(lx - 6, ly, lx + 20, ly,
         "stroke=\"#c0392b\" stroke-width=\"1.5\" stroke-dasharray=\"5 3\"");
  s.text(lx + 25, ly + 4, "closing axis (opening)");
  lx += 175;
  s.line(lx - 6, ly, lx + 20, ly,
         "stroke=\"#999\" stroke-width=\"1.2\" marker-end=\"url(#head-grey)\"");
  s.text(lx + 25, ly + 4, "approach");
  const double ly2 = ly + 20;
  lx = bar_x + bar_w + 110;
  s.line(lx - 6, ly2, lx + 20, ly2,
         "stroke=\"#1f4e99\" stroke-width=\"2\" marker-end=\"url(#head-blue)\"");
  s.text(lx + 25, ly2 + 4, "probe travel");
  lx += 110;
  s.o << "<circle cx=\"" << num(lx) << "\" cy=\"" << num(ly2) << "\" r=\"4.5\" fill=\"#ff8c00\" "
      << "stroke=\"#000\"/>\n";
  s.text(lx + 9, ly2 + 4, "detected");
  lx += 75;
  drawCross(s, lx, ly2, 5, "#1f4e99");
  s.text(lx + 9, ly2 + 4, "nothing");
  lx += 70;
  drawCross(s, lx, ly2, 5, "#e01010");
  s.text(lx + 9, ly2 + 4, "touched the object");

  for (int i = 0; i < n; ++i) {
    const Panel& it = t.panels[static_cast<std::size_t>(i)];
    const View& front = views[static_cast<std::size_t>(i)][0];
    const View& top = views[static_cast<std::size_t>(i)][1];
    const double px0 = 10 + (i % cols) * panel_w, py0 = header_h + (i / cols) * panel_h;
    s.o << "<g class=\"panel\" id=\"iteration-" << it.rec.index << "\">\n";
    s.o << "<rect x=\"" << num(px0) << "\" y=\"" << num(py0) << "\" width=\"" << num(panel_w - 10)
        << "\" height=\"" << num(panel_h - 8) << "\" fill=\"none\" stroke=\"#ddd\"/>\n";
    s.text(px0 + 8, py0 + 16,
           iterationTitle(it) + (i == n - 1 ? "; outcome: " + std::string(toString(t.trial.outcome))
                                            : std::string()),
           "font-weight=\"bold\"");
    std::string sub;
    if (it.rec.has_candidate)
      sub = "score " + num(it.rec.candidate.score, 2) + ", opening " +
            num(it.rec.candidate.opening_m * 1000, 0) + " mm, ";
    else
      sub = std::to_string(it.rec.rejected.size()) + " of " + std::to_string(it.rec.candidates) +
            " candidates rejected, ";
    sub += std::to_string(it.rec.probes.size()) + " probe" +
           (it.rec.probes.size() == 1 ? "" : "s") + "; " + std::to_string(it.cloud_cells) +
           " cells";
    if (it.cloud.size() < it.cloud_cells) sub += " (" + std::to_string(it.cloud.size()) + " drawn)";
    const auto outside = std::count_if(it.cloud.begin(), it.cloud.end(),
                                       [&](const CloudPoint& c) { return !inside(b, c.p_m); });
    if (outside > 0) sub += ", " + std::to_string(outside) + " outside the views";
    s.text(px0 + 8, py0 + 32, sub, "fill=\"#444\"");
    for (const View* v : {&front, &top}) {
      const int k = v == &front ? 0 : 1;
      const std::string clip = "clip" + std::to_string(i) + "_" + std::to_string(k);
      drawAxes(s, *v, k == 0 ? "front (world y-z)" : "top (world x-y)");
      // Painter's order inside one colour step does not matter: each step is one colour.
      drawCloud(s, *v, it.cloud, cell_px, clip);
      drawOverlay(s, *v, it, clip);
    }
    s.o << "</g>\n";
  }
  s.o << "</svg>\n";
  return s.o.str();
}

std::string iterFile(int index) {
  char b[32];
  std::snprintf(b, sizeof b, "iter_%02d_cloud.pcd", index);
  return b;
}

struct Options {
  std::string dir, out;
  int max_points = 0;
};

void plot(const Options& o) {
  const fs::path dir(o.dir);
  if (fs::is_regular_file(dir))
    throw BadInput(o.dir + ": is a file; pass the directory that `pretouch run --record` wrote (" +
                   dir.parent_path().string() + "?)");
  if (!fs::is_directory(dir))
    throw BadInput(o.dir +
                   ": no such directory; record a trial first with `pretouch run CONFIG --record " +
                   o.dir + "`");
  Picture t;
  const fs::path record = dir / "trial.json";
  if (!fs::exists(record))
    throw BadInput(record.string() +
                   ": cannot read the trial record; record a trial with `pretouch run CONFIG "
                   "--record " +
                   o.dir + "` first");
  try {
    t.trial = readTrialJson(record.string());
  } catch (const Error& e) {
    throw BadInput(e.what());
  }
  for (const auto& it : t.trial.iterations) t.panels.push_back(Panel{it, {}, 0});
  const int n = static_cast<int>(t.panels.size());
  const int per_view =
      o.max_points > 0 ? o.max_points : std::clamp(8000 / std::max(1, n), 400, 3000);
  for (auto& it : t.panels) {
    it.cloud = readCloudPcd(dir / iterFile(it.rec.index));
    it.cloud_cells = it.cloud.size();
    if (static_cast<int>(it.cloud.size()) > per_view) {
      // A fixed-seed sample, so the same record gives the same picture.
      std::mt19937 rng(static_cast<unsigned>(it.rec.index));
      std::vector<CloudPoint> kept;
      std::sample(it.cloud.begin(), it.cloud.end(), std::back_inserter(kept),
                  static_cast<std::size_t>(per_view), rng);
      it.cloud = std::move(kept);
    }
  }
  const std::string svg = renderSvg(t);
  const fs::path out = o.out.empty() ? dir / "trial.svg" : fs::path(o.out);
  std::ofstream f(out);
  if (!f)
    throw Error(out.string() + ": cannot write the picture; check the directory's permissions");
  f << svg;
  if (!f.flush()) throw Error(out.string() + ": write failed (disk full?)");
  std::cout << "wrote " << out.string() << " (" << n << " iteration" << (n == 1 ? "" : "s") << ", "
            << svg.size() / 1024 << " kB)\n";
}

}  // namespace

void plotTrialDir(const std::string& dir) {
  Options o;
  o.dir = dir;
  plot(o);
}

void addPlotCommand(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "plot", "Draw a recorded trial (pretouch run CONFIG --record DIR) as DIR/trial.svg");
  auto o = std::make_shared<Options>();
  cmd->add_option("dir", o->dir, "Directory that `pretouch run --record` wrote")->required();
  cmd->add_option("--out", o->out, "Write the picture here instead of DIR/trial.svg");
  cmd->add_option("--max-points", o->max_points,
                  "Cloud points drawn per view (default: about 8000 over all iterations, at "
                  "most 3000 per view)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([o, &exit_code] {
    try {
      plot(*o);
      exit_code = kExitOk;
    } catch (const BadInput& e) {
      std::cerr << "pretouch plot: " << e.what() << "\n";
      exit_code = kExitBadConfig;
    } catch (const Error& e) {
      std::cerr << "pretouch plot: " << e.what() << "\n";
      exit_code = kExitFailure;
    }
  });
}

}  // namespace pretouch::cli
