#include "actors/envs/drive/render/top_down.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {
namespace {

constexpr Rgb kGround{112, 128, 96};
constexpr Rgb kAsphalt{64, 64, 68};
constexpr Rgb kSidewalk{176, 172, 164};
constexpr Rgb kYellow{236, 192, 40};
constexpr Rgb kWhite{235, 235, 235};
constexpr Rgb kEgo{220, 40, 40};
constexpr Rgb kTraffic{60, 110, 220};
constexpr Rgb kParked{150, 150, 160};
constexpr Rgb kTrajectory{255, 150, 20};
constexpr Rgb kDestination{40, 200, 80};
constexpr double kLineWidth = 0.15;  // m, drawn width of a painted line
constexpr double kDash = 2.0;        // m, broken lines: 2 m dash, 2 m gap

class Painter {
 public:
  Painter(const View& view, Image* image) : view_(view), image_(image) {}
  PixelPoint P(Vec2 w) const {
    return {(w.x - view_.min.x) * view_.pixels_per_metre,
            (view_.max.y - w.y) * view_.pixels_per_metre};
  }
  double Px(double metres) const { return std::max(1.0, metres * view_.pixels_per_metre); }
  // The strip of `lane` between laterals r0 and r1 over [s0, s1].
  void Strip(const Lane& lane, double s0, double s1, double r0, double r1, Rgb c) {
    std::vector<PixelPoint> poly;
    const int n = std::max(2, static_cast<int>(std::ceil((s1 - s0) / 1.0)) + 1);
    for (int i = 0; i < n; ++i) poly.push_back(P(lane.Position(s0 + (s1 - s0) * i / (n - 1), r0)));
    for (int i = n - 1; i >= 0; --i) {
      poly.push_back(P(lane.Position(s0 + (s1 - s0) * i / (n - 1), r1)));
    }
    image_->FillPolygon(poly, c);
  }
  // Half the drawn width of a painted line, metres: at least 0.6 pixels, so that thin lines
  // still cover pixel centres.
  double LineHalfWidth() const { return std::max(kLineWidth / 2, 0.6 / view_.pixels_per_metre); }

 private:
  View view_;
  Image* image_;
};

}  // namespace

View MapView(const Map& map, double pixels_per_metre, double margin) {
  View view;
  view.pixels_per_metre = pixels_per_metre;
  view.min = {1e300, 1e300};
  view.max = {-1e300, -1e300};
  for (const Road& road : map.network.roads()) {
    view.min.x = std::min(view.min.x, road.min_x);
    view.min.y = std::min(view.min.y, road.min_y);
    view.max.x = std::max(view.max.x, road.max_x);
    view.max.y = std::max(view.max.y, road.max_y);
  }
  view.min = view.min - Vec2{margin, margin};
  view.max = view.max + Vec2{margin, margin};
  return view;
}

View CenteredView(Vec2 center, double half_extent, double pixels_per_metre) {
  return {center - Vec2{half_extent, half_extent}, center + Vec2{half_extent, half_extent},
          pixels_per_metre};
}

std::vector<CarShape> SceneCars(const actors::DriveEnv& env) {
  std::vector<CarShape> cars;
  for (const TrafficCar& car : env.traffic().cars()) {
    if (car.removed) continue;
    CarShape shape;
    car.vehicle.Corners(shape.corners);
    shape.active = car.active;
    cars.push_back(shape);
  }
  CarShape ego;
  env.ego().Corners(ego.corners);
  ego.ego = true;
  cars.push_back(ego);
  return cars;
}

Image RenderTopDown(const Map& map, const View& view, const std::vector<Vec2>& trajectory,
                    const std::vector<CarShape>& cars) {
  const int width =
      std::max(1, static_cast<int>(std::ceil((view.max.x - view.min.x) * view.pixels_per_metre)));
  const int height =
      std::max(1, static_cast<int>(std::ceil((view.max.y - view.min.y) * view.pixels_per_metre)));
  Image image(width, height, kGround);
  Painter paint(view, &image);
  const auto& roads = map.network.roads();
  // Sidewalks beyond every side line: 2 m wide, 0.2 m outside it.
  for (const Road& road : roads) {
    for (const Lane& lane : road.lanes) {
      if (lane.right_line == LineType::kSide) {
        paint.Strip(lane, 0, lane.length(), lane.width() / 2 + 0.2, lane.width() / 2 + 2.2,
                    kSidewalk);
      }
    }
  }
  for (const Road& road : roads) {
    for (const Lane& lane : road.lanes) {
      paint.Strip(lane, 0, lane.length(), -lane.width() / 2, lane.width() / 2, kAsphalt);
    }
  }
  for (const Road& road : roads) {
    for (size_t k = 0; k < road.lanes.size(); ++k) {
      const Lane& lane = road.lanes[k];
      // As MetaDrive builds them: every lane's left line, the last lane's right line.
      for (int side = 0; side < (k + 1 == road.lanes.size() ? 2 : 1); ++side) {
        const LineType type = side == 0 ? lane.left_line : lane.right_line;
        if (type == LineType::kNone) continue;
        const double r = (side == 0 ? -0.5 : 0.5) * lane.width();
        const Rgb color = (side == 0 && k == 0 && type == LineType::kContinuous) ? kYellow : kWhite;
        const double half = paint.LineHalfWidth();
        if (type == LineType::kBroken) {
          for (double s = 0; s < lane.length(); s += 2 * kDash) {
            paint.Strip(lane, s, std::min(s + kDash, lane.length()), r - half, r + half, color);
          }
        } else {
          paint.Strip(lane, 0, lane.length(), r - half, r + half, color);
        }
      }
    }
  }
  // The destination: the end of the final road's middle.
  if (map.route.size() >= 2) {
    const int final_road = map.network.FindRoad(map.route[map.route.size() - 2], map.route.back());
    const Road& road = map.network.road(final_road);
    const Lane& ref = road.lanes.front();
    const double middle = (road.lanes.size() / 2.0 - 0.5) * ref.width();
    image.FillCircle(paint.P(ref.Position(ref.length(), middle)), paint.Px(2.0), kDestination);
  }
  for (size_t i = 1; i < trajectory.size(); ++i) {
    image.DrawLine(paint.P(trajectory[i - 1]), paint.P(trajectory[i]), paint.Px(0.4), kTrajectory);
  }
  for (const CarShape& car : cars) {
    std::vector<PixelPoint> poly;
    for (const Vec2& c : car.corners) poly.push_back(paint.P(c));
    image.FillPolygon(poly, car.ego ? kEgo : car.active ? kTraffic : kParked);
    // The front edge in white, so the heading shows.
    image.DrawLine(poly[0], poly[3], paint.Px(0.3), kWhite);
  }
  return image;
}

}  // namespace unthrottle::drive
