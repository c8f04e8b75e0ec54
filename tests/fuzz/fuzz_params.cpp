// libFuzzer target: the TOML config parser with the solver's parameter
// registry, then the cross-key validation of SimConfig::from. Any exception
// other than cellfield::Error, and any sanitizer report, is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "cellfield/io/error.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/solver/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const cellfield::io::ParamRegistry reg = cellfield::solver::solver_parameters();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto p = cellfield::io::parse_params(reg, text, "fuzz.toml");
    // Skip grids the fuzzer's memory limit cannot hold (the config check that
    // refuses them is tested in test_errors); files named by the input are not
    // read (init.file, confinement.mask).
    const double nx = p.real("domain.lx") / p.real("numerics.h"), ny = p.real("domain.ly") / p.real("numerics.h");
    if (nx * ny > 4e6 || !p.text("confinement.mask").empty() || !p.text("init.file").empty()) return 0;
    (void)cellfield::solver::SimConfig::from(p);
  } catch (const cellfield::Error&) {
  }
  return 0;
}
