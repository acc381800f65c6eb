#include "actors/envs/drive/vehicle/vehicle.h"

#include <algorithm>
#include <cmath>

namespace unthrottle::drive {
namespace {

constexpr double kContactDamping = 0.2;  // Bullet resolveSingleBilateral
constexpr double kForwardFactor = 0.5;   // btRaycastVehicle fwdFactor in the friction circle
constexpr double kDefaultBrake = 2.0;    // MetaDrive's brake value when not braking

}  // namespace

void Vehicle::Place(Vec2 position, double heading) {
  state_ = VehicleState{};
  state_.position = position;
  state_.heading = heading;
  steering_ = 0;
  engine_force_ = 0;
  brake_ = kDefaultBrake;
}

void Vehicle::ApplyAction(double steer, double throttle) {
  steering_ = steer;
  if (throttle >= 0) {
    brake_ = kDefaultBrake;
    engine_force_ = speed_km_h() > params_.max_speed_km_h ? 0.0 : throttle * params_.engine_force;
  } else {
    engine_force_ = 0;
    brake_ = forward_speed() < 0.01 ? kDefaultBrake : -throttle * params_.brake_force;
  }
}

void Vehicle::Tick(double dt) {
  const VehicleParams& p = params_;
  const double delta = steering_ * p.max_steering_deg * kPi / 180.0;
  const double inv_mass = 1.0 / p.mass;
  const double inv_inertia = 1.0 / p.yaw_inertia();
  const double wheelbase = p.wheelbase();
  // Static loads: the axles share the weight by the centre of mass position.
  const double front_load = p.mass * kGravity * p.rear_axle / wheelbase / 2;
  const double rear_load = p.mass * kGravity * p.front_axle / wheelbase / 2;

  const Vec2 body_forward = Heading(state_.heading);
  const Vec2 body_left = {-body_forward.y, body_forward.x};
  const Vec2 v = state_.velocity;
  const double w = state_.yaw_rate;

  struct Wheel {
    Vec2 rel;      // contact point relative to the centre of mass, world frame
    Vec2 forward;  // rolling direction
    Vec2 axle;     // lateral direction (left)
    double forward_impulse;
    double side_impulse;
    double max_impulse;
  } wheels[4];
  const double xs[4] = {p.front_axle, p.front_axle, -p.rear_axle, -p.rear_axle};
  const double ys[4] = {p.half_track, -p.half_track, p.half_track, -p.half_track};
  for (int i = 0; i < 4; ++i) {
    Wheel& wh = wheels[i];
    wh.rel = xs[i] * body_forward + ys[i] * body_left;
    const double angle = state_.heading + (i < 2 ? delta : 0.0);
    wh.forward = Heading(angle);
    wh.axle = {-wh.forward.y, wh.forward.x};
    // Velocity of the contact point: v + w x r.
    const Vec2 vp = {v.x - w * wh.rel.y, v.y + w * wh.rel.x};

    const double side_arm = Cross(wh.rel, wh.axle);
    const double side_denominator = inv_mass + side_arm * side_arm * inv_inertia;
    wh.side_impulse = -kContactDamping * Dot(vp, wh.axle) / side_denominator;

    if (engine_force_ != 0) {
      wh.forward_impulse = engine_force_ * dt;
    } else {
      const double arm = Cross(wh.rel, wh.forward);
      const double denominator = inv_mass + arm * arm * inv_inertia;
      // calcRollingFriction: the impulse that stops the contact, shared by the 4 wheels on
      // the ground, capped by the brake value.
      const double j = -Dot(vp, wh.forward) / denominator / 4.0;
      wh.forward_impulse = std::clamp(j, -brake_, brake_);
    }
    wh.max_impulse = (i < 2 ? front_load : rear_load) * dt * p.friction;
    const double x = wh.forward_impulse * kForwardFactor;
    const double y = wh.side_impulse;
    const double squared = x * x + y * y;
    if (squared > wh.max_impulse * wh.max_impulse) {
      const double skid = wh.max_impulse / std::sqrt(squared);
      wh.forward_impulse *= skid;
      wh.side_impulse *= skid;
    }
  }
  Vec2 dv{0, 0};
  double dw = 0;
  for (const Wheel& wh : wheels) {
    const Vec2 impulse = wh.forward_impulse * wh.forward + wh.side_impulse * wh.axle;
    dv = dv + inv_mass * impulse;
    dw += Cross(wh.rel, impulse) * inv_inertia;
  }
  state_.velocity = state_.velocity + dv;
  state_.yaw_rate += dw;
  state_.position = state_.position + dt * state_.velocity;
  state_.heading = WrapToPi(state_.heading + dt * state_.yaw_rate);
}

void Vehicle::Corners(Vec2 out[4]) const {
  const Vec2 f = Heading(state_.heading);
  const Vec2 l = {-f.y, f.x};
  const double hl = params_.length / 2, hw = params_.width / 2;
  out[0] = state_.position + hl * f + hw * l;
  out[1] = state_.position - hl * f + hw * l;
  out[2] = state_.position - hl * f - hw * l;
  out[3] = state_.position + hl * f - hw * l;
}

bool RectanglesOverlap(const Vec2 a[4], const Vec2 b[4]) {
  for (const Vec2* poly : {a, b}) {
    for (int e = 0; e < 2; ++e) {
      const Vec2 edge = poly[e + 1] - poly[e];
      const Vec2 axis = {-edge.y, edge.x};
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (int k = 0; k < 4; ++k) {
        const double pa = Dot(a[k], axis), pb = Dot(b[k], axis);
        amin = std::min(amin, pa), amax = std::max(amax, pa);
        bmin = std::min(bmin, pb), bmax = std::max(bmax, pb);
      }
      if (amax < bmin || bmax < amin) return false;
    }
  }
  return true;
}

}  // namespace unthrottle::drive
