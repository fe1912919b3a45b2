#include "studio/source_files.h"

#include <exception>

#include "core/error.h"
#include "io/rig_file.h"
#include "studio/studio.h"

namespace ti::studio {

namespace {

std::string not_in_rig(const std::string& path, int cluster) {
  return path + ": cluster " + std::to_string(cluster) + " is not in the rig";
}

// Runs `make`, its failure reported as `part` with `what` before the reason.
template <class Make>
auto part_of_start(SourcePart part, const char* what, Make make) {
  try {
    return make();
  } catch (const std::exception& e) {
    throw SourceError(part, std::string(what) + ": " + e.what());
  }
}

}  // namespace

std::optional<core::Rig> load_render_rig(const std::string& path, int cluster) {
  std::optional<core::Rig> rig = load_rig_if_present(path);
  if (!rig)
    return rig;
  const core::Cluster* c = rig->find(cluster);
  if (!c)
    throw core::Error(not_in_rig(path, cluster));
  for (const core::Camera& cam : c->cameras)
    if (cam.width != c->cameras[0].width || cam.height != c->cameras[0].height)
      throw core::Error(path + ": cluster " + std::to_string(cluster) +
                        ": the studio needs one image size for all four cameras");
  return rig;
}

core::Rig load_calibration_rig(const std::string& path, int cluster) {
  core::Rig rig = io::load_rig(path);
  if (!rig.find(cluster))
    throw core::Error(not_in_rig(path, cluster));
  return rig;
}

void check_calibration_size(const core::Rig& calibration, const std::string& path, int cluster,
                            int width, int height) {
  const core::Camera& cam = calibration.find(cluster)->cameras[0];
  if (cam.width != width || cam.height != height)
    throw core::Error(path + " is for " + std::to_string(cam.width) + "x" +
                      std::to_string(cam.height) + " images, the stream has " +
                      std::to_string(width) + "x" + std::to_string(height));
}

SourceStart load_source_start(const StudioSettings& settings, const SourceFiles& files) {
  SourceStart start;
  if (!files.rig.empty())
    start.rig = part_of_start(SourcePart::kRig, "Cannot use the rig file",
                              [&] { return load_render_rig(files.rig, settings.cluster); });
  if (!files.calibration.empty())
    start.calibration =
        part_of_start(SourcePart::kCalibration, "Cannot use the calibration file",
                      [&] { return load_calibration_rig(files.calibration, settings.cluster); });
  if (!files.board.empty())
    start.board = part_of_start(SourcePart::kBoard, "Cannot show the board", [&] {
      if (files.output == StudioOutput::kRgbd)
        throw core::Error(
            "a board capture has no ground-truth output: use output=cluster or output=colour");
      return core::parse_chess_board(files.board);
    });
  const SharedBody body = part_of_start(SourcePart::kBody, "Cannot use the body",
                                        [&] { return shared_body(settings.body); });
  start.performance = part_of_start(SourcePart::kMotion, "Cannot use the motion file",
                                    [&] { return make_performance(settings, *body.skeleton); });
  return start;
}

}  // namespace ti::studio
