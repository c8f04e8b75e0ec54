#pragma once
// `cellfield sweep` (issue 6), registered from register_export_vtk because
// main.cpp has no registration point of its own for it.
#include <CLI/CLI.hpp>

namespace cellfield::apps {

void register_sweep(CLI::App& app);

}  // namespace cellfield::apps
