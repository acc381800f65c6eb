#include "actors/envs/drive/vehicle/vehicle_params.h"

namespace unthrottle::drive {

VehicleParams MakeVehicleParams(VehicleClass klass, Rng& rng) {
  VehicleParams p;
  p.klass = klass;
  switch (klass) {
    case VehicleClass::kDefault:
      break;
    case VehicleClass::kS:
      p.length = 4.3, p.width = 1.7, p.mass = 800, p.front_axle = 1.385, p.rear_axle = 1.11;
      p.half_track = 0.7, p.max_steering_deg = 50;
      p.engine_force_min = 350, p.engine_force_max = 550, p.brake_min = 35, p.brake_max = 80;
      p.friction = 0.9;
      break;
    case VehicleClass::kM:
      p.length = 4.6, p.width = 1.85, p.mass = 1200, p.front_axle = 1.285, p.rear_axle = 1.203;
      p.half_track = 0.803, p.max_steering_deg = 45;
      p.engine_force_min = 650, p.engine_force_max = 850, p.brake_min = 60, p.brake_max = 150;
      p.friction = 0.75;
      break;
    case VehicleClass::kL:
      p.length = 4.87, p.width = 2.046, p.mass = 1300, p.front_axle = 1.5301;
      p.rear_axle = 1.218261, p.half_track = 0.75, p.max_steering_deg = 40;
      p.engine_force_min = 450, p.engine_force_max = 650, p.brake_min = 60, p.brake_max = 120;
      p.friction = 0.8;
      break;
    case VehicleClass::kXL:
      p.length = 5.74, p.width = 2.3, p.mass = 1600, p.front_axle = 1.726, p.rear_axle = 1.075;
      p.half_track = 0.931, p.max_steering_deg = 35;
      p.engine_force_min = 500, p.engine_force_max = 700, p.brake_min = 50, p.brake_max = 100;
      p.friction = 0.7;
      break;
  }
  p.engine_force = rng.Uniform(p.engine_force_min, p.engine_force_max);
  p.brake_force = rng.Uniform(p.brake_min, p.brake_max);
  return p;
}

VehicleClass SampleTrafficClass(Rng& rng) {
  const double u = rng.Uniform();
  if (u < 0.2) return VehicleClass::kS;
  if (u < 0.5) return VehicleClass::kM;
  if (u < 0.8) return VehicleClass::kL;
  return VehicleClass::kXL;
}

}  // namespace unthrottle::drive
