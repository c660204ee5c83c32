#pragma once
// Text for the hand-written SVG and HTML of `plot` and `report`.

#include <cmath>
#include <cstdio>
#include <string>

namespace pretouch::cli {

/// Escapes text for HTML and SVG, in element content and in double-quoted attributes.
inline std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        // Control characters are not allowed in XML 1.0 text (inline SVG is parsed as HTML, but
        // the same page may be saved as XHTML).
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\n' || c == '\t') o += c;
    }
  }
  return o;
}

/// A coordinate or a figure with `decimals` decimals; never "-0", never "inf" or "nan" (an
/// attribute like cx="inf" makes the whole picture invalid).
inline std::string num(double v, int decimals = 1) {
  if (!std::isfinite(v) || std::abs(v) < 0.5 * std::pow(10.0, -decimals)) v = 0.0;
  char b[48];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

}  // namespace pretouch::cli
