#include "epinet/render/overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace epinet::render {
namespace {

std::string Join(const std::vector<std::string>& lines) {
  std::string s;
  for (size_t i = 0; i < lines.size(); ++i) s += (i ? "\n" : "") + lines[i];
  return s;
}

// Width in pixels of `txt` in the normal font.
int TextWidth(const mjrContext& con, const std::string& txt) {
  int w = 0;
  for (unsigned char c : txt)
    if (c < 127) w += con.charWidth[c];
  return w;
}

}  // namespace

void DrawInfo(const mjrContext& con, mjrRect viewport, const InfoLines& info) {
  if (info.labels.empty()) return;
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, Join(info.labels).c_str(), Join(info.values).c_str(), &con);
}

void DrawCaption(const mjrContext& con, mjrRect viewport, const std::string& caption) {
  if (caption.empty()) return;
  mjr_overlay(mjFONT_NORMAL, mjGRID_TOPRIGHT, viewport, caption.c_str(), nullptr, &con);
}

void DrawNetworkBars(const mjrContext& con, mjrRect viewport, const Eigen::VectorXd& x,
                     const std::vector<int>& lesion, double scale, bool compact) {
  const int n = static_cast<int>(x.size());
  if (n == 0) return;
  const int W = viewport.width, H = viewport.height;
  const int text_h = compact ? 0 : con.charHeight;
  const int margin = compact ? 1 : std::max(2, W / 80);
  const int slot_w = compact ? std::clamp((W / 3) / n, 2, std::max(2, W / 32))
                             : std::clamp((W / 2) / n, 3, std::max(3, W / 24));
  const int gap = std::max(1, slot_w / 6);
  const int slots_w = n * slot_w;
  const int bar_h = compact ? std::max(4, H / 10) : std::max(8, H / 7);
  const std::string label = compact ? "" : "network x  (full bar = " + Format("%.3g", scale) + ")";
  const int panel_w = std::max(slots_w, compact ? 0 : TextWidth(con, label)) + 2 * margin;
  const int panel_h = bar_h + text_h + (compact ? 2 : 3) * margin;
  const int x0 = viewport.left + margin, y0 = viewport.bottom + margin;

  mjr_rectangle({x0, y0, panel_w, panel_h}, 0.08f, 0.08f, 0.10f, 0.70f);
  const int bx = x0 + margin, by = y0 + margin;
  const int mid = by + bar_h / 2;
  std::vector<bool> cut(n, false);
  for (int u : lesion)
    if (u >= 0 && u < n) cut[u] = true;
  for (int i = 0; i < n; ++i) {
    const int sx = bx + i * slot_w;
    const int w = slot_w - gap;
    if (cut[i]) {
      mjr_rectangle({sx, by, w, bar_h}, 0.42f, 0.42f, 0.42f, 1.0f);
    } else {
      mjr_rectangle({sx, by, w, bar_h}, 0.20f, 0.20f, 0.23f, 1.0f);
    }
    const double v = (scale > 0 && std::isfinite(x(i))) ? std::clamp(x(i) / scale, -1.0, 1.0) : 0.0;
    const int h = static_cast<int>(std::lround(std::abs(v) * (bar_h / 2)));
    if (h > 0) {
      float r, g, b;
      if (cut[i]) {
        r = g = b = 0.65f;
      } else if (v > 0) {
        r = 1.0f, g = 0.55f, b = 0.10f;
      } else {
        r = 0.25f, g = 0.60f, b = 1.0f;
      }
      mjr_rectangle({sx, v > 0 ? mid : mid - h, w, h}, r, g, b, 1.0f);
    }
    mjr_rectangle({sx, mid, w, 1}, 0.75f, 0.75f, 0.75f, 1.0f);  // zero line
  }
  if (compact) return;
  mjr_label({bx, by + bar_h + margin / 2, panel_w - 2 * margin, text_h + margin}, mjFONT_NORMAL, label.c_str(),
            0.08f, 0.08f, 0.10f, 0.0f, 0.95f, 0.95f, 0.95f, &con);
}

void DrawTitleCard(const mjrContext& con, mjrRect viewport, const std::string& title,
                   const std::string& subtitle) {
  mjr_rectangle(viewport, 0.06f, 0.07f, 0.10f, 1.0f);
  const int big_h = con.charHeightBig, h = con.charHeight;
  const int cy = viewport.bottom + viewport.height / 2;
  mjr_label({viewport.left, cy, viewport.width, big_h + 8}, mjFONT_BIG, title.c_str(), 0.06f, 0.07f, 0.10f, 1.0f,
            1.0f, 1.0f, 1.0f, &con);
  if (!subtitle.empty())
    mjr_label({viewport.left, cy - h - 12, viewport.width, h + 6}, mjFONT_NORMAL, subtitle.c_str(), 0.06f, 0.07f,
              0.10f, 1.0f, 0.80f, 0.85f, 0.90f, &con);
}

}  // namespace epinet::render
