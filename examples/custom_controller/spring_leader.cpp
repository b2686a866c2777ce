// The linking route on teleop::runtime: a teleop-leader that knows the example's types
// without --plugin (its command line is teleop-leader's).
#include <teleop/runtime/endpoint_runner.hpp>

#include "custom_types.hpp"

int main(int argc, char** argv) {
  custom::register_types(teleop::config::Registry::global());
  return teleop::runtime::endpoint_main(argc, argv, teleop::control::Role::kLeader);
}
