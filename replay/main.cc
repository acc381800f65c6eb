// unthrottle-replay --config <resolved run config> --run-dir <dir> [--restore]

#include "common/role_main.h"
#include "common/run_config.h"
#include "replay/replay_service.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(
      argc, argv, unthrottle::RoleKind::kReplay,
      [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs& args) {
        unthrottle::replay::ReplayServiceOptions options;
        options.restore = args.restore;
        options.learner_lost_after = unthrottle::ReplayLearnerLostAfter(context.config);
        // Here only SIGINT/SIGTERM set context.stop: snapshot so that --restore can resume.
        options.snapshot_on_stop = true;
        unthrottle::replay::ReplayService(context, options).Run();
      });
}
