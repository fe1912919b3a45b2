// Trinocular (multi-baseline) matching in the reference camera's inverse-depth space.
//
// Input: the three rectified images of a triplet (rectification.h), the foreground mask of each
// (background.h) and the rectified pixels that see anything. Output: inverse depth per rectified
// reference pixel.
//
// 1. Census transform (5 x 5 window by default, at most 7 x 7 = 48 bits) of each image: robust
//    to the gain and vignetting differences between cameras.
// 2. Hypotheses uniform in inverse depth w between 1/max_depth and 1/min_depth, one step moving
//    the longest baseline's image point by `step_px`. For every foreground reference pixel p and
//    hypothesis w, the cost is the sum over the second and third cameras of the Hamming distance
//    between p's census and the census at p + shift_j(w) (nearest pixel), plus the absolute
//    intensity difference truncated at `intensity_limit`, times `intensity_weight` / 16: both
//    pairs vote in the same depth space, the worse one counting at most `occlusion_truncation`
//    more than the better one (a point hidden from one camera is matched by the other). A target
//    that falls on that camera's background adds `background_penalty` (a person's point cannot
//    be seen as background); a target outside the image costs half of the census bits (no
//    information).
// 3. Semi-global aggregation along 4 paths (rows and columns; 8 with the diagonals) with
//    penalties p1 for a step of one hypothesis and p2 for larger jumps (p2 lowered across
//    intensity edges); paths start afresh at the edge of the foreground, so the background never
//    smooths into the person.
// 4. Winner takes all, sub-pixel refinement by a parabola through the three costs around the
//    minimum, then consistency checks:
//    - range: a minimum at the nearest or farthest hypothesis means the surface lies outside
//      the depth range; the pixel gets no depth;
//    - uniqueness: the best cost must beat every hypothesis more than one step away by
//      `uniqueness_percent`;
//    - cross check: seen from camera j, the best hypothesis of the target pixel must agree with
//      p's within one step, for at least one of the two cameras (a point occluded in one camera
//      is still checked by the other);
//    - speckle removal: connected regions smaller than `speckle_size` pixels whose hypotheses
//      differ by at most two steps are dropped (cv::filterSpeckles);
//    - `fill_holes` (off by default): rejected pixels inside the foreground take the farther of
//      the nearest valid values on their row (background-side fill, for dense evaluations);
//    - `median` (on by default): a 3 x 3 median of the result.
//
// Thread-safety: match() is not reentrant per instance (scratch buffers).
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "rectification.h"

namespace ti::stereo {

struct MatcherOptions {
  double min_depth_m = 0.8;  // nearest depth searched, rectified z
  double max_depth_m = 4.0;  // farthest
  double step_px = 1.0;      // image shift of the longest baseline between hypotheses
  int census_width = 5, census_height = 5;  // odd, at most 49 pixels (48 bits)
  int p1 = 20;                              // SGM penalty for one step (census bits)
  int p2 = 160;                             // SGM penalty for a larger jump
  int paths = 4;                            // SGM paths: 4 (rows and columns) or 8 (and diagonals)
  int background_penalty = 24;
  // When > 0, the worse of the two cameras' costs counts at most this much more than the better
  // one (census bits), so that a point hidden from one camera is matched by the other.
  int occlusion_truncation = 8;
  // Absolute intensity difference added to the census cost: min(|a - b|, limit) * weight / 16.
  int intensity_weight = 8, intensity_limit = 30;
  int uniqueness_percent = 5;
  bool cross_check = true;
  int speckle_size = 30;  // pixels at 320 x 240; scaled with the image area; 0 = off
  bool fill_holes = false;
  bool median = true;  // 3 x 3 median of the result
};

struct MatchStats {
  int hypotheses = 0;
  int foreground = 0;    // reference pixels searched
  int matched = 0;       // with an inverse depth in the end
  int out_of_range = 0;  // best at the nearest or farthest hypothesis: outside the range
  int not_unique = 0;    // rejected by the uniqueness test
  int inconsistent = 0;  // rejected by the cross check
  int speckles = 0;      // removed as speckles
  int filled = 0;        // filled by fill_holes
};

class TrinocularMatcher {
 public:
  // Throws core::Error for options that cannot work (min_depth >= max_depth, ...).
  TrinocularMatcher(const RectifiedGeometry& geometry, const MatcherOptions& options);

  const MatcherOptions& options() const { return options_; }
  int hypotheses() const { return int(inverse_depths_.size()); }
  int census_bits() const { return options_.census_width * options_.census_height - 1; }
  double inverse_depth(double hypothesis) const { return w0_ + hypothesis * dw_; }

  // images, foreground, valid: CV_8U, rectified size. inverse_depth: CV_32F, 0 = no match.
  MatchStats match(const std::array<cv::Mat, kTripletSize>& images,
                   const std::array<cv::Mat, kTripletSize>& foreground,
                   const std::array<cv::Mat, kTripletSize>& valid, cv::Mat& inverse_depth);

 private:
  void compute_costs(const std::array<cv::Mat, kTripletSize>& foreground,
                     const std::array<cv::Mat, kTripletSize>& valid);
  void aggregate(const cv::Mat& reference);

  const std::array<cv::Mat, kTripletSize>* images_ = nullptr;  // during match()
  RectifiedGeometry geometry_;
  MatcherOptions options_;
  double w0_ = 0, dw_ = 0;
  std::vector<double> inverse_depths_;
  int padded_ = 0;  // hypotheses rounded up to a multiple of 8
  // Integer shift of cameras 1 and 2 per hypothesis.
  std::array<std::vector<cv::Point>, kTripletSize> shifts_;

  // Scratch, reused between frames.
  std::array<cv::Mat, kTripletSize> census_;  // CV_64F storage holding uint64 census words
  int margin_ = 0;                            // the largest shift, pixels
  std::array<std::vector<std::uint64_t>, kTripletSize> targets_;  // packed target words
  cv::Mat mask_;                    // CV_8U, reference pixels searched
  cv::Rect box_;                    // bounding box of mask_
  std::vector<std::uint8_t> cost_;  // per box pixel and hypothesis (costs stay below 255)
  std::vector<std::int16_t> sum_, path_;
  std::vector<std::int16_t> winner_;  // best hypothesis per box pixel, -1 = none
  std::vector<float> subpixel_;
  cv::Mat hypothesis_map_;
};

// Census transform with a width x height window (odd sizes, at most 49 pixels) of the pixels
// inside `roi`: bit i (counted from the last neighbour) is set when the i-th neighbour
// (row-major, centre skipped) is darker than the centre. Pixels outside `roi` or closer to the
// border than half the window get 0. `out` is CV_64F storage of uint64 words.
void census_transform(const cv::Mat& gray, int width, int height, const cv::Rect& roi,
                      cv::Mat& out);

}  // namespace ti::stereo
