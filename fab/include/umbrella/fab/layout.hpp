#pragma once
// Moved to umbrella/fab/layout/layout.hpp (fab/ by trade). Kept for cli/run.cpp and cli/layout.cpp,
// which another change is rewriting; remove once they include the new path.
#include "umbrella/fab/layout/layout.hpp"
