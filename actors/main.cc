// unthrottle-actor --config <resolved run config> --run-dir <dir> --actor-id N

#include "actors/actor_service.h"
#include "common/role_main.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(
      argc, argv, "actor", "actor/{id}",
      [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs& args) {
        unthrottle::actors::ActorService(context, args.actor_id).Run();
      });
}
