// unthrottle-learner --config <resolved run config> --run-dir <dir>

#include "common/role_main.h"
#include "learner/learner_service.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(
      argc, argv, "learner", "learner",
      [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs&) {
        unthrottle::learner::LearnerService(context).Run();
      });
}
