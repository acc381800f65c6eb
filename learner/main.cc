// unthrottle-learner --config <resolved run config> --run-dir <dir> [--restore]

#include "common/role_main.h"
#include "common/run_config.h"
#include "learner/learner_service.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(
      argc, argv, unthrottle::RoleKind::kLearner,
      [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs& args) {
        unthrottle::learner::LearnerServiceOptions options;
        options.restore = args.restore;
        options.replay_lost_after = unthrottle::ReplayLearnerLostAfter(context.config);
        unthrottle::learner::LearnerService(context, options).Run();
      });
}
