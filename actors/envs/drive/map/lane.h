#pragma once
// One lane: a straight segment or a circular arc of constant width (MetaDrive's StraightLane
// and CircularLane). Lane-local coordinates are (s, r): s along the lane from its start, r
// positive to the RIGHT of the driving direction, both in metres.

#include "actors/envs/drive/map/vec2.h"

namespace unthrottle::drive {

// The painted line on one side of a lane. kContinuous (the yellow centre line) and kSide
// (the white edge line with the sidewalk beyond it) end an episode on contact; kBroken does
// not; kNone is no line (inside intersections).
enum class LineType { kNone, kBroken, kContinuous, kSide };

class Lane {
 public:
  Lane() = default;
  static Lane Straight(Vec2 start, Vec2 end, double width);
  // An arc around `center`; start_phase is the angle of the start point seen from the centre,
  // `angle` (> 0, rad) the swept angle, clockwise true for a right turn.
  static Lane Circular(Vec2 center, double radius, double start_phase, double angle, bool clockwise,
                       double width);

  bool circular() const { return circular_; }
  double length() const { return length_; }
  double width() const { return width_; }
  Vec2 start() const { return start_; }
  Vec2 end() const { return end_; }

  Vec2 Position(double s, double r) const;
  // Driving direction at s, rad.
  double HeadingAt(double s) const;
  void LocalCoordinates(Vec2 p, double* s, double* r) const;

  // Straight lanes.
  Vec2 direction() const { return dir_; }
  // Circular lanes.
  Vec2 center() const { return center_; }
  double radius() const { return radius_; }
  double start_phase() const { return start_phase_; }
  double angle() const { return angle_; }
  bool clockwise() const { return direction_ < 0; }

  // The same lane shifted sideways by `offset` metres to the right (a circular lane changes
  // its radius accordingly).
  Lane Shifted(double offset) const;
  // The lane continued straight for `length` metres from its end (straight lanes only).
  Lane Extended(double length) const;

  LineType left_line = LineType::kBroken;
  LineType right_line = LineType::kBroken;

 private:
  void Finish();

  bool circular_ = false;
  double width_ = 3.5;
  double length_ = 0;
  Vec2 start_, end_;
  // Straight.
  Vec2 dir_;
  // Circular: direction_ is +1 counter-clockwise, -1 clockwise (MetaDrive's sign).
  Vec2 center_;
  double radius_ = 0;
  double start_phase_ = 0;
  double angle_ = 0;
  int direction_ = 1;
};

}  // namespace unthrottle::drive
