// lib/studio: virtual rig, body, motion, renderer and ground truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include "core/error.h"
#include "core/mesh_samples.h"
#include "core/rig.h"
#include "io/rig_file.h"
#include "studio/body.h"
#include "studio/cluster_renderer.h"
#include "studio/performer.h"
#include "studio/performer_skeleton.h"
#include "studio/rasterizer.h"
#include "studio/studio.h"
#include "studio/studio_rig.h"
#include "studio/surface_samples.h"
#include "studio/tai_chi.h"

using namespace ti::studio;
using ti::core::CameraRole;

namespace {

constexpr double kDeg = std::numbers::pi / 180;

// One body for the whole test program: building it takes a fraction of a second.
const std::shared_ptr<const BodyMesh>& shared_body() {
  static const auto body =
      std::make_shared<const BodyMesh>(make_procedural_body(performer_skeleton()));
  return body;
}

Performer tai_chi_performer() {
  const auto sk = performer_skeleton();
  return Performer(sk, shared_body(), std::make_shared<TaiChiMotion>(sk));
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

}  // namespace

TEST(StudioRig, TwelveClustersEvenlySpacedAroundTheWorkspace) {
  const ti::core::Rig rig = make_studio_rig();
  ASSERT_EQ(rig.clusters.size(), 12u);
  for (int i = 0; i < 12; ++i) {
    const ti::core::Cluster& c = rig.clusters[i];
    EXPECT_EQ(c.id, i);
    const Eigen::Vector3d p = c.camera(CameraRole::kReference).extrinsics.translation_m;
    EXPECT_NEAR(std::atan2(p.x(), p.z()), std::remainder(30.0 * i * kDeg, 2 * std::numbers::pi),
                1e-9);
    EXPECT_NEAR(std::hypot(p.x(), p.z()), 2.0, 1e-9);  // inside the 4 x 4 m frame
    EXPECT_GE(p.y(), 1.2 - 1e-9);
    EXPECT_LE(p.y(), 2.2 + 1e-9);
  }
}

TEST(StudioRig, EveryCameraSeesTheWorkspaceCentreAndThePerformer) {
  const ti::core::Rig rig = make_studio_rig();
  for (const auto& c : rig.clusters)
    for (const auto& cam : c.cameras) {
      for (const Eigen::Vector3d& p :
           {kWorkspaceCentre, Eigen::Vector3d(0, 1.6, 0), Eigen::Vector3d(0, 0.9, 0)}) {
        const auto px = cam.project(p);
        ASSERT_TRUE(px) << "cluster " << c.id;
        EXPECT_TRUE(cam.in_image(*px)) << "cluster " << c.id << " pixel " << px->transpose();
      }
      // The optical axis points at the workspace (within 15 degrees of its centre).
      const Eigen::Vector3d axis = cam.extrinsics.rotation.col(2);
      EXPECT_LT(angle_between(axis, kWorkspaceCentre - cam.extrinsics.translation_m), 15 * kDeg);
    }
}

TEST(StudioRig, LShapedTripletAndColourCameraAsDesigned) {
  const ti::core::Rig rig = make_studio_rig({.width = 640, .height = 480});
  for (const auto& c : rig.clusters) {
    const auto& ref = c.camera(CameraRole::kReference);
    const Eigen::Matrix3d r = ref.extrinsics.rotation;
    auto offset = [&](CameraRole role) {
      return Eigen::Vector3d(
          r.transpose() * (c.camera(role).extrinsics.translation_m - ref.extrinsics.translation_m));
    };
    // Second: 12 cm along the reference camera's x (right); third: 12 cm along y (down).
    const Eigen::Vector3d s = offset(CameraRole::kSecond), t = offset(CameraRole::kThird);
    const Eigen::Vector3d k = offset(CameraRole::kColour);
    EXPECT_NEAR(s.norm(), kHorizontalBaselineM, 1e-9);
    EXPECT_NEAR(t.norm(), kVerticalBaselineM, 1e-9);
    EXPECT_LT(angle_between(s, Eigen::Vector3d::UnitX()), 1 * kDeg);
    EXPECT_LT(angle_between(t, Eigen::Vector3d::UnitY()), 1 * kDeg);
    EXPECT_LT(angle_between(k, -Eigen::Vector3d::UnitX()), 1 * kDeg);
    EXPECT_NEAR(k.norm(), kColourOffsetM, 1e-9);
    for (const auto& cam : c.cameras) {
      // Nearly parallel optical axes (mounting errors of a few tenths of a degree), upright.
      EXPECT_LT(angle_between(cam.extrinsics.rotation.col(2), r.col(2)), 1 * kDeg);
      EXPECT_GT(cam.extrinsics.rotation.col(1).dot(-Eigen::Vector3d::UnitY()), 0.8);
      // 3.8 mm (low clusters) or 6 mm (high clusters) on a 4.8 mm wide sensor, 640 pixels.
      const double f_mm = cam.intrinsics.fx * 4.8 / 640;
      EXPECT_NEAR(f_mm, c.id % 2 ? 6.0 : 3.8, 0.05);
      EXPECT_LT(cam.distortion.k1, 0);  // mild barrel distortion
      EXPECT_GT(cam.distortion.k1, -0.2);
      EXPECT_EQ(cam.width, 640);
      EXPECT_EQ(cam.height, 480);
    }
  }
}

TEST(StudioRig, WrittenAndReadBackExactly) {
  const ti::core::Rig rig = make_studio_rig();
  EXPECT_EQ(ti::io::parse_rig(ti::io::rig_to_yaml(rig), "studio.yaml"), rig);
  const auto path = std::filesystem::temp_directory_path() / "ti-test-studio-rig.yaml";
  write_rig_atomically(rig, path);
  EXPECT_EQ(*load_rig_if_present(path), rig);
  std::filesystem::remove(path);
  EXPECT_FALSE(load_rig_if_present(path));
}

TEST(Skeleton, ForwardKinematicsKeepsJointsConnected) {
  const auto sk = performer_skeleton();
  ASSERT_EQ(sk.size(), 17);
  sk.validate();
  ti::core::Pose pose = ti::core::Pose::rest(sk);
  const auto rest = ti::core::forward_kinematics(sk, pose);
  for (const auto& t : rest)
    EXPECT_TRUE(t.isApprox(Eigen::Isometry3d::Identity()));
  pose.root_position_m += Eigen::Vector3d(0.3, -0.1, 0.2);
  for (auto& q : pose.local_rotations)
    q = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  const auto t = ti::core::forward_kinematics(sk, pose);
  for (int l = 1; l < sk.size(); ++l) {
    // The child's joint is where the parent carries it.
    const auto& link = sk.links[l];
    EXPECT_LT((t[l] * link.joint_rest_m - t[link.parent] * link.joint_rest_m).norm(), 1e-12);
  }
  EXPECT_LT((t[0] * sk.links[0].joint_rest_m - pose.root_position_m).norm(), 1e-12);
}

TEST(Body, ClosedOutwardAdultSizedAndFullyBound) {
  const BodyMesh& b = *shared_body();
  ASSERT_GT(b.triangles.size(), 20000u);
  std::map<std::pair<int, int>, int> edges;
  double volume = 0;
  for (const auto& t : b.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], c = t[(k + 1) % 3];
      edges[{std::min(a, c), std::max(a, c)}]++;
    }
    const Eigen::Vector3d p0 = b.rest_positions[t[0]].cast<double>();
    const Eigen::Vector3d p1 = b.rest_positions[t[1]].cast<double>();
    const Eigen::Vector3d p2 = b.rest_positions[t[2]].cast<double>();
    volume += p0.dot(p1.cross(p2)) / 6;
  }
  std::size_t open = 0;
  for (const auto& e : edges)
    open += e.second != 2;
  EXPECT_LT(double(open) / edges.size(), 1e-3) << open << " of " << edges.size();
  EXPECT_GT(volume, 0.06);  // positive: triangles face outwards; an adult in a tunic
  EXPECT_LT(volume, 0.12);
  float lo = 1e9, hi = -1e9;
  for (const auto& p : b.rest_positions) {
    lo = std::min(lo, p.y());
    hi = std::max(hi, p.y());
  }
  EXPECT_NEAR(lo, 0.0, 0.01);   // shoes on the floor
  EXPECT_NEAR(hi, 1.75, 0.04);  // top of the hair
  std::vector<int> used(17, 0);
  std::map<Material, int> materials;
  for (std::size_t v = 0; v < b.weights.size(); ++v) {
    float sum = 0;
    for (int i = 0; i < BodyMesh::kMaxInfluences; ++i) {
      sum += b.weights[v][i];
      if (b.weights[v][i] > 0.5f)
        used[b.weight_links[v][i]]++;
    }
    EXPECT_NEAR(sum, 1.0f, 1e-5f);
    materials[b.material[v]]++;
  }
  for (int l = 0; l < 17; ++l)
    EXPECT_GT(used[l], 20) << performer_skeleton().links[l].name;
  EXPECT_EQ(materials.size(), 6u);
}

TEST(TaiChi, SmoothPlantedTurningAndCrossing) {
  const auto sk = performer_skeleton();
  TaiChiMotion m(sk);
  const int hl = sk.find("hand_l"), hr = sk.find("hand_r"), al = sk.find("foot_l"),
            ar = sk.find("foot_r");
  std::vector<Eigen::Vector3d> prev;
  bool crossed = false;
  double turned = 0, last_yaw = 0;
  for (int f = 0; f <= 15 * 40; ++f) {
    const double t = f / 15.0;
    const auto pose = m.pose_at(t);
    const auto tf = ti::core::forward_kinematics(sk, pose);
    const auto j = ti::core::joint_positions(sk, tf);
    for (int l = 0; l < sk.size(); ++l)
      ASSERT_TRUE(j[l].allFinite());
    if (!prev.empty()) {
      for (int l = 0; l < sk.size(); ++l)
        EXPECT_LT((j[l] - prev[l]).norm(), 0.05) << sk.links[l].name << " at " << t;  // slow
    }
    prev = j;
    // Feet stay on the floor: ankles at their rest height.
    EXPECT_NEAR(j[al].y(), 0.08, 0.01) << t;
    EXPECT_NEAR(j[ar].y(), 0.08, 0.01) << t;
    // Hands in the pelvis frame: crossing = the left hand (+x side) passes to the right of
    // the right hand, in front of the torso.
    const Eigen::Vector3d l = tf[0].inverse() * j[hl], r = tf[0].inverse() * j[hr];
    if (l.x() < r.x() && l.z() > 0.1 && r.z() > 0.1)
      crossed = true;
    const Eigen::Vector3d fwd = tf[0].linear() * Eigen::Vector3d::UnitZ();
    const double yaw = std::atan2(fwd.x(), fwd.z());
    if (f > 0)
      turned += std::remainder(yaw - last_yaw, 2 * std::numbers::pi);
    last_yaw = yaw;
  }
  EXPECT_TRUE(crossed);
  EXPECT_GT(std::abs(turned), 2 * std::numbers::pi);  // at least one full turn in 40 s
}

TEST(Performer, NonRigidMotionThatLinksCannotExplain) {
  const Performer p = tai_chi_performer();
  const BodyMesh& b = p.body();
  double hem_residual = 0, chest_range_lo = 1e9, chest_range_hi = -1e9;
  std::size_t chest_vertex = 0;
  for (std::size_t v = 0; v < b.breath.size(); ++v)
    if (b.breath[v] > b.breath[chest_vertex])
      chest_vertex = v;
  ASSERT_GT(b.breath[chest_vertex], 0.5f);
  for (int f = 0; f < 60; ++f) {
    const PosedBody posed = p.pose(10.0 + f / 15.0);
    // Hem vertices versus the best rigid explanation by their own links (the skinning transforms
    // without the lag): the lag and the ripple move them by more than a centimetre.
    for (std::size_t v = 0; v < b.hem.size(); ++v) {
      if (b.hem[v] < 0.9f)
        continue;
      Eigen::Vector3d rigid = Eigen::Vector3d::Zero();
      for (int i = 0; i < BodyMesh::kMaxInfluences; ++i)
        rigid += b.weights[v][i] *
                 (posed.link_transforms[b.weight_links[v][i]] * b.rest_positions[v].cast<double>());
      hem_residual = std::max(hem_residual, (rigid - posed.positions[v].cast<double>()).norm());
    }
    // Breathing: the chest vertex, in its link's frame, moves.
    const int link = b.weight_links[chest_vertex][0];
    const double d =
        (posed.link_transforms[link].inverse() * posed.positions[chest_vertex].cast<double>() -
         b.rest_positions[chest_vertex].cast<double>())
            .dot(b.rest_normals[chest_vertex].cast<double>());
    chest_range_lo = std::min(chest_range_lo, d);
    chest_range_hi = std::max(chest_range_hi, d);
  }
  EXPECT_GT(hem_residual, 0.01);
  EXPECT_GT(chest_range_hi - chest_range_lo, 0.006);
}

namespace {

// Möller-Trumbore: distance along the ray to the triangle, or infinity.
double ray_triangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-15)
    return INFINITY;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) / det;
  if (u < 0 || u > 1)
    return INFINITY;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0 || u + v > 1)
    return INFINITY;
  const double t = e2.dot(q) / det;
  return t > 0 ? t : INFINITY;
}

}  // namespace

TEST(Renderer, TrueDepthIsTheFirstSurfaceAlongEachPixelRay) {
  const Performer p = tai_chi_performer();
  const ti::core::Rig rig = make_studio_rig();
  for (int cluster : {0, 5}) {
    ClusterRenderer r(rig.clusters[cluster], Lighting::studio(), 7);
    const PosedBody posed = p.pose(9.5);
    const LitBody lit = light_body(p.body(), posed, Lighting::studio());
    const ClusterImages im = r.render(p.body(), posed, lit, 1, true);
    const ti::core::Camera& cam = rig.clusters[cluster].camera(CameraRole::kReference);
    int checked = 0, agree = 0, background_ok = 0, background = 0;
    for (int y = 3; y < cam.height; y += 7)
      for (int x = 5; x < cam.width; x += 7) {
        // Independent ray cast against every posed triangle.
        const Eigen::Vector3d o = cam.extrinsics.translation_m;
        const Eigen::Vector3d far = cam.unproject(Eigen::Vector2d(x, y), 1.0);
        const Eigen::Vector3d d = (far - o).normalized();
        double best = INFINITY;
        for (const auto& t : p.body().triangles)
          best = std::min(best, ray_triangle(o, d, posed.positions[t[0]].cast<double>(),
                                             posed.positions[t[1]].cast<double>(),
                                             posed.positions[t[2]].cast<double>()));
        const std::uint16_t mm = im.true_depth_mm.at<std::uint16_t>(y, x);
        if (std::isinf(best)) {
          ++background;
          background_ok += mm == 0;
          continue;
        }
        const double z_mm = 1000 * (cam.world_to_camera(o + best * d)).z();
        ++checked;
        agree += mm != 0 && std::abs(mm - z_mm) < 3.0;
      }
    ASSERT_GT(checked, 100) << "cluster " << cluster;
    // Silhouette pixels may go either way (edges are straight between projected vertices).
    EXPECT_GT(double(agree) / checked, 0.95) << "cluster " << cluster;
    EXPECT_GT(double(background_ok) / background, 0.99) << "cluster " << cluster;
  }
}

TEST(Renderer, ImagesAgreeWithTheTrueDepth) {
  // Photo-consistency: reference pixels on the performer, moved to the second and third cameras
  // through the true depth, find the same grey level there (the surfaces are Lambertian); with
  // a wrong depth they do not.
  const Performer p = tai_chi_performer();
  const ti::core::Rig rig = make_studio_rig();
  ClusterRenderer r(rig.clusters[2], Lighting::studio(), 0, NoiseOptions{.enabled = false});
  const PosedBody posed = p.pose(14.0);
  const LitBody lit = light_body(p.body(), posed, Lighting::studio());
  const ClusterImages im = r.render(p.body(), posed, lit, 0, true);
  const auto& ref = rig.clusters[2].camera(CameraRole::kReference);
  for (CameraRole other : {CameraRole::kSecond, CameraRole::kThird}) {
    const auto& cam = rig.clusters[2].camera(other);
    const cv::Mat& img = im.gray[static_cast<int>(other)];
    auto median_error = [&](double depth_offset_m) {
      std::vector<double> err;
      for (int y = 0; y < ref.height; ++y)
        for (int x = 0; x < ref.width; ++x) {
          const std::uint16_t mm = im.true_depth_mm.at<std::uint16_t>(y, x);
          if (!mm)
            continue;
          const auto q =
              cam.project(ref.unproject(Eigen::Vector2d(x, y), mm / 1000.0 + depth_offset_m));
          if (!q || !cam.in_image(*q))
            continue;
          const int qx = int(std::lround(q->x())), qy = int(std::lround(q->y()));
          // Gains differ per camera (1.0 / 1.04 / 0.97): compare after undoing them.
          const double gain = other == CameraRole::kSecond ? 1.04 : 0.97;
          err.push_back(
              std::abs(img.at<std::uint8_t>(qy, qx) / gain - im.gray[0].at<std::uint8_t>(y, x)));
        }
      std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
      return err[err.size() / 2];
    };
    // 25 cm is about two pixels of disparity at 2.3 m.
    const double right = median_error(0), wrong = median_error(0.25);
    EXPECT_LT(right, 4.0);
    EXPECT_GT(wrong, 2 * right + 3);
  }
}

TEST(Studio, DeterministicSamePoseForEveryClusterAndSeededNoise) {
  const ti::core::Rig rig = make_studio_rig();
  StudioSettings a;
  a.cluster = 3;
  a.seed = 42;
  Studio s1(a, rig), s2(a, rig);
  const StudioFrame f1 = s1.render(2.0, 2000000000, StudioOutput::kCluster, true);
  const StudioFrame f2 = s2.render(2.0, 2000000000, StudioOutput::kCluster, true);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(cv::norm(f1.images.gray[i], f2.images.gray[i], cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(f1.images.colour, f2.images.colour, cv::NORM_INF), 0);
  EXPECT_EQ(cv::norm(f1.images.true_depth_mm, f2.images.true_depth_mm, cv::NORM_INF), 0);
  // Another seed: other noise, same scene.
  StudioSettings b = a;
  b.seed = 43;
  Studio s3(b, rig);
  const StudioFrame f3 = s3.render(2.0, 2000000000, StudioOutput::kCluster, true);
  EXPECT_GT(cv::norm(f1.images.gray[0], f3.images.gray[0], cv::NORM_L1), 0);
  EXPECT_LT(cv::norm(f1.images.gray[0], f3.images.gray[0], cv::NORM_L1) / f1.images.gray[0].total(),
            5.0);
  EXPECT_EQ(cv::norm(f1.images.true_depth_mm, f3.images.true_depth_mm, cv::NORM_INF), 0);
  // Another cluster: the same pose at the same time.
  StudioSettings c = a;
  c.cluster = 8;
  Studio s4(c, rig);
  const StudioFrame f4 = s4.render(2.0, 2000000000, StudioOutput::kRgbd);
  for (int l = 0; l < 17; ++l)
    EXPECT_EQ(f4.posed.joint_positions_m[l], f1.posed.joint_positions_m[l]);
  EXPECT_GT(f4.truth.valid_pixels(), 3000);
}

TEST(Studio, RefusesAClusterThatIsNotInTheRig) {
  StudioSettings s;
  s.cluster = 12;
  try {
    Studio studio(s, make_studio_rig());
    FAIL() << "accepted";
  } catch (const ti::core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cluster 12 is not in the rig"), std::string::npos)
        << e.what();
  }
}

TEST(Rasterizer, DoesNotProjectBeyondWhereTheLensModelFoldsBack) {
  ti::core::Camera cam;
  cam.width = 320;
  cam.height = 240;
  cam.intrinsics = {250, 250, 159.5, 119.5};
  cam.distortion.k1 = -0.3;  // r_d = r (1 - 0.3 r^2) peaks at r = 1.054
  const Projector p(cam);
  Projected out;
  const std::vector<Eigen::Vector3f> points = {
      {0.5f, 0, 1}, {1.0f, 0, 1}, {1.2f, 0, 1}, {0, 0, -1}};
  p.project(points, out);
  EXPECT_GT(out.inv_z[0], 0);
  EXPECT_GT(out.inv_z[1], 0);
  EXPECT_EQ(out.inv_z[2], 0);  // would land at r_d = 0.68, inside the image, as a ghost
  EXPECT_EQ(out.inv_z[3], 0);  // behind the camera
  // Projected points agree with the camera model.
  EXPECT_NEAR(out.u[0], cam.project(Eigen::Vector3d(0.5, 0, 1))->x(), 1e-3);
}

// Samples of the true surface (studio/surface_samples.h, core/mesh_samples.h): the same seed
// gives the same points; blended vertex colours are rounded and clamped; the samples lie on the
// mesh; malformed input is an error.
TEST(SurfaceSamples, SeededAlbedoSamplesOnTheMesh) {
  const Performer p = tai_chi_performer();
  const PosedBody posed = p.pose(3.0);
  const ti::core::PointCloud albedo = sample_surface(p.body(), posed, 5000, 7);
  ASSERT_EQ(albedo.size(), 5000u);
  EXPECT_EQ(sample_surface(p.body(), posed, 5000, 7).xyz()[123], albedo.xyz()[123]);
  EXPECT_NE(sample_surface(p.body(), posed, 5000, 8).xyz()[123], albedo.xyz()[123]);
  // Within the posed body's bounding box, and not all one colour.
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& v : posed.positions)
    box.extend(v);
  for (std::size_t i = 0; i < albedo.size(); i += 50)
    EXPECT_TRUE(box.contains(albedo.position(i)));
  EXPECT_NE(albedo.colour(0).r + albedo.colour(0).g, albedo.colour(500).r + albedo.colour(500).g);
  // Uniform vertex colours beyond 0..255: every point that colour, rounded and clamped.
  const std::vector<std::array<float, 3>> flat(posed.positions.size(), {100.4f, 300.0f, -5.0f});
  const ti::core::PointCloud lit =
      ti::core::sample_mesh(posed.positions, p.body().triangles, flat, 1000, 7);
  for (std::size_t i = 0; i < lit.size(); ++i) {
    EXPECT_EQ(lit.colour(i).r, 100);
    EXPECT_EQ(lit.colour(i).g, 255);
    EXPECT_EQ(lit.colour(i).b, 0);
  }
  EXPECT_THROW(ti::core::sample_mesh(posed.positions, p.body().triangles,
                                     std::vector<std::array<float, 3>>(10), 100, 7),
               ti::core::Error);
  std::vector<std::array<int, 3>> broken = p.body().triangles;
  broken[5][2] = -1;
  EXPECT_THROW(ti::core::sample_mesh(posed.positions, broken, flat, 100, 7), ti::core::Error);
  PosedBody short_body = posed;
  short_body.positions.resize(5);
  EXPECT_THROW(sample_surface(p.body(), short_body, 100, 7), ti::core::Error);
}
