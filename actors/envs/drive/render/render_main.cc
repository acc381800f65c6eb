// unthrottle-drive-render: drives scenarios with the MetaDrive PPO expert, the scripted route
// follower or a learner checkpoint's actor (its deterministic mean action, as the held-out
// evaluator acts) and writes two pictures per episode: <out>_scenario.png, the whole map with
// the ego's trajectory and the final scene, and <out>_frames.png, a strip of frames around
// the ego. It prints one line per episode (how it ended and the ego's state at the end) and,
// with --trace, writes every step's state and action as CSV (columns in kTraceHeader).
//
//   unthrottle-drive-render --map 3 --seed 0 --density 0.1 --out /tmp/drive
//   unthrottle-drive-render --map CCC --seed 4 --policy scripted --frames 6 --out /tmp/ccc
//   unthrottle-drive-render --policy checkpoint --checkpoint data/drive_warm/warm.ckpt \
//       --seed 0 --episodes 50 --no-pictures --trace /tmp/warm.csv
//   (--speed-cap and --steer-smoothing change the policy's action: what-if runs for diagnosis)

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "actors/envs/drive/drive_env.h"
#include "actors/envs/drive/expert/expert_policy.h"
#include "actors/envs/drive/render/top_down.h"
#include "actors/envs/drive/route_follower.h"
#include "actors/policy/eigen_policy.h"
#include "learner/checkpoint_file.h"

namespace {

using unthrottle::actors::DriveEnv;
namespace drive = unthrottle::drive;

constexpr double kPi = 3.14159265358979323846;

struct Frame {
  std::vector<drive::CarShape> cars;
  std::vector<drive::Vec2> trajectory;
  drive::Vec2 center;
  int step = 0;
};

// The ego relative to the lane it is localised on.
struct EgoOnLane {
  char block = '?';  // type of the block that built the lane's road
  int block_index = -1;
  int lane = -1;  // 0: the leftmost (next to the centre line)
  int lanes = 0;
  double r = 0;              // m, right of the lane's centre
  double heading_error = 0;  // rad, ego heading minus the lane's, in (-pi, pi]
  double curvature = 0;      // 1/m, > 0 turning left
  double speed_km_h = 0;
};

EgoOnLane Locate(const DriveEnv& env) {
  EgoOnLane out;
  const drive::LaneRef ref = env.navigation().lane();
  out.speed_km_h = env.ego().speed_km_h();
  if (!ref.valid()) return out;
  const drive::Road& road = env.map().network.road(ref.road);
  const drive::Lane& lane = road.lanes[ref.lane];
  out.block_index = road.block;
  if (road.block >= 0) out.block = env.map().blocks[road.block].type;
  out.lane = ref.lane;
  out.lanes = static_cast<int>(road.lanes.size());
  double s;
  lane.LocalCoordinates(env.ego().state().position, &s, &out.r);
  double e = env.ego().state().heading - lane.HeadingAt(std::clamp(s, 0.0, lane.length()));
  e = std::remainder(e, 2 * kPi);
  out.heading_error = e;
  if (lane.circular()) out.curvature = (lane.clockwise() ? -1 : 1) / lane.radius();
  return out;
}

constexpr char kTraceHeader[] =
    "seed,step,block,block_index,lane,lanes,r,heading_error_deg,curvature,speed_km_h,steer,"
    "throttle,on_lane,on_continuous_line,route_completion,end\n";

const char* EndName(const unthrottle::actors::DriveStepInfo& info) {
  return info.arrive_dest     ? "arrive_dest"
         : info.crash_vehicle ? "crash_vehicle"
         : info.out_of_road   ? "out_of_road"
         : info.max_step      ? "max_step"
                              : "running";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Top-down pictures and traces of drive scenarios"};
  std::string map = "3";
  uint64_t seed = 0;
  int episodes = 1;
  double density = 0.1;
  std::string policy = "expert";
  std::string expert_path = "data/metadrive_ppo_expert/expert_weights.npz";
  std::string checkpoint_path;
  std::string out = "drive";
  std::string trace_path;
  bool no_pictures = false;
  int frames = 8;
  int strip_steps = 0;
  double speed_cap_km_h = 0;
  double steer_smoothing = 0;
  int max_steps = 1000;
  double scale = 4;
  app.add_option("--map", map, "block count or block ids (env.drive.map)");
  app.add_option("--seed", seed, "scenario seed (the first one with --episodes)");
  app.add_option("--episodes", episodes, "scenarios seed, seed + 1, ...")
      ->check(CLI::PositiveNumber);
  app.add_option("--density", density, "traffic_density");
  app.add_option("--policy", policy, "expert | scripted | checkpoint")
      ->check(CLI::IsMember({"expert", "scripted", "checkpoint"}));
  app.add_option("--expert", expert_path, "expert_weights.npz of MetaDrive's PPO expert");
  app.add_option("--checkpoint", checkpoint_path,
                 "learner checkpoint whose actor drives (--policy checkpoint)");
  app.add_option("--out", out,
                 "output prefix: <out>_scenario.png, <out>_frames.png (<out>_s<seed>_... with "
                 "several episodes)");
  app.add_option("--trace", trace_path, "write every step as CSV to this file");
  app.add_flag("--no-pictures", no_pictures, "print and trace only");
  app.add_option("--frames", frames, "frames in the strip")->check(CLI::Range(1, 64));
  app.add_option("--strip-steps", strip_steps,
                 "the strip covers the episode's last this many steps (0: all of it)")
      ->check(CLI::NonNegativeNumber);
  // What-if levers for diagnosis: the policy's action is changed before the step, so the
  // episode shows what a policy with that property would do.
  app.add_option("--speed-cap", speed_cap_km_h,
                 "what-if: above this speed (km/h) a positive throttle becomes 0 (0: off)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--steer-smoothing", steer_smoothing,
                 "what-if: steering applied = c * previous + (1 - c) * policy's (0: off)")
      ->check(CLI::Range(0.0, 0.99));
  app.add_option("--max-steps", max_steps, "stop after this many steps")
      ->check(CLI::PositiveNumber);
  app.add_option("--scale", scale, "pixels per metre of the scenario picture")
      ->check(CLI::Range(0.5, 20.0));
  CLI11_PARSE(app, argc, argv);
  if ((policy == "checkpoint") != !checkpoint_path.empty()) {
    std::fprintf(stderr, "unthrottle-drive-render: --checkpoint goes with --policy checkpoint\n");
    return 2;
  }

  try {
    unthrottle::config::EnvConfig config;
    config.set_name("drive");
    config.mutable_drive()->set_map(map);
    config.mutable_drive()->set_traffic_density(density);
    // The expert was trained with the 4 nearest vehicles observed; the learner's runs
    // observe none (drive.txtpb's default), and the checkpoint says which it was.
    config.mutable_drive()->set_num_others(policy == "expert" ? 4 : 0);
    std::unique_ptr<drive::ExpertPolicy> expert;
    std::unique_ptr<unthrottle::actors::EigenPolicy> actor;
    if (policy == "expert") expert = std::make_unique<drive::ExpertPolicy>(expert_path);
    std::optional<unthrottle::msg::PolicyWeights> checkpoint_policy;
    if (policy == "checkpoint") {
      const auto checkpoint = unthrottle::learner::ReadCheckpointFile(checkpoint_path);
      if (checkpoint.config().env().name() == "drive") {
        config.mutable_drive()->set_num_others(checkpoint.config().env().drive().num_others());
      }
      checkpoint_policy = unthrottle::learner::ActingPolicy(checkpoint);
    }
    const drive::RouteFollower follower;
    DriveEnv env(config);
    if (checkpoint_policy) {
      unthrottle::actors::RequireSpaces(*checkpoint_policy, env.spec().obs_dim, env.spec().act_dim,
                                        "drive");
      actor = std::make_unique<unthrottle::actors::EigenPolicy>(*checkpoint_policy);
    }
    std::ofstream trace;
    if (!trace_path.empty()) {
      trace.open(trace_path);
      if (!trace) throw std::runtime_error(trace_path + ": cannot write the trace");
      trace << kTraceHeader;
    }

    for (int episode = 0; episode < episodes; ++episode) {
      const uint64_t scenario = seed + episode;
      std::vector<float> obs(env.spec().obs_dim);
      env.ResetScenario(scenario, obs.data());
      std::vector<drive::Vec2> trajectory{env.ego().state().position};
      std::vector<Frame> history;
      auto record = [&](int step) {
        if (no_pictures) return;
        history.push_back({drive::SceneCars(env), trajectory, env.ego().state().position, step});
      };
      record(0);
      int step = 0;
      double episode_return = 0;
      int saturated[2] = {0, 0};
      float action[2] = {0, 0};
      double applied_steer = 0;
      while (step < max_steps) {
        if (expert) {
          expert->Act(obs.data(), action);
        } else if (actor) {
          float mean[2];
          actor->Act(obs.data(), 1, /*noise=*/nullptr, action, mean);
        } else {
          follower.Act(env, action);
        }
        for (float& a : action) a = std::clamp(a, -1.0f, 1.0f);
        if (speed_cap_km_h > 0 && env.ego().speed_km_h() > speed_cap_km_h) {
          action[1] = std::min(action[1], 0.0f);
        }
        if (step > 0) {
          action[0] = static_cast<float>(steer_smoothing * applied_steer +
                                         (1 - steer_smoothing) * action[0]);
        }
        applied_steer = action[0];
        for (int i = 0; i < 2; ++i) saturated[i] += std::fabs(action[i]) >= 0.9f;
        const auto result = env.Step(action, obs.data());
        ++step;
        episode_return += result.reward;
        trajectory.push_back(env.ego().state().position);
        record(step);
        const bool done = result.terminated || result.truncated;
        if (trace.is_open()) {
          const EgoOnLane at = Locate(env);
          const auto& info = env.info();
          trace << scenario << ',' << step << ',' << at.block << ',' << at.block_index << ','
                << at.lane << ',' << at.lanes << ',' << at.r << ',' << at.heading_error * 180 / kPi
                << ',' << at.curvature << ',' << at.speed_km_h << ',' << action[0] << ','
                << action[1] << ',' << info.on_lane << ',' << info.on_continuous_line << ','
                << info.route_completion << ',' << (done ? EndName(info) : "") << '\n';
        }
        if (done) break;
      }
      const auto& info = env.info();
      const EgoOnLane at = Locate(env);
      std::printf(
          "scenario %llu, map %s, %d steps, return %.1f, end %s, block %c%d, lane %d/%d, "
          "r %.2f m, heading error %.1f deg, curvature %.4f 1/m, speed %.1f km/h, action "
          "(%.2f, %.2f), on_lane %d, continuous_line %d, route %.2f, saturated steer %.2f "
          "throttle %.2f\n",
          static_cast<unsigned long long>(scenario), env.map().block_ids.c_str(), step,
          episode_return, EndName(info), at.block, at.block_index, at.lane, at.lanes, at.r,
          at.heading_error * 180 / kPi, at.curvature, at.speed_km_h, action[0], action[1],
          info.on_lane, info.on_continuous_line, info.route_completion,
          static_cast<double>(saturated[0]) / step, static_cast<double>(saturated[1]) / step);
      if (no_pictures) continue;

      const std::string prefix = episodes == 1 ? out : out + "_s" + std::to_string(scenario);
      const drive::Image scene = drive::RenderTopDown(
          env.map(), drive::MapView(env.map(), scale, 10), trajectory, history.back().cars);
      drive::WritePng(scene, prefix + "_scenario.png");

      constexpr double kHalfExtent = 30;  // m around the ego
      constexpr double kFrameScale = 4;
      const int tile = static_cast<int>(2 * kHalfExtent * kFrameScale);
      const size_t first = strip_steps > 0 && history.size() > static_cast<size_t>(strip_steps) + 1
                               ? history.size() - 1 - strip_steps
                               : 0;
      const size_t span = history.size() - 1 - first;
      const int count = std::min<int>(frames, static_cast<int>(span + 1));
      drive::Image strip(count * (tile + 4) - 4, tile, drive::Rgb{255, 255, 255});
      for (int k = 0; k < count; ++k) {
        const size_t index =
            count == 1 ? history.size() - 1 : first + static_cast<size_t>(k) * span / (count - 1);
        const Frame& frame = history[index];
        const drive::Image picture = drive::RenderTopDown(
            env.map(), drive::CenteredView(frame.center, kHalfExtent, kFrameScale),
            frame.trajectory, frame.cars);
        strip.Paste(picture, k * (tile + 4), 0);
      }
      drive::WritePng(strip, prefix + "_frames.png");
      std::printf("wrote %s_scenario.png and %s_frames.png\n", prefix.c_str(), prefix.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unthrottle-drive-render: %s\n", e.what());
    return 1;
  }
  return 0;
}
