#pragma once
// A top-down picture of a scenario: lane surfaces, the yellow centre lines, broken and solid
// white lines, sidewalks, the destination, the vehicles (ego red, driving traffic blue,
// parked traffic grey) and the ego's trajectory.

#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/envs/drive/render/image.h"

namespace unthrottle::drive {

// The world rectangle shown and its scale.
struct View {
  Vec2 min, max;  // m
  double pixels_per_metre = 4;
};

// The whole map with `margin` metres around it.
View MapView(const Map& map, double pixels_per_metre, double margin);
// A square of 2 half_extent metres around `center`.
View CenteredView(Vec2 center, double half_extent, double pixels_per_metre);

struct CarShape {
  Vec2 corners[4];
  bool ego = false;
  bool active = false;
};

// The vehicles of the environment's current state (removed traffic left out).
std::vector<CarShape> SceneCars(const actors::DriveEnv& env);

Image RenderTopDown(const Map& map, const View& view, const std::vector<Vec2>& trajectory,
                    const std::vector<CarShape>& cars);

}  // namespace unthrottle::drive
