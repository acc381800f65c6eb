// Embedded mode: every role is a thread of this process with a participant of its own, over
// the same topics as in process mode. With dds.embedded_transport "in_process" the pipeline's
// topics (wire::kInProcessTopics) go over the run's in-process bus, the rest over DDS, where
// Cyclone delivers between the roles without the network and the monitor can watch.

#include <spdlog/spdlog.h>

#include <functional>
#include <memory>
#include <stdexcept>
#include <thread>

#include "actors/actor_service.h"
#include "common/mutex.h"
#include "common/role_context.h"
#include "common/role_name.h"
#include "common/run_config.h"
#include "common/run_participant.h"
#include "deploy/evaluator_service.h"
#include "deploy/role_host.h"
#include "learner/learner_service.h"
#include "proto/wire/topics.h"
#include "replay/replay_service.h"

namespace unthrottle::deploy {
namespace {

// Builds the role's service (so that a configuration error surfaces from Start) and returns
// what runs it.
std::function<void()> MakeRole(const RoleName& role, const RoleContext& context, bool restore) {
  switch (role.kind()) {
    case RoleKind::kReplay: {
      replay::ReplayServiceOptions options;
      options.restore = restore;
      options.learner_lost_after = ReplayLearnerLostAfter(context.config);
      auto service = std::make_shared<replay::ReplayService>(context, options);
      return [service] { service->Run(); };
    }
    case RoleKind::kLearner: {
      learner::LearnerServiceOptions options;
      options.restore = restore;
      options.replay_lost_after = ReplayLearnerLostAfter(context.config);
      auto service = std::make_shared<learner::LearnerService>(context, options);
      return [service] { service->Run(); };
    }
    case RoleKind::kEvaluator: {
      EvaluatorServiceOptions options;
      options.restore = restore;
      auto service = std::make_shared<EvaluatorService>(context, options);
      return [service] { service->Run(); };
    }
    case RoleKind::kActor: {
      actors::ActorServiceOptions options;
      options.restore = restore;
      options.replay_lost_after = ReplayLearnerLostAfter(context.config);
      auto service = std::make_shared<actors::ActorService>(context, role.actor_id(), options);
      return [service] { service->Run(); };
    }
  }
  throw std::logic_error("launcher: no embedded role " + role.str());
}

class EmbeddedHost : public RoleHost {
 public:
  explicit EmbeddedHost(const HostSetup& setup) : setup_(setup) {}
  ~EmbeddedHost() override { Stop(/*grace_s=*/0); }

  void Start() override {
    for (const RoleName& role : RunRoles(setup_.config.actor().num_actors())) Add(role);
  }

  std::vector<RoleExit> Reap() override UNTHROTTLE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    std::vector<RoleExit> exits;
    for (const auto& role : roles_) {
      if (!role->ended || role->reaped) continue;
      role->reaped = true;
      RoleExit exit{role->name, !role->error, "returned", {}};
      if (role->error) {
        try {
          std::rethrow_exception(role->error);
        } catch (const std::exception& error) {
          exit.how = std::string("failed: ") + error.what();
        } catch (...) {
          exit.how = "failed";
        }
      }
      exits.push_back(std::move(exit));
    }
    return exits;
  }

  bool CanRestart() const override { return false; }
  void Restart(const std::string& role) override {
    throw std::logic_error("launcher: embedded roles are not restarted (" + role + ")");
  }
  void Kill(const std::string&) override {}

  int Running() const override UNTHROTTLE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    int running = 0;
    for (const auto& role : roles_) running += role->ended ? 0 : 1;
    return running;
  }

  bool IsRunning(const std::string& name) const override UNTHROTTLE_EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    for (const auto& role : roles_)
      if (role->name == name) return !role->ended;
    return false;
  }

  void Stop(double grace_s) override UNTHROTTLE_EXCLUDES(mutex_) {
    stop_ = true;
    // Joined without the lock: each thread takes it to record how its role ended.
    std::vector<std::unique_ptr<Role>> roles;
    {
      MutexLock lock(mutex_);
      roles.swap(roles_);
    }
    for (auto& role : roles) {
      if (role->thread.joinable()) role->thread.join();
    }
  }

 private:
  struct Role {
    std::string name;
    std::unique_ptr<wire::Participant> participant;
    std::unique_ptr<RoleContext> context;
    std::thread thread;
    std::exception_ptr error;
    bool ended = false;
    bool reaped = false;
  };

  void Add(const RoleName& name) UNTHROTTLE_EXCLUDES(mutex_) {
    auto role = std::make_unique<Role>();
    role->name = name.str();
    wire::ParticipantOptions options = RunParticipant(setup_.config, role->name);
    // The roles are all here: the pipeline's topics need not leave the process.
    if (setup_.config.dds().embedded_transport() == "in_process") {
      for (const wire::TopicSpec& topic : wire::kInProcessTopics)
        options.in_process_topics.push_back(topic.name);
    }
    role->participant = std::make_unique<wire::Participant>(options);
    role->context = std::make_unique<RoleContext>(
        RoleContext{setup_.config, *role->participant, setup_.run_dir, stop_});
    std::function<void()> run = MakeRole(name, *role->context, setup_.restore);
    Role* raw = role.get();
    {
      MutexLock lock(mutex_);
      roles_.push_back(std::move(role));
    }
    raw->thread = std::thread([this, raw, run] {
      std::exception_ptr error;
      try {
        run();
      } catch (...) {
        error = std::current_exception();
      }
      MutexLock lock(mutex_);
      raw->error = error;
      raw->ended = true;
    });
  }

  HostSetup setup_;
  std::atomic<bool> stop_{false};
  // Guards roles_ and each role's error, ended and reaped (written by the role's thread).
  mutable Mutex mutex_;
  std::vector<std::unique_ptr<Role>> roles_ UNTHROTTLE_GUARDED_BY(mutex_);
};

}  // namespace

std::unique_ptr<RoleHost> MakeEmbeddedHost(const HostSetup& setup) {
  return std::make_unique<EmbeddedHost>(setup);
}

}  // namespace unthrottle::deploy
