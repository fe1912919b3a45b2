// The files a studio source reads when it starts, checked for the one cluster it renders: the
// rig it renders with, the rig whose calibration its caps carry (tistudiosrc's rig and
// calibration properties); and all it makes at start, board, body and motion included. Each
// throws core::Error with the message the element reports.
// Thread-safety: plain functions.
#pragma once

#include <optional>
#include <string>

#include "core/chess_board.h"
#include "core/error.h"
#include "core/rig.h"
#include "studio/studio.h"

namespace ti::studio {

// What a studio source is asked to read at start besides StudioSettings (its body and motion).
struct SourceFiles {
  std::string rig;          // rig file to render with, when it exists; empty: none
  std::string calibration;  // rig file whose calibration the caps carry; empty: none
  std::string board;        // a chessboard (core::parse_chess_board) instead of the performer
  StudioOutput output = StudioOutput::kCluster;
};

// What the source starts with.
struct SourceStart {
  std::optional<core::Rig> rig;          // from SourceFiles::rig when the file exists
  std::optional<core::Rig> calibration;  // from SourceFiles::calibration
  std::optional<core::ChessBoard> board;
  Performance performance;  // the motion, on the body of StudioSettings::body
};

// The part of a start that failed, in the order they are made.
enum class SourcePart { kRig, kCalibration, kBoard, kBody, kMotion };

// A failed start: its part, and the message the element reports ("Cannot use the rig file: ...").
class SourceError : public core::Error {
 public:
  SourceError(SourcePart part, const std::string& message) : Error(message), part_(part) {}
  SourcePart part() const { return part_; }

 private:
  SourcePart part_;
};

// Reads and makes each part in turn; throws SourceError for the first that fails (a board with
// the kRgbd output, which has no ground truth for it, included).
SourceStart load_source_start(const StudioSettings& settings, const SourceFiles& files);

// The rig file at `path` when it exists (else nullopt): it must have `cluster`, with one image
// size for all four cameras.
std::optional<core::Rig> load_render_rig(const std::string& path, int cluster);

// The rig file at `path`, which must have `cluster`.
core::Rig load_calibration_rig(const std::string& path, int cluster);

// Throws unless the images of `cluster` in `calibration` (read from `path`) are width x height.
void check_calibration_size(const core::Rig& calibration, const std::string& path, int cluster,
                            int width, int height);

}  // namespace ti::studio
