#pragma once
// A planar four-wheel model of MetaDrive's Bullet raycast vehicle (btRaycastVehicle::
// updateFriction), stepped at 50 Hz. Per tick and wheel: the engine force F gives the impulse
// F dt along the wheel; with no engine force the brake value caps a rolling-friction impulse
// that would stop the contact point; the side impulse cancels 20 % of the contact's lateral
// slip velocity (resolveSingleBilateral, contactDamping 0.2); a friction circle
// (0.5 forward + side) <= mu N dt scales both when a wheel skids. Normal loads are static
// (no suspension, pitch, roll or load transfer).

#include "actors/envs/drive/map/vec2.h"
#include "actors/envs/drive/vehicle/vehicle_params.h"

namespace unthrottle::drive {

constexpr double kPhysicsDt = 0.02;  // s per physics tick
constexpr int kDecisionRepeat = 5;   // ticks per environment step
constexpr double kGravity = 9.81;    // m/s^2

struct VehicleState {
  Vec2 position;        // centre of the footprint (and of mass), m
  double heading = 0;   // rad
  Vec2 velocity;        // m/s, world frame
  double yaw_rate = 0;  // rad/s
};

class Vehicle {
 public:
  Vehicle() = default;
  explicit Vehicle(const VehicleParams& params) : params_(params) {}

  const VehicleParams& params() const { return params_; }
  VehicleState& state() { return state_; }
  const VehicleState& state() const { return state_; }
  // Places the vehicle at rest.
  void Place(Vec2 position, double heading);

  // Sets steering and forces for the next ticks from a clipped action (BaseVehicle._set_action
  // and _apply_throttle_brake): steering = steer * max steering, instantly; throttle >= 0:
  // engine force throttle * F per wheel unless faster than max_speed_km_h (checked here, once
  // per environment step), brake 2.0; throttle < 0: no engine force, brake |throttle| * B, or
  // 2.0 when barely moving forward.
  void ApplyAction(double steer, double throttle);
  // One physics tick of dt seconds.
  void Tick(double dt);

  double speed() const { return Norm(state_.velocity); }  // m/s
  double speed_km_h() const { return speed() * 3.6; }
  // Velocity along the heading, m/s.
  double forward_speed() const { return Dot(state_.velocity, Heading(state_.heading)); }
  // The normalised steering last applied, in [-1, 1] (BaseVehicle.steering).
  double steering() const { return steering_; }
  // The four footprint corners, counter-clockwise from front-left.
  void Corners(Vec2 out[4]) const;

 private:
  VehicleParams params_;
  VehicleState state_;
  double steering_ = 0;      // normalised
  double engine_force_ = 0;  // N per wheel
  double brake_ = 2.0;       // N s per wheel per tick
};

// Whether two oriented rectangles (4 corners each, counter-clockwise) overlap (separating axes).
bool RectanglesOverlap(const Vec2 a[4], const Vec2 b[4]);

}  // namespace unthrottle::drive
