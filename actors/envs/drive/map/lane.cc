#include "actors/envs/drive/map/lane.h"

#include <cmath>
#include <stdexcept>

namespace unthrottle::drive {

Lane Lane::Straight(Vec2 start, Vec2 end, double width) {
  Lane lane;
  lane.circular_ = false;
  lane.start_ = start;
  lane.end_ = end;
  lane.width_ = width;
  const double length = Norm(end - start);
  if (!(length > 0)) throw std::invalid_argument("drive map: a straight lane needs length > 0");
  lane.dir_ = (1.0 / length) * (end - start);
  lane.length_ = length;
  return lane;
}

Lane Lane::Circular(Vec2 center, double radius, double start_phase, double angle, bool clockwise,
                    double width) {
  if (!(angle > 0) || !(radius > 0)) {
    throw std::invalid_argument("drive map: a circular lane needs angle > 0 and radius > 0");
  }
  Lane lane;
  lane.circular_ = true;
  lane.center_ = center;
  lane.radius_ = radius;
  lane.start_phase_ = start_phase;
  lane.angle_ = angle;
  lane.direction_ = clockwise ? -1 : 1;
  lane.width_ = width;
  lane.Finish();
  return lane;
}

void Lane::Finish() {
  if (circular_) {
    length_ = radius_ * angle_;
    start_ = Position(0, 0);
    end_ = Position(length_, 0);
  } else {
    length_ = Norm(end_ - start_);
    dir_ = (1.0 / length_) * (end_ - start_);
  }
}

Vec2 Lane::Position(double s, double r) const {
  if (!circular_) return start_ + s * dir_ + r * RightOf(dir_);
  const double phi = direction_ * s / radius_ + start_phase_;
  return center_ + (radius_ + r * direction_) * Heading(phi);
}

double Lane::HeadingAt(double s) const {
  if (!circular_) return std::atan2(dir_.y, dir_.x);
  const double phi = direction_ * s / radius_ + start_phase_;
  return phi + kPi / 2 * direction_;
}

void Lane::LocalCoordinates(Vec2 p, double* s, double* r) const {
  if (!circular_) {
    const Vec2 d = p - start_;
    *s = Dot(d, dir_);
    *r = Dot(d, RightOf(dir_));
    return;
  }
  const Vec2 d = p - center_;
  const double phi = start_phase_ + WrapToPi(std::atan2(d.y, d.x) - start_phase_);
  *s = direction_ * (phi - start_phase_) * radius_;
  *r = -direction_ * (radius_ - Norm(d));
}

Lane Lane::Shifted(double offset) const {
  Lane lane = *this;
  if (circular_) {
    lane.radius_ = radius_ + offset * direction_;
    lane.Finish();
  } else {
    lane.start_ = Position(0, offset);
    lane.end_ = Position(length_, offset);
    lane.Finish();
  }
  return lane;
}

Lane Lane::Extended(double length) const {
  if (circular_) throw std::logic_error("drive map: only a straight lane can be extended");
  Lane lane = *this;
  lane.start_ = end_;
  lane.end_ = Position(length_ + length, 0);
  lane.Finish();
  return lane;
}

}  // namespace unthrottle::drive
