// The subcommands of the tumbler program.
#pragma once

#include <string>

namespace tumbler::app {
int cmd_info();
}  // namespace tumbler::app
