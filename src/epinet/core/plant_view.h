// What the renderer shows of a plant besides MuJoCo's own scene (docs/method.md §7): info lines
// read from each frame's qpos, an optional target with its tolerance disc and the path of the
// body that should reach it, and how the automatic camera frames the motion. Plain data: each
// plant spec (plants/) fills it for its model, the render layer draws it without knowing the plant.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace epinet {

struct PlantView {
  // One line of the info block: "label  text".
  struct Readout {
    enum class Kind {
      kValues,          // printf(format, scale·(qpos[adr_i] − origin_i) for each i)
      kTargetDistance,  // printf(format, world distance of the target's body from the target)
      kText,            // `format` as it is
    };
    std::string label;
    Kind kind = Kind::kValues;
    std::vector<int> qpos_adr;
    std::vector<double> origin;  // per qpos_adr (empty = 0)
    double scale = 1.0;
    std::string format;
  };
  std::vector<Readout> readouts;

  // A target the task drives a body to: drawn as a marker with its tolerance disc, and the
  // body's path so far as a line (at the body's height, just under its centre plane).
  struct Target {
    std::vector<int> qpos_adr;  // coordinates that place the body at the target...
    std::vector<double> value;  // ...at these values (the rest at qpos0)
    double tolerance = 0.05;    // radius of the tolerance disc (m)
    int joint = -1;             // a joint of the body whose path is drawn
  };
  std::optional<Target> target;
  std::string hidden_site;  // a model site the view draws itself (made transparent), "" = none

  // The automatic camera: a side view (x right, z up), a top view (x right, y up), or the side
  // view unless the moving parts spread more in y than in z.
  enum class Framing { kSide, kTop, kAuto };
  Framing framing = Framing::kAuto;
  // Smallest half-extent of the framed box (m); 0 = twice the model's largest moving part, so
  // a small body that moves little still fills the view.
  double min_half_extent = 0.25;
  // A user's model need not bring lights or drawn geoms: without a light of its own it is lit by
  // the headlight (raised to dm_control's levels), and a moving body with mass but no drawn geom
  // is shown as its equivalent-inertia box.
  bool light_and_show_unseen = false;
};

}  // namespace epinet
