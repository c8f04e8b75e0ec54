#pragma once
// Each subcommand registers itself on the CLI11 app; main dispatches.
#include <CLI/CLI.hpp>

namespace cellfield::apps {

void register_run(CLI::App& app);
void register_bench(CLI::App& app);
void register_analyze_cells(CLI::App& analyze);

}  // namespace cellfield::apps
