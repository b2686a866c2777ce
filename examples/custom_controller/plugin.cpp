// The plugin's entry points: teleop loads this library with --plugin and calls
// teleop_register with its registry.
#include "custom_types.hpp"

TELEOP_PLUGIN(registry) { custom::register_types(registry); }
