// unthrottle-drive-render: drives one scenario with the MetaDrive PPO expert (or the scripted
// route follower) and writes two pictures: <out>_scenario.png, the whole map with the ego's
// trajectory and the final scene, and <out>_frames.png, a strip of frames around the ego.
//
//   unthrottle-drive-render --map 3 --seed 0 --density 0.1 --out /tmp/drive
//   unthrottle-drive-render --map CCC --seed 4 --policy scripted --frames 6 --out /tmp/ccc

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/envs/drive/expert/expert_policy.h"
#include "actors/envs/drive/render/top_down.h"
#include "actors/envs/drive/route_follower.h"

namespace {

using unthrottle::actors::DriveEnv;
namespace drive = unthrottle::drive;

struct Frame {
  std::vector<drive::CarShape> cars;
  std::vector<drive::Vec2> trajectory;
  drive::Vec2 center;
  int step = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Top-down pictures of one drive scenario"};
  std::string map = "3";
  uint64_t seed = 0;
  double density = 0.1;
  std::string policy = "expert";
  std::string expert_path = "data/metadrive_ppo_expert/expert_weights.npz";
  std::string out = "drive";
  int frames = 8;
  int max_steps = 1000;
  double scale = 4;
  app.add_option("--map", map, "block count or block ids (env.drive.map)");
  app.add_option("--seed", seed, "scenario seed");
  app.add_option("--density", density, "traffic_density");
  app.add_option("--policy", policy, "expert | scripted")
      ->check(CLI::IsMember({"expert", "scripted"}));
  app.add_option("--expert", expert_path, "expert_weights.npz of MetaDrive's PPO expert");
  app.add_option("--out", out, "output prefix: <out>_scenario.png, <out>_frames.png");
  app.add_option("--frames", frames, "frames in the strip")->check(CLI::Range(1, 64));
  app.add_option("--max-steps", max_steps, "stop after this many steps")
      ->check(CLI::PositiveNumber);
  app.add_option("--scale", scale, "pixels per metre of the scenario picture")
      ->check(CLI::Range(0.5, 20.0));
  CLI11_PARSE(app, argc, argv);

  try {
    unthrottle::config::EnvConfig config;
    config.set_name("drive");
    config.mutable_drive()->set_map(map);
    config.mutable_drive()->set_traffic_density(density);
    config.mutable_drive()->set_num_others(policy == "expert" ? 4 : 0);
    DriveEnv env(config);
    std::unique_ptr<drive::ExpertPolicy> expert;
    if (policy == "expert") expert = std::make_unique<drive::ExpertPolicy>(expert_path);
    const drive::RouteFollower follower;

    std::vector<float> obs(env.spec().obs_dim);
    env.ResetScenario(seed, obs.data());
    std::vector<drive::Vec2> trajectory{env.ego().state().position};
    std::vector<Frame> history;
    auto record = [&](int step) {
      history.push_back({drive::SceneCars(env), trajectory, env.ego().state().position, step});
    };
    record(0);
    int step = 0;
    double episode_return = 0;
    while (step < max_steps) {
      float action[2];
      if (expert) {
        expert->Act(obs.data(), action);
      } else {
        follower.Act(env, action);
      }
      const auto result = env.Step(action, obs.data());
      ++step;
      episode_return += result.reward;
      trajectory.push_back(env.ego().state().position);
      record(step);
      if (result.terminated || result.truncated) break;
    }
    const auto& info = env.info();
    const char* end = info.arrive_dest     ? "arrive_dest"
                      : info.crash_vehicle ? "crash_vehicle"
                      : info.out_of_road   ? "out_of_road"
                      : info.max_step      ? "max_step"
                                           : "stopped";
    std::printf("scenario %llu, map %s, %d steps, return %.1f, end %s\n",
                static_cast<unsigned long long>(seed), env.map().block_ids.c_str(), step,
                episode_return, end);

    const drive::Image scene = drive::RenderTopDown(env.map(), drive::MapView(env.map(), scale, 10),
                                                    trajectory, history.back().cars);
    drive::WritePng(scene, out + "_scenario.png");

    constexpr double kHalfExtent = 30;  // m around the ego
    constexpr double kFrameScale = 4;
    const int tile = static_cast<int>(2 * kHalfExtent * kFrameScale);
    const int count = std::min<int>(frames, static_cast<int>(history.size()));
    drive::Image strip(count * (tile + 4) - 4, tile, drive::Rgb{255, 255, 255});
    for (int k = 0; k < count; ++k) {
      const size_t at = count == 1 ? history.size() - 1
                                   : static_cast<size_t>(k) * (history.size() - 1) / (count - 1);
      const Frame& frame = history[at];
      const drive::Image picture = drive::RenderTopDown(
          env.map(), drive::CenteredView(frame.center, kHalfExtent, kFrameScale), frame.trajectory,
          frame.cars);
      strip.Paste(picture, k * (tile + 4), 0);
    }
    drive::WritePng(strip, out + "_frames.png");
    std::printf("wrote %s_scenario.png and %s_frames.png\n", out.c_str(), out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unthrottle-drive-render: %s\n", e.what());
    return 1;
  }
  return 0;
}
