// Embedded mode: every role is a thread of this process with a DDS participant of its own,
// over the same topics as in process mode; Cyclone delivers between them without the network.

#include <spdlog/spdlog.h>

#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "actors/actor_service.h"
#include "common/role_context.h"
#include "deploy/evaluator_service.h"
#include "deploy/role_host.h"
#include "learner/learner_service.h"
#include "replay/replay_service.h"

namespace unthrottle::deploy {
namespace {

wire::ParticipantOptions RoleParticipant(const config::RunConfig& config, std::string sender) {
  wire::ParticipantOptions options;
  options.run_id = config.run_id();
  options.sender = std::move(sender);
  options.profile = config.dds().profile();
  options.peers.assign(config.dds().peers().begin(), config.dds().peers().end());
  options.domain_id = config.dds().domain_id();
  return options;
}

class EmbeddedHost : public RoleHost {
 public:
  explicit EmbeddedHost(const HostSetup& setup) : setup_(setup) {}
  ~EmbeddedHost() override { Stop(/*grace_s=*/0); }

  void Start() override {
    // The replay first, so that the learner's and actors' writers find their reader early.
    Add("replay", [](const RoleContext& context) {
      auto service = std::make_shared<replay::ReplayService>(context);
      return [service] { service->Run(); };
    });
    Add("learner", [](const RoleContext& context) {
      auto service = std::make_shared<learner::LearnerService>(context);
      return [service] { service->Run(); };
    });
    Add("evaluator", [](const RoleContext& context) {
      auto service = std::make_shared<EvaluatorService>(context);
      return [service] { service->Run(); };
    });
    for (int actor = 0; actor < setup_.config.actor().num_actors(); ++actor) {
      Add("actor/" + std::to_string(actor), [actor](const RoleContext& context) {
        auto service = std::make_shared<actors::ActorService>(context, actor);
        return [service] { service->Run(); };
      });
    }
  }

  void Check() override {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& role : roles_) {
      if (role->error) {
        try {
          std::rethrow_exception(role->error);
        } catch (const std::exception& error) {
          throw std::runtime_error(role->name + " failed: " + error.what());
        }
      }
    }
  }

  void Stop(double grace_s) override {
    stop_ = true;
    for (auto& role : roles_) {
      if (role->thread.joinable()) role->thread.join();
    }
    roles_.clear();
  }

  int actor_restarts() const override { return 0; }

 private:
  struct Role {
    std::string name;
    std::unique_ptr<wire::Participant> participant;
    std::unique_ptr<RoleContext> context;
    std::thread thread;
    std::exception_ptr error;
  };

  // Builds the service here, so a configuration error surfaces from Start; runs it on a thread.
  void Add(const std::string& name,
           const std::function<std::function<void()>(const RoleContext&)>& make) {
    auto role = std::make_unique<Role>();
    role->name = name;
    role->participant = std::make_unique<wire::Participant>(RoleParticipant(setup_.config, name));
    role->context = std::make_unique<RoleContext>(
        RoleContext{setup_.config, *role->participant, setup_.run_dir, stop_});
    std::function<void()> run = make(*role->context);
    Role* raw = role.get();
    role->thread = std::thread([this, raw, run] {
      try {
        run();
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        raw->error = std::current_exception();
      }
    });
    roles_.push_back(std::move(role));
  }

  HostSetup setup_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::unique_ptr<Role>> roles_;
};

}  // namespace

std::unique_ptr<RoleHost> MakeEmbeddedHost(const HostSetup& setup) {
  return std::make_unique<EmbeddedHost>(setup);
}

}  // namespace unthrottle::deploy
