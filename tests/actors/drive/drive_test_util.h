#pragma once
// Helpers shared by the drive tests.

#include <string>

#include "actors/envs/drive/drive_env.h"
#include "unthrottle/config.pb.h"

namespace unthrottle::actors::drive_test {

inline config::EnvConfig DriveConfig(const std::string& map, double density) {
  config::EnvConfig config;
  config.set_name("drive");
  config.mutable_drive()->set_map(map);
  config.mutable_drive()->set_traffic_density(density);
  return config;
}

inline std::string ExpertPath() {
  return std::string(UNTHROTTLE_SOURCE_DIR) +
         "/data/metadrive_ppo_expert/expert_weights.npz";
}

}  // namespace unthrottle::actors::drive_test
