// The MakeHuman body (../shared/data/body/makehuman, CC0) as the performer.
#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <map>

#include "common/shared_data.h"
#include "core/error.h"
#include "studio/makehuman.h"
#include "studio/studio.h"

using namespace ti::studio;

namespace {

std::filesystem::path makehuman_dir() {
  return ti::test::shared_data("body/makehuman");
}

}  // namespace

TEST(MakeHuman, ClosedAdultSkinBoundToTheStudioLinks) {
  TI_REQUIRE_SHARED_DATA(makehuman_dir() / "base.obj");
  const LoadedBody mh = load_makehuman(makehuman_dir());
  const BodyMesh& b = mh.body;
  ASSERT_EQ(mh.skeleton.size(), 17);
  for (const char* name : {"pelvis", "head", "hand_l", "foot_r"})
    EXPECT_GE(mh.skeleton.find(name), 0) << name;
  // The skin of hm08: 13,380 vertices, 13,378 quads as triangles, closed, facing outwards.
  EXPECT_EQ(b.triangles.size(), 2u * 13378);
  std::map<std::pair<int, int>, int> edges;
  double volume = 0;
  for (const auto& t : b.triangles) {
    for (int k = 0; k < 3; ++k)
      edges[{std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3])}]++;
    volume += b.rest_positions[t[0]].cast<double>().dot(b.rest_positions[t[1]].cast<double>().cross(
                  b.rest_positions[t[2]].cast<double>())) /
              6;
  }
  std::size_t open = 0;
  for (const auto& e : edges)
    open += e.second != 2;
  EXPECT_EQ(open, 0u);
  EXPECT_GT(volume, 0.04);
  EXPECT_LT(volume, 0.1);
  float lo = 1e9, hi = -1e9;
  for (const auto& p : b.rest_positions) {
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  EXPECT_NEAR(lo, 0.0f, 1e-5f);
  EXPECT_GT(hi, 1.6f);
  EXPECT_LT(hi, 1.8f);
  // Left is +x; the hands hang below the shoulders; the head is above the neck.
  EXPECT_GT(mh.skeleton.links[mh.skeleton.find("hand_l")].joint_rest_m.x(), 0.2);
  EXPECT_GT(mh.skeleton.links[mh.skeleton.find("head")].tip_rest_m.y(), 1.6);
  std::vector<int> dominant(17, 0);
  std::map<Material, int> materials;
  for (std::size_t v = 0; v < b.weights.size(); ++v) {
    float sum = 0;
    for (float w : b.weights[v])
      sum += w;
    ASSERT_NEAR(sum, 1.0f, 1e-5f);
    dominant[b.weight_links[v][0]]++;
    materials[b.material[v]]++;
  }
  for (int l = 0; l < 17; ++l)
    EXPECT_GT(dominant[l], 30) << mh.skeleton.links[l].name;
  EXPECT_EQ(materials.size(), 5u);  // no tunic
}

TEST(MakeHuman, RendersAsTheStudioBody) {
  TI_REQUIRE_SHARED_DATA(makehuman_dir() / "base.obj");
  StudioSettings s;
  s.body = makehuman_dir().string();
  s.cluster = 4;
  Studio studio(s, make_studio_rig());
  EXPECT_EQ(studio.performer().body().triangles.size(), 2u * 13378);
  const StudioFrame f = studio.render(12.0, 0, StudioOutput::kRgbd);
  EXPECT_GT(f.truth.valid_pixels(), 2000);
  // Feet stay on the floor under the tai-chi form with this skeleton too.
  const auto& sk = studio.performer().skeleton();
  EXPECT_NEAR(f.posed.joint_positions_m[sk.find("foot_l")].y(),
              sk.links[sk.find("foot_l")].joint_rest_m.y(), 0.01);
}

TEST(MakeHuman, VerticesWithoutWeightsFollowTheNearestLinkOnly) {
  TI_REQUIRE_SHARED_DATA(makehuman_dir() / "base.obj");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("ti-test-makehuman-weights-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const char* f : {"base.obj", "default.mhskel"})
    std::filesystem::copy_file(makehuman_dir() / f, dir / f,
                               std::filesystem::copy_options::overwrite_existing);
  // Weights for the head only: every other vertex falls back to its nearest link.
  std::ofstream(dir / "default_weights.mhw") << "{ \"weights\": { \"head\": [[0, 1.0]] } }";
  const LoadedBody mh = load_makehuman(dir);
  for (std::size_t v = 0; v < mh.body.weights.size(); ++v) {
    float sum = 0;
    for (float w : mh.body.weights[v])
      sum += w;
    ASSERT_NEAR(sum, 1.0f, 1e-6f) << "vertex " << v;
  }
  std::ofstream(dir / "default_weights.mhw") << "{ \"weights\": { \"head\": [[0, \"x\"]] } }";
  EXPECT_THROW(load_makehuman(dir), ti::core::Error);
  std::ofstream(dir / "default_weights.mhw") << "{ \"weights\": { \"head\": [[0, 1e300]] } }";
  EXPECT_THROW(load_makehuman(dir), ti::core::Error);
  std::ofstream(dir / "default_weights.mhw") << "{ \"version\": 110 }";
  try {
    load_makehuman(dir);
    ADD_FAILURE() << "accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs a non-empty map 'weights'"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(MakeHuman, BrokenDirectoriesAreClearErrors) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("ti-test-makehuman-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  auto error_of = [&] {
    try {
      load_makehuman(dir);
    } catch (const ti::core::Error& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  std::filesystem::remove(dir / "base.obj");
  EXPECT_NE(error_of().find("base.obj: cannot open"), std::string::npos) << error_of();
  std::ofstream(dir / "base.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 9\n";
  EXPECT_NE(error_of().find("base.obj:5: a face refers to a vertex that does not exist"),
            std::string::npos)
      << error_of();
  std::ofstream(dir / "base.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\ng body\nf 1 2 3\n";
  std::ofstream(dir / "default.mhskel") << "{ \"joints\": { \"a\": [0, 1] }, \"bones\": {";
  EXPECT_NE(error_of().find("default.mhskel: not valid JSON"), std::string::npos) << error_of();
  std::ofstream(dir / "default.mhskel") << "{ \"joints\": { \"a\": [0, 7] }, \"bones\": {} }";
  EXPECT_NE(error_of().find("lists vertex 7"), std::string::npos) << error_of();
  std::ofstream(dir / "default.mhskel") << "{ \"joints\": { \"a\": [0] }, \"bones\": {} }";
  EXPECT_NE(error_of().find("no bone 'upperleg01."), std::string::npos) << error_of();
  // What OpenCV's JSON reader cannot take is refused before it, with the file's name.
  std::ofstream(dir / "default.mhskel")
      << "{ \"joints\": " << std::string(100000, '[') << std::string(100000, ']') << " }";
  EXPECT_NE(error_of().find("default.mhskel: line 1: nested 100001 levels deep (the limit is 64)"),
            std::string::npos)
      << error_of();
  std::ofstream(dir / "default.mhskel") << "{ \"joints\": { \"a\": [4294968695] } }";
  EXPECT_NE(error_of().find("the integer 4294968695 is too large"), std::string::npos)
      << error_of();
  std::ofstream(dir / "default.mhskel") << "{ \"joints\": { \"a\": [\"0\"] }, \"bones\": {} }";
  EXPECT_NE(error_of().find("a vertex index must be an integer"), std::string::npos) << error_of();
  std::ofstream(dir / "default.mhskel")
      << "{ \"name\": \"caf\\u00e9\", \"joints\": {}, \"bones\": { \"b\": 3 } }";
  EXPECT_NE(error_of().find("bone 'b' needs string fields head and tail"), std::string::npos)
      << error_of();
  std::filesystem::remove_all(dir);
  // The studio names the accepted values.
  StudioSettings s;
  s.body = "wooden";
  try {
    Studio studio(s, make_studio_rig());
    FAIL() << "accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'procedural', 'procedural-fine' or a MakeHuman"),
              std::string::npos);
  }
}
