// Defects of non-confluent tissue: elliptical label cells covering about a
// third of the image, long axes along a director field with one +1/2 and one
// -1/2 at known places. The coverage-normalised coarse-graining finds exactly
// the two; too little coverage is reported, never a silent empty result.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>

#include "cellfield/analysis/defect_flow.hpp"
#include "cellfield/io/error.hpp"
#include "cellfield/io/label_image.hpp"
#include "image_synth.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

using synth::sparse_tissue;
using synth::SparseTissue;

analysis::DefectAnalysisResult analyse(const io::LabelImage& img, analysis::DefectAnalysisOptions opts = {}) {
  std::vector<io::Frame> frames{io::frame_from_labels(img, {}, 0, "sparse.tif")};
  synth::VectorSource src(std::move(frames), false);
  return analysis::analyze_defects(src, opts);
}

const std::vector<synth::PointDefect> kPut{{90, 120, 0.5}, {170, 120, -0.5}};

// Exactly one +1/2 and one -1/2, each within `tol` pixels of where it was put.
void expect_two(const analysis::DefectAnalysisResult& res, double tol, const std::string& what) {
  ASSERT_EQ(res.defects.n_rows(), 2u) << what;
  for (std::size_t r = 0; r < 2; ++r) {
    const double x = res.defects.number(r, "x"), y = res.defects.number(r, "y");
    const double q = res.defects.number(r, "charge");
    const synth::PointDefect& p = q > 0 ? kPut[0] : kPut[1];
    EXPECT_LT(std::hypot(x - p.x, y - p.y), tol) << what << ": charge " << q << " at " << x << ", " << y;
  }
  EXPECT_EQ(res.summary["n_plus"], 1) << what;
  EXPECT_EQ(res.summary["n_minus"], 1) << what;
}

}  // namespace

TEST(SparseDefects, FoundDownToThirtyPercentCoverage) {
  // Lattice spacings for about 37 % and 30 % coverage of 7 x 3.5 pixel
  // ellipses.
  for (double d : {15.5, 17.2}) {
    const SparseTissue t = sparse_tissue(260, 240, d, 7.0, 3.5, kPut);
    const std::string what = "coverage " + std::to_string(t.coverage);
    EXPECT_LT(t.coverage, 0.38) << what;
    EXPECT_GT(t.coverage, 0.29) << what;
    const auto res = analyse(t.image);
    expect_two(res, 0.5 * d, what);
    EXPECT_TRUE(res.summary["warnings"].is_array()) << what;
    EXPECT_TRUE(res.summary["warnings"].empty()) << what << ": " << res.summary["warnings"].dump();
    // The coverage of the tissue, as measured (every grid point is valid here).
    EXPECT_NEAR(res.summary["covered_fraction"].get<double>(), t.coverage, 1e-9) << what;
  }
}

TEST(SparseDefects, TooLittleCoverageIsReported) {
  // 7 x 3.5 ellipses 40 pixels apart cover about 6 %: nothing can be detected,
  // and the summary says so.
  const SparseTissue t = sparse_tissue(260, 240, 40.0, 7.0, 3.5, kPut);
  EXPECT_LT(t.coverage, 0.08);
  const auto res = analyse(t.image);
  ASSERT_FALSE(res.summary["warnings"].empty());
  EXPECT_NE(res.summary["warnings"][0].get<std::string>().find("coverage"), std::string::npos)
      << res.summary["warnings"].dump();
  EXPECT_LT(res.summary["valid_fraction"].get<double>(), 0.5);
}

TEST(SparseDefects, EmptyRegionIsReportedAndDefectsStillFound) {
  // Tissue only where x < 210: the right fifth of the image is empty; both
  // defects lie inside the tissue and are found; the empty part is reported.
  const SparseTissue t = sparse_tissue(260, 240, 15.0, 7.0, 3.5, kPut, -1e9, 210);
  const auto res = analyse(t.image);
  expect_two(res, 7.5, "tissue with an empty region");
  ASSERT_FALSE(res.summary["warnings"].empty());
  const double vf = res.summary["valid_fraction"].get<double>();
  EXPECT_GT(vf, 0.7);
  EXPECT_LT(vf, 0.9);
}

TEST(SparseDefects, InvalidCoarseLengthIsRefused) {
  const SparseTissue t = sparse_tissue(120, 120, 15.0, 7.0, 3.5, {{60, 60, 0.5}});
  for (double bad : {0.0, -1.0, 0.4, double(INFINITY), 1e6}) {
    analysis::DefectAnalysisOptions o;
    o.nematic.coarse_length = bad;
    try {
      analyse(t.image, o);
      ADD_FAILURE() << "coarse length " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::usage) << bad;
      EXPECT_NE(std::string(e.what()).find("--coarse-length"), std::string::npos) << e.what();
    }
  }
}
