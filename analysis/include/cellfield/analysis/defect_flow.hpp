#pragma once
// The analyses behind `cellfield analyze defects`, `analyze flow` and
// `analyze confinement`: every frame of a FrameSource, returned as tables with
// stable column names and a JSON summary (docs/defects-and-flow.md lists every
// column, key and default).
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/analysis/defect_tracks.hpp"
#include "cellfield/analysis/defects.hpp"
#include "cellfield/analysis/image_orientation.hpp"
#include "cellfield/analysis/kymograph.hpp"
#include "cellfield/analysis/nematic_field.hpp"
#include "cellfield/analysis/strain.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/grey_source.hpp"
#include "cellfield/io/table.hpp"

namespace cellfield::analysis {

// The +1/2 statistics of persistent tracks count the steps of tracks with at
// least this many detections (docs/defects-and-flow.md, "Tracking").
inline constexpr int kDefaultPersistentFrames = 10;

// Lengths in physical units; NaN = a default in terms of the mean cell radius
// R = sqrt(<A>/pi) of the first frame.
struct DefectAnalysisOptions {
  NematicOptions nematic;                          // coarse_length default R
  DefectOptions detect;                            // probe radius default max(2 h, coarse_length / 2)
  DefectMethod method = DefectMethod::degenerate;  // the reported one; the other cross-checks
  double max_displacement = io::kNaN;              // default R
  int memory = 3;
  double pair_distance = io::kNaN;     // default 2 R
  int persistent_frames = kDefaultPersistentFrames;  // tracks of the *_persistent summary keys
  int figure_frame = kLastFrame;       // frame of director.csv and contours.csv (-1: none)
  double director_spacing = io::kNaN;  // director.csv sampling, default R / 2
  // analyze_image_defects only: the orientation of the image itself (R is
  // then its sigma).
  ImageOrientationOptions image;
};

struct DefectAnalysisResult {
  io::Table defects;   // frame,x,y,charge,axis,track
  io::Table tracks;    // track,charge,first_frame,last_frame,n_frames,duration,mean_speed,
                       // mean_vx,mean_vy,created,annihilated
  io::Table steps;     // frame,time,track,charge,vx,vy,speed,motion_angle
  io::Table events;    // frame,time,kind,x,y,track_plus,track_minus,distance
  io::Table director;  // x,y,angle,order (figure frame)
  io::Table contours;  // frame,label,loop,x,y (figure frame)
  nlohmann::json summary;
  // Frames or regions where too little of the image is covered by cells for
  // defects to be detected (also in summary["warnings"]); the app prints them.
  std::vector<std::string> warnings;
};

// The tables of a tracking (columns as in DefectAnalysisResult) and the
// summary keys that depend on it alone: n_plus, n_minus, n_creations,
// n_annihilations, mean_speed_plus, mean_speed_minus, head_first_fraction_plus,
// mean_cos_motion_plus, n_steps_plus, n_steps_minus, n_tracks, and the +1/2
// statistics of the steps of tracks with at least `persistent_frames`
// detections (persistent_frames, n_steps_plus_persistent,
// mean_speed_plus_persistent, head_first_fraction_plus_persistent), each
// head-first fraction with its 95 % Wilson interval (*_ci). `times` are the
// frames' times given to track_defects.
struct TrackingTables {
  io::Table defects, tracks, steps, events;
  nlohmann::json summary;
};
TrackingTables tracking_tables(const DefectTracking& tracking, const std::vector<double>& times,
                               int persistent_frames = kDefaultPersistentFrames);

// The Wilson score interval of a binomial fraction k / n at z standard
// deviations (z = 1.96: 95 %); NaN for n = 0.
std::array<double, 2> wilson_interval(long k, long n, double z);

// Below this fraction of the domain searched (valid points), a frame is reported.
inline constexpr double kWarnValidFraction = 0.9;

inline constexpr const char* kDefectAnalysisSchema = "cellfield.analyze.defects/1";
DefectAnalysisResult analyze_defects(const io::FrameSource& source, const DefectAnalysisOptions& opts);

// The same detection, tracking, tables and summary on the director field of a
// grey-level image or movie (opts.image.method structure_tensor) or of an angle
// map with an optional weight (angle_map; one weight frame for all frames, or
// one per frame), docs/image-orientation.md. The defaults in terms of R use
// R = sigma; `contours` stays empty; the summary adds orientation, sigma,
// gradient_sigma or angle_unit / angle_direction / weight, and min_weight.
DefectAnalysisResult analyze_image_defects(const io::GreySource& image, const io::GreySource* weight,
                                           const DefectAnalysisOptions& opts);

// Cell velocities of every frame: the producer's (simulations) where finite,
// else centre-of-mass displacement from the previous frame (NaN on the first).
struct FrameCells {
  std::vector<CellShape> shapes;
  std::vector<Vec2> centres;  // wrapped
  std::vector<Vec2> velocities;
};

struct FlowAnalysisOptions {
  double spacing = io::kNaN;         // velocity grid spacing, default R / 4 (a multiple of h)
  double correlation_dr = io::kNaN;  // default: the velocity grid spacing
  double strain_box = 8;             // side of the box around each +1/2, length units
  int strain_n = 16;                 // points per side of the strain map
  NematicOptions nematic;            // defects for the strain average
  DefectOptions detect;
};

struct FlowAnalysisResult {
  io::Table correlation;  // r,C
  io::Table frames;       // frame,time,rms_velocity,rms_vorticity,n_defects_plus
  StrainMap strain;
  nlohmann::json summary;
};

inline constexpr const char* kFlowAnalysisSchema = "cellfield.analyze.flow/1";
FlowAnalysisResult analyze_flow(const io::FrameSource& source, const FlowAnalysisOptions& opts);

struct ConfinementOptions {
  Vec2 centre{io::kNaN, io::kNaN};  // default: centroid of the allowed mask, else the box centre
  double dr = io::kNaN;             // radial bin, default R / 2
  double spacing = io::kNaN;        // velocity grid spacing, default R / 4
};

struct ConfinementResult {
  io::Table kymograph;  // frame,time,r,v_r,v_theta,n
  io::Table rotation;   // frame,time,angular_velocity,rigid_fraction
  // Per radius bin over the frames in which it holds points: the means of the
  // bin's v_r and v_theta, the fraction of those frames with v_theta > 0.
  io::Table profile;  // r,v_r,v_theta,positive_fraction,n_frames
  nlohmann::json summary;
};

inline constexpr const char* kConfinementAnalysisSchema = "cellfield.analyze.confinement/1";
ConfinementResult analyze_confinement(const io::FrameSource& source, const ConfinementOptions& opts);

}  // namespace cellfield::analysis
