#pragma once
// Moved to umbrella/fab/parts/process_profile.hpp (fab/ by trade). Kept for cli/run.cpp and cli/layout.cpp,
// which another change is rewriting; remove once they include the new path.
#include "umbrella/fab/parts/process_profile.hpp"
