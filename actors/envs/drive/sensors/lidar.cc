#include "actors/envs/drive/sensors/lidar.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {
namespace {

constexpr double kAngleStep = 2 * kPi / Lidar::kNumLasers;

// Distance along the unit ray (origin, dir) to the box, or a negative value on a miss. A ray
// starting inside a box does not hit it (as a Bullet ray test from inside a convex shape).
double RayBox(Vec2 origin, Vec2 dir, const Obstacle& box) {
  const Vec2 f = Heading(box.heading);
  const Vec2 l = {-f.y, f.x};
  const Vec2 d = origin - box.center;
  const double o[2] = {Dot(d, f), Dot(d, l)};
  const double v[2] = {Dot(dir, f), Dot(dir, l)};
  const double h[2] = {box.half_length, box.half_width};
  double t_min = -1e300, t_max = 1e300;
  for (int k = 0; k < 2; ++k) {
    if (std::fabs(v[k]) < 1e-12) {
      if (o[k] < -h[k] || o[k] > h[k]) return -1;
      continue;
    }
    double t1 = (-h[k] - o[k]) / v[k];
    double t2 = (h[k] - o[k]) / v[k];
    if (t1 > t2) std::swap(t1, t2);
    t_min = std::max(t_min, t1);
    t_max = std::min(t_max, t2);
    if (t_min > t_max) return -1;
  }
  return t_min >= 0 ? t_min : -1;
}

}  // namespace

void Lidar::Nearby(Vec2 origin, const std::vector<Obstacle>& obstacles, std::vector<int>* out) {
  out->clear();
  for (int i = 0; i < static_cast<int>(obstacles.size()); ++i) {
    const Obstacle& box = obstacles[i];
    // Distance from the origin to the footprint.
    const Vec2 f = Heading(box.heading);
    const Vec2 l = {-f.y, f.x};
    const Vec2 d = origin - box.center;
    const double dx = std::max(std::fabs(Dot(d, f)) - box.half_length, 0.0);
    const double dy = std::max(std::fabs(Dot(d, l)) - box.half_width, 0.0);
    if (dx * dx + dy * dy <= kDistance * kDistance) out->push_back(i);
  }
}

void Lidar::Cast(Vec2 origin, double heading, const std::vector<Obstacle>& obstacles, float* out) {
  std::fill(out, out + kNumLasers, 1.0f);
  thread_local std::vector<int> nearby;
  Nearby(origin, obstacles, &nearby);
  for (int index : nearby) {
    const Obstacle& box = obstacles[index];
    const Vec2 d = box.center - origin;
    const double dist = Norm(d);
    const double span_radius = box.half_length + box.half_width;  // (L + W) / 2
    int first = 0, last = kNumLasers - 1;
    if (dist > span_radius) {
      const double span = std::asin(span_radius / dist);
      const double center = WrapToPi(std::atan2(d.y, d.x) - heading);
      first = static_cast<int>(std::floor((center - span) / kAngleStep));
      last = static_cast<int>(std::ceil((center + span) / kAngleStep));
    }
    for (int k = first; k <= last; ++k) {
      const int ray = ((k % kNumLasers) + kNumLasers) % kNumLasers;
      const double t = RayBox(origin, Heading(heading + ray * kAngleStep), box);
      if (t >= 0 && t < kDistance) out[ray] = std::min(out[ray], static_cast<float>(t / kDistance));
    }
  }
}

void Lidar::OthersInfo(Vec2 origin, double heading, Vec2 velocity,
                       const std::vector<Obstacle>& obstacles, const std::vector<int>& nearby,
                       int num_others, double max_speed_km_h, float* out) {
  thread_local std::vector<std::pair<double, int>> sorted;
  sorted.clear();
  for (int index : nearby) sorted.push_back({Norm(obstacles[index].center - origin), index});
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const Vec2 f = Heading(heading);
  const Vec2 l = {-f.y, f.x};
  auto clip = [](double x) { return static_cast<float>(std::clamp((x + 1) / 2, 0.0, 1.0)); };
  for (int k = 0; k < num_others; ++k) {
    float* o = out + 4 * k;
    if (k >= static_cast<int>(sorted.size())) {
      std::fill(o, o + 4, 0.0f);
      continue;
    }
    const Obstacle& other = obstacles[sorted[k].second];
    const Vec2 dp = other.center - origin;
    const Vec2 dv = 3.6 * (other.velocity - velocity);
    o[0] = clip(Dot(dp, f) / kDistance);
    o[1] = clip(Dot(dp, l) / kDistance);
    o[2] = clip(Dot(dv, f) / max_speed_km_h);
    o[3] = clip(Dot(dv, l) / max_speed_km_h);
  }
}

}  // namespace unthrottle::drive
