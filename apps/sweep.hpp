#pragma once
// `cellfield sweep`, registered from register_export_vtk because
// main.cpp has no registration point of its own for it.
#include <CLI/CLI.hpp>

namespace cellfield::apps {

void register_sweep(CLI::App& app);

}  // namespace cellfield::apps
