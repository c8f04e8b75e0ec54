// cellfield: one executable, subcommands over the io, solver and analysis
// libraries. User errors end with one line on stderr and the exit code of
// docs/errors.md.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "cellfield/io/error.hpp"
#include "subcommands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"cellfield: multiphase-field simulation and analysis of cell monolayers"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "cellfield 0.1.0");
  cellfield::apps::register_run(app);
  cellfield::apps::register_bench(app);
  auto* analyze = app.add_subcommand("analyze", "analyse a trajectory or segmented images");
  analyze->require_subcommand(1);
#ifdef CELLFIELD_HAVE_ANALYZE_CELLS
  cellfield::apps::register_analyze_cells(*analyze);
#endif
#ifdef CELLFIELD_HAVE_ANALYSIS_II
  cellfield::apps::register_analyze_defects(*analyze);
  cellfield::apps::register_analyze_flow(*analyze);
  cellfield::apps::register_analyze_confinement(*analyze);
#endif
#ifdef CELLFIELD_HAVE_EXPORT_VTK
  cellfield::apps::register_export_vtk(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : int(cellfield::ExitCode::usage);
  } catch (const cellfield::Error& e) {
    fmt::print(stderr, "cellfield: error: {}\n", e.what());
    // Without the exit handlers: after a failed write (disk full) libhdf5's
    // own handler would retry closing the file's objects and print "infinite
    // loop closing library". Every file cellfield keeps is already flushed.
    std::fflush(nullptr);
    std::_Exit(int(e.code()));
  } catch (const std::bad_alloc&) {
    // Not a bug: the input or the configuration needs more memory than there is.
    fmt::print(stderr, "cellfield: error: out of memory (input or configuration too large for this machine)\n");
    return int(cellfield::ExitCode::runtime);
  } catch (const std::exception& e) {
    fmt::print(stderr, "cellfield: internal error: {}\n", e.what());
    return int(cellfield::ExitCode::internal);
  }
  return 0;
}
