#pragma once
// A plain 2-D vector in metres (world frame: right-handed, z up, heading counter-clockwise
// from +x, as MetaDrive 0.4).

#include <cmath>

namespace unthrottle::drive {

struct Vec2 {
  double x = 0;
  double y = 0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double k, Vec2 a) { return {k * a.x, k * a.y}; }
inline Vec2 operator*(Vec2 a, double k) { return {k * a.x, k * a.y}; }
inline double Dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
// z of the 3-D cross product.
inline double Cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double Norm(Vec2 a) { return std::sqrt(a.x * a.x + a.y * a.y); }
inline Vec2 Heading(double theta) { return {std::cos(theta), std::sin(theta)}; }
// The unit vector 90 degrees clockwise of `a` (to its right).
inline Vec2 RightOf(Vec2 a) { return {a.y, -a.x}; }

constexpr double kPi = 3.14159265358979323846;

// x wrapped into [-pi, pi).
inline double WrapToPi(double x) {
  double w = std::fmod(x + kPi, 2 * kPi);
  if (w < 0) w += 2 * kPi;
  return w - kPi;
}

}  // namespace unthrottle::drive
