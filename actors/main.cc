// unthrottle-actor --config <resolved run config> --run-dir <dir> --actor-id N [--restore]

#include "actors/actor_service.h"
#include "common/role_main.h"
#include "common/run_config.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(
      argc, argv, unthrottle::RoleKind::kActor,
      [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs& args) {
        unthrottle::actors::ActorServiceOptions options;
        options.restore = args.restore;
        options.replay_lost_after = unthrottle::ReplayLearnerLostAfter(context.config);
        // Here only SIGINT/SIGTERM set context.stop: save the state so that --restore resumes.
        options.save_on_stop = true;
        unthrottle::actors::ActorService(context, args.actor_id, options).Run();
      });
}
