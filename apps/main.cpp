// cellfield: one executable, subcommands over the io, solver and analysis
// libraries. User errors end with one line on stderr and the exit code of
// docs/errors.md.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/comm.hpp"
#include "subcommands.hpp"

namespace {

// An error on one of several processes (mpirun): an error every process has
// (cellfield::solver::error_agreed, or a usage or input error: every process
// reads the same command line and files alike) ends them all cleanly, printed
// by process 0; any other ends every process at once, printed by the one that
// has it.
[[noreturn]] void end_with(const std::string& what, int code) {
  const auto comm = cellfield::solver::world_comm();
  const bool agreed = cellfield::solver::error_agreed() || code == int(cellfield::ExitCode::usage) ||
                      code == int(cellfield::ExitCode::input);
  if (comm->size() > 1 && !agreed) {
    fmt::print(stderr, "cellfield: {} (process {} of {})\n", what, comm->rank(), comm->size());
    std::fflush(nullptr);
    comm->abort(code);
  }
  if (comm->rank() == 0) fmt::print(stderr, "cellfield: {}\n", what);
  std::fflush(nullptr);
  cellfield::solver::finalize_parallel();
  // Without the exit handlers: after a failed write (disk full) libhdf5's
  // own handler would retry closing the file's objects and print "infinite
  // loop closing library". Every file cellfield keeps is already flushed.
  std::_Exit(code);
}

}  // namespace

int main(int argc, char** argv) {
  cellfield::solver::init_parallel(&argc, &argv);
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
    const int code = app.exit(e) == 0 ? 0 : int(cellfield::ExitCode::usage);
    cellfield::solver::finalize_parallel();
    return code;
  } catch (const cellfield::Error& e) {
    end_with(fmt::format("error: {}", e.what()), int(e.code()));
  } catch (const std::bad_alloc&) {
    // Not a bug: the input or the configuration needs more memory than there is.
    end_with("error: out of memory (input or configuration too large for this machine)",
             int(cellfield::ExitCode::runtime));
  } catch (const std::exception& e) {
    end_with(fmt::format("internal error: {}", e.what()), int(cellfield::ExitCode::internal));
  }
  cellfield::solver::finalize_parallel();
  return 0;
}
