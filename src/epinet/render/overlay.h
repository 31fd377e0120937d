// 2-D overlays drawn with MuJoCo's own GL helpers (mjr_overlay, mjr_label, mjr_rectangle)
// into the offscreen buffer after mjr_render, before the pixels are read back: simulated time,
// episode k, the task quantity, the network's activity x (one bar per unit, lesioned units
// greyed out) and full-frame title cards.
#pragma once

#include "epinet/core/format.h"

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace epinet::render {

// The text block in the top-left corner: one label and one value per line.
struct InfoLines {
  std::vector<std::string> labels, values;
  void Add(std::string label, std::string value) {
    labels.push_back(std::move(label));
    values.push_back(std::move(value));
  }
};

void DrawInfo(const mjrContext& con, mjrRect viewport, const InfoLines& info);

// A caption in the top-right corner (e.g. "learned policy", "lesion: units 2, 5").
void DrawCaption(const mjrContext& con, mjrRect viewport, const std::string& caption);

// One bar per unit along the bottom edge: height x_i / scale of half the slot (clamped),
// orange for x_i > 0, blue for x_i < 0; lesioned units drawn in grey. `scale` > 0 is fixed per
// episode (max |x_i| over it) so bars are comparable over time; it is printed with the label.
// `compact` (small frames): no label, a panel of a third of the width and a tenth of the height.
void DrawNetworkBars(const mjrContext& con, mjrRect viewport, const Eigen::VectorXd& x,
                     const std::vector<int>& lesion, double scale, bool compact = false);

// A full-frame card: a big title and a subtitle line, on a dark background.
void DrawTitleCard(const mjrContext& con, mjrRect viewport, const std::string& title,
                   const std::string& subtitle);


}  // namespace epinet::render
