#include "common/role_main.h"
#include "deploy/evaluator_service.h"

int main(int argc, char** argv) {
  return unthrottle::RoleMain(argc, argv, "evaluator", "evaluator",
                              [](const unthrottle::RoleContext& context, const unthrottle::RoleArgs&) {
                                unthrottle::deploy::EvaluatorService(context).Run();
                              });
}
