#pragma once
// Each subcommand registers itself on the CLI11 app; main dispatches.
#include <CLI/CLI.hpp>

namespace cellfield::apps {

void register_run(CLI::App& app);
void register_bench(CLI::App& app);
void register_analyze_cells(CLI::App& analyze);
// Analysis II (defects, flow, confinement), compiled when present.
void register_analyze_defects(CLI::App& analyze);
void register_analyze_flow(CLI::App& analyze);
void register_analyze_confinement(CLI::App& analyze);
// VTK export, compiled when present.
void register_export_vtk(CLI::App& app);

}  // namespace cellfield::apps
