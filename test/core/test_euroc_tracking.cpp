// Real stereo through the mapping with its default parameters: EuRoC V1_01's first 95 frames (the raw,
// distorted VI-Sensor pair, rectified from its calibration; the vehicle stands on the floor, its rotors
// spinning up), through the SAD matcher and KinFu LS. Every frame must be tracked, the track must follow the
// left image's own motion and stay near its first pose, and the model's floor, levelled by the accelerometer
// (the IMU gives no orientation), must be flat.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "stereo_terrain_mapping/core/common/gravity_levelling.h"
#include "stereo_terrain_mapping/core/fusion/kinfu_large_scale.h"
#include "stereo_terrain_mapping/core/stereo/disparity_filters.h"
#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"
#include "stereo_terrain_mapping/core/stereo/kalibr_dataset.h"
#include "stereo_terrain_mapping/core/stereo/stereo_pipeline.h"
#include "stereo_terrain_mapping/core/stereo/stereo_rectifier.h"

extern std::string g_data_dir;

namespace stm {
namespace {

TEST(AslDataset, ReadsTheCalibrationAndPairsTheFrames) {
  const AslStereoSequence seq = loadAslStereo(g_data_dir + "/euroc_V1_01_micro/mav0");
  EXPECT_EQ(seq.stamps_ns.size(), 95u);
  EXPECT_EQ(seq.left.size, cv::Size(752, 480));
  EXPECT_NEAR(seq.left.K(0, 0), 458.654, 1e-9);
  ASSERT_EQ(seq.left.distortion.size(), 4u);
  EXPECT_GT(seq.imu.size(), 95u * 9);  // 200 Hz against 20 Hz
  const RectifiedPair pair = rectifyAslPair(seq.left, seq.right);
  EXPECT_NEAR(pair.baseline_m, 0.1101, 0.0005);  // the dataset's README
  EXPECT_GT(pair.left.P(0, 0), 300.0);
}

TEST(AslDataset, MalformedFilesNameTheFileAndKey) {
  EXPECT_THROW(loadAslStereo("/nonexistent"), std::runtime_error);
  try {
    loadAslStereo("/nonexistent");
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cam0/sensor.yaml"), std::string::npos) << e.what();
  }
}

TEST(AslDataset, BaseLinkIsRep103ForwardAndUp) {
  // EuRoC's body frame has x about up and the cameras looking along z: base_link's z is up as the
  // accelerometer measures it at rest (22 deg off the body's x on V1_01), its x the left camera's optical
  // axis made horizontal.
  const AslStereoSequence seq = loadAslStereo(g_data_dir + "/euroc_V1_01_micro/mav0");
  const Eigen::Isometry3d T_base_body = baseFromBody(seq);
  EXPECT_NEAR(T_base_body.linear().determinant(), 1.0, 1e-12);
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  int n = 0;
  for (const AslImu& s : seq.imu)
    if (s.t_ns <= seq.imu.front().t_ns + 500000000) f += s.linear_acceleration, ++n;
  const Eigen::Vector3d up_base = (T_base_body * seq.T_body_imu).linear() * (f / n).normalized();
  EXPECT_LT((up_base - Eigen::Vector3d::UnitZ()).norm(), 1e-9) << "z is the measured up";
  EXPECT_GT(T_base_body.linear().row(2).dot(Eigen::Vector3d::UnitX()), std::cos(30.0 * M_PI / 180.0))
      << "up is near the body's x";
  const Eigen::Vector3d optical_axis = (T_base_body * seq.left.T_body_sensor).linear().col(2);
  EXPECT_NEAR(optical_axis.y(), 0.0, 1e-12) << "the left camera looks along base_link's x";
  EXPECT_GT(optical_axis.x(), 0.5);
  EXPECT_LT(optical_axis.z(), 0.0) << "and down at the floor";
}

// A temporary folder, removed with what it holds.
struct TempDir {
  std::string path;
  TempDir() {
    char name[] = "/tmp/stm_kalibr_XXXXXX";
    path = mkdtemp(name);
  }
  ~TempDir() { std::system(("rm -rf '" + path + "'").c_str()); }
};

std::string row4(const Eigen::Matrix4d& M, int r) {
  char b[160];
  std::snprintf(b, sizeof b, "  - [%.17g, %.17g, %.17g, %.17g]\n", M(r, 0), M(r, 1), M(r, 2), M(r, 3));
  return b;
}

// Kalibr's camchain-imucam.yaml for one of the pair's cameras, from an AslCamera.
std::string kalibrCamera(const std::string& name, const AslCamera& c, const Eigen::Isometry3d* T_cn_cnm1) {
  std::string y = name + ":\n  T_cam_imu:\n";
  const Eigen::Matrix4d T_cam_imu = c.T_body_sensor.inverse().matrix();
  for (int r = 0; r < 4; ++r) y += row4(T_cam_imu, r);
  if (T_cn_cnm1) {
    y += "  T_cn_cnm1:\n";
    for (int r = 0; r < 4; ++r) y += row4(T_cn_cnm1->matrix(), r);
  }
  char b[400];
  std::snprintf(b, sizeof b,
                "  camera_model: pinhole\n  distortion_coeffs: [%.17g, %.17g, %.17g, %.17g]\n  distortion_model: radtan\n"
                "  intrinsics: [%.17g, %.17g, %.17g, %.17g]\n  resolution: [%d, %d]\n  rostopic: /%s/image_raw\n",
                c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3], c.K(0, 0), c.K(1, 1), c.K(0, 2),
                c.K(1, 2), c.size.width, c.size.height, name.c_str());
  return y + b;
}

TEST(KalibrDataset, ReadsTheSamePairAsTheEurocFolder) {
  // EuRoC V1_01's calibration written as Kalibr writes it, its first five pairs as Kalibr's image folders
  // (files named by their stamp; the right camera's stamped 0.3 ms later, as unsynchronised drivers do):
  // the same cameras, the same rectification, the same pairs and the same IMU.
  const std::string mav0 = g_data_dir + "/euroc_V1_01_micro/mav0";
  const AslStereoSequence euroc = loadAslStereo(mav0);
  TempDir dir;
  const Eigen::Isometry3d T_cn_cnm1 = euroc.right.T_body_sensor.inverse() * euroc.left.T_body_sensor;
  std::ofstream(dir.path + "/camchain-imucam.yaml")
      << kalibrCamera("cam0", euroc.left, nullptr) << kalibrCamera("cam1", euroc.right, &T_cn_cnm1);
  ASSERT_EQ(system(("mkdir -p '" + dir.path + "/cam0' '" + dir.path + "/cam1'").c_str()), 0);
  for (int k = 0; k < 5; ++k) {
    const std::string stamp = std::to_string(euroc.stamps_ns[k]), late = std::to_string(euroc.stamps_ns[k] + 300000);
    ASSERT_EQ(symlink(euroc.left_files[k].c_str(), (dir.path + "/cam0/" + stamp + ".png").c_str()), 0);
    ASSERT_EQ(symlink(euroc.right_files[k].c_str(), (dir.path + "/cam1/" + late + ".png").c_str()), 0);
  }
  KalibrSources src;
  src.camchain_yaml = dir.path + "/camchain-imucam.yaml";
  src.left_dir = dir.path + "/cam0";
  src.right_dir = dir.path + "/cam1";
  src.imu_csv = mav0 + "/imu0/data.csv";
  const AslStereoSequence kalibr = loadKalibrStereo(src);
  ASSERT_EQ(kalibr.stamps_ns.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(kalibr.stamps_ns[k], euroc.stamps_ns[k]);
  EXPECT_EQ(kalibr.imu.size(), euroc.imu.size());
  const RectifiedPair a = rectifyAslPair(euroc.left, euroc.right), b = rectifyAslPair(kalibr.left, kalibr.right);
  EXPECT_NEAR(a.baseline_m, b.baseline_m, 1e-9);
  for (int i = 0; i < 12; ++i) {
    EXPECT_NEAR(a.left.P.val[i], b.left.P.val[i], 1e-6);
    EXPECT_NEAR(a.right.P.val[i], b.right.P.val[i], 1e-6);
  }
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(a.left.R.val[i], b.left.R.val[i], 1e-9);
  EXPECT_LT((a.T_body_rectleft.matrix() - b.T_body_rectleft.matrix()).norm(), 1e-9);
  EXPECT_LT((baseFromBody(euroc).matrix() - baseFromBody(kalibr).matrix()).norm(), 1e-9);

  // What Kalibr can write and the converter cannot use is refused by name.
  auto error = [&](const std::string& yaml) {
    std::ofstream(dir.path + "/bad.yaml") << yaml;
    KalibrSources bad = src;
    bad.camchain_yaml = dir.path + "/bad.yaml";
    try {
      loadKalibrStereo(bad);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(kalibrCamera("cam0", euroc.left, nullptr) + kalibrCamera("cam1", euroc.right, nullptr)).find("cam1.T_cn_cnm1"),
            std::string::npos);
  std::string fov = kalibrCamera("cam0", euroc.left, nullptr) + kalibrCamera("cam1", euroc.right, &T_cn_cnm1);
  fov.replace(fov.find("radtan"), 6, "fov");  // Kalibr's FOV model: not read
  EXPECT_NE(error(fov).find("cam0.distortion_model"), std::string::npos) << error(fov);
  std::string short_fisheye = kalibrCamera("cam0", euroc.left, nullptr) + kalibrCamera("cam1", euroc.right, &T_cn_cnm1);
  short_fisheye.replace(short_fisheye.find("radtan"), 6, "equidistant");
  short_fisheye.replace(short_fisheye.find("distortion_coeffs: ["), 20, "distortion_coeffs: [0.01, ");  // 5 numbers
  EXPECT_NE(error(short_fisheye).find("cam0.distortion_coeffs"), std::string::npos) << error(short_fisheye);
  EXPECT_NE(error("cam0: [1, 2").find("bad.yaml"), std::string::npos);
}

TEST(KalibrDataset, AFisheyePairIsRectifiedWithTheEquidistantModel) {
  // A fisheye pair as Kalibr calibrates one (pinhole-equidistant; TUM-VI's cameras: 512x512, f 190 px,
  // k1..k4 of a few thousandths), 10 cm apart and turned 2 deg against each other. Points seen by both
  // raw cameras (projected with the equidistant model) must land on the same row of the rectified pair
  // with the disparity f b / z: what the stereo matcher needs. The radial-tangential model applied to the
  // same coefficients, as camera_info's plumb_bob would read them, is pixels off.
  TempDir dir;
  AslCamera cam;
  cam.size = cv::Size(512, 512);
  cam.K = cv::Matx33d(190.98, 0, 254.93, 0, 190.97, 256.90, 0, 0, 1);
  cam.distortion = {0.00348, 0.000715, -0.00205, 0.000203};
  Eigen::Isometry3d T_cn_cnm1 = Eigen::Isometry3d::Identity();  // points from cam0 into cam1
  T_cn_cnm1.linear() = Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  T_cn_cnm1.translation() = Eigen::Vector3d(-0.10, 0.002, 0.001);
  AslCamera right = cam;
  right.T_body_sensor = T_cn_cnm1.inverse();
  auto equidistant = [](std::string y) {
    y.replace(y.find("radtan"), 6, "equidistant");
    return y;
  };
  std::ofstream(dir.path + "/camchain.yaml")
      << equidistant(kalibrCamera("cam0", cam, nullptr)) + equidistant(kalibrCamera("cam1", right, &T_cn_cnm1));
  ASSERT_EQ(system(("mkdir -p '" + dir.path + "/l' '" + dir.path + "/r'").c_str()), 0);
  std::ofstream(dir.path + "/l/1000.png") << "x";
  std::ofstream(dir.path + "/r/1000.png") << "x";
  KalibrSources src;
  src.camchain_yaml = dir.path + "/camchain.yaml";
  src.left_dir = dir.path + "/l";
  src.right_dir = dir.path + "/r";
  const AslStereoSequence seq = loadKalibrStereo(src);
  ASSERT_EQ(seq.left.model, LensModel::kEquidistant);
  ASSERT_EQ(seq.right.model, LensModel::kEquidistant);
  const RectifiedPair pair = rectifyAslPair(seq.left, seq.right);
  EXPECT_EQ(pair.left.model, LensModel::kEquidistant);
  ASSERT_EQ(pair.left.D.total(), 4u);
  EXPECT_NEAR(pair.baseline_m, 0.1002, 0.0005);
  const double f = pair.left.P(0, 0);
  std::vector<cv::Point3d> points;  // in the raw left camera, 1-4 m out, up to 50 deg off its axis
  for (double z : {1.0, 2.0, 4.0})
    for (double a = -0.8; a <= 0.81; a += 0.4)
      for (double b = -0.8; b <= 0.81; b += 0.4) points.emplace_back(a * z, b * z, z);
  cv::Mat R_rl, t_rl;
  cv::eigen2cv(Eigen::Matrix3d(T_cn_cnm1.linear()), R_rl);
  cv::eigen2cv(Eigen::Vector3d(T_cn_cnm1.translation()), t_rl);
  cv::Mat rvec_rl;
  cv::Rodrigues(R_rl, rvec_rl);
  std::vector<cv::Point2d> raw_l, raw_r, rect_l, rect_r, wrong_l;
  cv::fisheye::projectPoints(points, raw_l, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), seq.left.K, seq.left.distortion);
  cv::fisheye::projectPoints(points, raw_r, cv::Vec3d(rvec_rl), cv::Vec3d(t_rl), seq.right.K, seq.right.distortion);
  cv::fisheye::undistortPoints(raw_l, rect_l, pair.left.K, pair.left.D, pair.left.R, pair.left.P);
  cv::fisheye::undistortPoints(raw_r, rect_r, pair.right.K, pair.right.D, pair.right.R, pair.right.P);
  cv::undistortPoints(raw_l, wrong_l, pair.left.K, pair.left.D, pair.left.R, pair.left.P);
  const Eigen::Matrix3d R1 = [&] {
    Eigen::Matrix3d m;
    for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = pair.left.R.val[i];
    return m;
  }();
  double worst_row = 0.0, worst_disparity = 0.0, wrong = 0.0;
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p_rect = R1 * Eigen::Vector3d(points[i].x, points[i].y, points[i].z);
    worst_row = std::max(worst_row, std::fabs(rect_l[i].y - rect_r[i].y));
    worst_disparity = std::max(worst_disparity, std::fabs((rect_l[i].x - rect_r[i].x) - f * pair.baseline_m / p_rect.z()));
    const double u = pair.left.P(0, 0) * p_rect.x() / p_rect.z() + pair.left.P(0, 2);
    const double v = pair.left.P(1, 1) * p_rect.y() / p_rect.z() + pair.left.P(1, 2);
    wrong = std::max(wrong, std::hypot(wrong_l[i].x - u, wrong_l[i].y - v));
  }
  EXPECT_LT(worst_row, 0.01) << "rows of the rectified pair";
  EXPECT_LT(worst_disparity, 0.01) << "disparity against f b / z";
  EXPECT_GT(wrong, 5.0) << "the radial-tangential model on an equidistant lens";
}

// EuRoC's ground truth (state_groundtruth_estimate0/data.csv, which shared/data's stretch leaves out), written
// for a known motion of the tracked sensor: a turn about the world's z at 0.5 rad/s while moving along x at
// 0.2 m/s, sampled at 200 Hz with a 40 ms dropout, its rows out of order, with a T_BS that is not the
// identity. The loader must give the body's poses (T_RS T_BS^-1) in time order, and interpolatePose the
// motion between samples, refusing times outside the track and across the dropout.
TEST(AslDataset, ReadsTheGroundTruthAsBodyPoses) {
  const std::string mav0 = g_data_dir + "/euroc_V1_01_micro/mav0";
  TempDir dir;
  for (const char* sub : {"cam0", "cam1", "imu0"})
    ASSERT_EQ(symlink((mav0 + "/" + sub).c_str(), (dir.path + "/" + sub).c_str()), 0);
  const std::string gt_dir = dir.path + "/state_groundtruth_estimate0";
  ASSERT_EQ(system(("mkdir -p '" + gt_dir + "'").c_str()), 0);
  Eigen::Isometry3d T_BS = Eigen::Isometry3d::Identity();
  T_BS.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  T_BS.translation() = Eigen::Vector3d(0.1, -0.05, 0.02);
  std::string yaml = "%YAML:1.0\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int i = 0; i < 16; ++i) yaml += std::to_string(T_BS.matrix()(i / 4, i % 4)) + (i < 15 ? ", " : "]\n");
  std::ofstream(gt_dir + "/sensor.yaml") << yaml;
  const int64_t t0 = 1403715273262142976LL, step = 5000000LL;  // 200 Hz
  auto sensorPose = [&](int64_t t_ns) {
    const double s = (t_ns - t0) * 1e-9;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.5 * s, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(1.0 + 0.2 * s, 2.0, 0.9);
    return T;
  };
  std::vector<int64_t> rows;
  for (int i = 0; i < 200; ++i)
    if (i < 100 || i >= 108) rows.push_back(t0 + i * step);  // 40 ms without samples after 0.5 s
  std::swap(rows[10], rows[11]);
  {
    std::ofstream csv(gt_dir + "/data.csv");
    csv << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x "
           "[m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z "
           "[rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    csv.precision(12);
    for (int64_t t : rows) {
      const Eigen::Isometry3d T = sensorPose(t);
      const Eigen::Quaterniond q(T.linear());
      csv << t << ',' << T.translation().x() << ',' << T.translation().y() << ',' << T.translation().z() << ',' << q.w()
          << ',' << q.x() << ',' << q.y() << ',' << q.z() << ",0.2,0,0,0,0,0,0,0,0\n";
    }
  }
  const AslStereoSequence seq = loadAslStereo(dir.path);
  ASSERT_EQ(seq.ground_truth.size(), rows.size());
  for (size_t i = 1; i < seq.ground_truth.size(); ++i) ASSERT_LT(seq.ground_truth[i - 1].t, seq.ground_truth[i].t);
  EXPECT_NEAR(seq.ground_truth.front().t, t0 * 1e-9, 1e-6);
  const Eigen::Isometry3d body_50 = sensorPose(t0 + 50 * step) * T_BS.inverse();
  EXPECT_LT((seq.ground_truth[50].pose.matrix() - body_50.matrix()).norm(), 1e-9);
  // Halfway between two samples, at 0.2525 s: the sensor's own pose there, as the motion is a screw.
  const int64_t t_mid = t0 + 50 * step + step / 2;
  Eigen::Isometry3d T;
  ASSERT_TRUE(interpolatePose(seq.ground_truth, t_mid * 1e-9, 0.01, &T));
  const Eigen::Isometry3d expected = sensorPose(t_mid) * T_BS.inverse();
  EXPECT_LT((T.translation() - expected.translation()).norm(), 1e-3 * 0.2 * 0.005) << "the chord's error, not more";
  EXPECT_LT(Eigen::AngleAxisd(T.linear().transpose() * expected.linear()).angle(), 1e-9);
  // Not before the first sample, after the last, or inside the dropout with a 10 ms limit (with 50 ms, yes).
  EXPECT_FALSE(interpolatePose(seq.ground_truth, (t0 - step) * 1e-9, 0.01, &T));
  EXPECT_FALSE(interpolatePose(seq.ground_truth, (t0 + 200 * step) * 1e-9, 0.01, &T));
  EXPECT_FALSE(interpolatePose(seq.ground_truth, (t0 + 103 * step) * 1e-9, 0.01, &T));
  EXPECT_TRUE(interpolatePose(seq.ground_truth, (t0 + 103 * step) * 1e-9, 0.05, &T));
  EXPECT_FALSE(interpolatePose({}, t0 * 1e-9, 0.01, &T));
  // A malformed row and a quaternion of zero length are named.
  auto writeRow = [&](const std::string& row) {  // after a header and a valid row: the row is line 3
    std::ofstream(gt_dir + "/data.csv") << "#header\n" << t0 << ",1,2,3,1,0,0,0\n" << row << "\n";
  };
  auto error = [&](const std::string& row) {
    writeRow(row);
    try {
      loadAslStereo(dir.path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(std::to_string(t0 + step) + ",1,2,x,1,0,0,0").find("data.csv: line 3, column 4"), std::string::npos)
      << error(std::to_string(t0 + step) + ",1,2,x,1,0,0,0");
  EXPECT_NE(error(std::to_string(t0 + step) + ",1,2,3").find("line 3: needs 8 columns"), std::string::npos);
  // A cell is a number only as a whole ("3abc" is not 3, nor is a stamp "14e17" 14).
  EXPECT_NE(error(std::to_string(t0 + step) + ",1,2,3abc,1,0,0,0").find("line 3, column 4"), std::string::npos);
  EXPECT_NE(error("14e17,1,2,3,1,0,0,0").find("line 3, column 1"), std::string::npos);
  EXPECT_EQ(error(std::to_string(t0 + step) + ", 1 ,2,3,1,0,0,0 "), "no error") << "spaces around a number";
  EXPECT_NE(error(std::to_string(t0 + step) + ",1,2,3,0,0,0,0").find("line 3: not a pose"), std::string::npos);
  // Fuzzed rows (a valid one with bytes replaced, inserted or cut; fixed seed): each is read or refused with
  // an error naming the file and line, never anything else (and clean under ASan: scripts/sanitize.sh).
  std::mt19937 rng(24);
  const std::string valid = std::to_string(t0 + step) + ",0.8787,2.1423,0.9472,-0.0606,0.8284,0.0591,0.5537,0,0,0";
  const std::string alphabet = "0123456789,.-+eE naNinf\t#\r\x01\xff";
  int refused = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string row = valid;
    for (int edits = 1 + static_cast<int>(rng() % 4); edits > 0; --edits) {
      const size_t at = rng() % (row.size() + 1);
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0:
          if (at < row.size()) row[at] = c;
          break;
        case 1:
          row.insert(row.begin() + static_cast<std::ptrdiff_t>(at), c);
          break;
        default:
          row.resize(at);
      }
    }
    writeRow(row);
    std::string e = "no error";
    try {
      readAslGroundTruthCsv(gt_dir + "/data.csv", T_BS);  // the reader alone: loadAslStereo reads 29k IMU rows
    } catch (const std::runtime_error& ex) {
      e = ex.what();
    }
    if (e == "no error") continue;
    ++refused;
    EXPECT_NE(e.find(gt_dir + "/data.csv: line"), std::string::npos) << "row '" << row << "': " << e;
  }
  EXPECT_GT(refused, 100) << "the fuzzing hardly changed the row";
}

// V1_01's pair rectified as the stereo nodelet does, and the mapping's defaults with the depth noise the
// nodelet derives (1/4 px over this pair's f b).
struct EurocRig {
  EurocRig() : seq(loadAslStereo(g_data_dir + "/euroc_V1_01_micro/mav0")), pair(rectifyAslPair(seq.left, seq.right)) {
    ok = rectifier.setCalibration(pair.left, pair.right);
    cam.width = pair.left.size.width;
    cam.height = pair.left.size.height;
    cam.fx = pair.left.P(0, 0);
    cam.fy = pair.left.P(1, 1);
    cam.cx = pair.left.P(0, 2);
    cam.cy = pair.left.P(1, 2);
    config.depth_noise_k = 0.25 / (cam.fx * pair.baseline_m);
  }
  // One frame through stereo and mapping; left_rect and depth keep what it made.
  FusionFrameResult step(const cv::Mat& left, const cv::Mat& right, int64_t stamp_ns, StereoPipeline* stereo,
                         KinfuLargeScale* kinfu) {
    rectifier.rectify(left, right, left_rect, right_rect);
    stereo->process(left_rect, right_rect, disparity);
    disparityToDepth(disparity, cam.fx, pair.baseline_m, depth);
    MotionPrior prior;
    prior.stamp_s = stamp_ns * 1e-9;
    return kinfu->processFrame(depth, prior);
  }
  AslStereoSequence seq;
  RectifiedPair pair;
  StereoRectifier rectifier;
  bool ok = false;
  PinholeCamera cam;
  FusionConfig config;
  cv::Mat left_rect, right_rect, disparity, depth;
};

// A camera that does not move: V1_01's first pair fed again and again, 40 frames. With the same images each
// time the track should stay put. With the default sample grid it drifts 1.7 mm and 0.08 deg: ICP samples
// even pixels only, against the model ray cast at half resolution, and all of them round to model pixels
// on the same side (SampleGrid, depth_pyramid.h). With FusionConfig::icp_balanced_samples 0.4 mm and 0.01
// deg. With fresh sensor noise on each frame (1.3 grey levels, what V1_01's consecutive frames differ by in
// flat regions) the track jitters about the first pose by about a millimetre from frame to frame, most
// along the pair's weak direction (a yaw with a sideways shift, which changes the image little): at most
// 2.5-3.5 mm and 0.10-0.15 deg over 95 frames (frames 0, 30, 60 and 90 as the pair, two seeds each),
// 2.6-3.5 mm balanced; 2.8 mm and 0.10 deg in this test's 40 frames. So the 3 mm for a still camera is met
// in some runs and missed by half a millimetre in others. (Until 2026-12-25 this test added each frame's
// noise onto the pair itself, so the noise grew as a random walk, to 8 grey levels by frame 40: the depth
// lost 40 % of its pixels and the track moved 5.2 mm.)
TEST(EurocTracking, StillCameraOnOneRepeatedPair) {
  EurocRig rig;
  ASSERT_TRUE(rig.ok);
  const cv::Mat left = cv::imread(rig.seq.left_files[0], cv::IMREAD_GRAYSCALE);
  const cv::Mat right = cv::imread(rig.seq.right_files[0], cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(left.empty() || right.empty());
  struct Case {
    double sigma;
    bool balanced;
    double max_mm, max_deg;
  };
  for (const Case& c : {Case{0.0, false, 2.5, 0.12}, Case{0.0, true, 0.6, 0.03}, Case{1.3, false, 4.0, 0.16}}) {
    FusionConfig config = rig.config;
    config.icp_balanced_samples = c.balanced;
    StereoPipeline stereo;
    KinfuLargeScale kinfu(config, rig.cam);
    cv::RNG rng(7);
    int tracked = 0;
    double max_t = 0.0, max_r = 0.0;
    const int frames = 40;
    // This frame's noise on the pair as read (new images each frame, the pair itself untouched).
    auto noisy = [&rng, &c](const cv::Mat& image) {
      if (c.sigma <= 0.0) return image;
      cv::Mat noise(image.size(), CV_32F), sum, out;
      rng.fill(noise, cv::RNG::NORMAL, 0.0, c.sigma);
      image.convertTo(sum, CV_32F);
      cv::Mat(sum + noise).convertTo(out, CV_8U);
      return out;
    };
    int min_depth_px = std::numeric_limits<int>::max();
    for (int k = 0; k < frames; ++k) {
      const cv::Mat l = noisy(left), r = noisy(right);
      tracked += rig.step(l, r, rig.seq.stamps_ns[k], &stereo, &kinfu).tracked;
      min_depth_px = std::min(min_depth_px, cv::countNonZero(rig.depth > 0.0f));
      max_t = std::max(max_t, kinfu.pose().translation().norm());
      max_r = std::max(max_r, Eigen::AngleAxisd(kinfu.pose().linear()).angle() * 180.0 / M_PI);
    }
    const std::string what = std::string(c.balanced ? "balanced" : "plain") + " grid, noise " + std::to_string(c.sigma);
    std::printf("one pair %d times, %s: %d tracked, moved at most %.2f mm and %.3f deg\n", frames, what.c_str(), tracked,
                1000.0 * max_t, max_r);
    EXPECT_EQ(tracked, frames) << what;
    // The noise is each frame's own: the depth keeps its density (252-257k pixels of 361k with it).
    EXPECT_GT(min_depth_px, 240000) << what;
    EXPECT_LT(max_t, 0.001 * c.max_mm) << what;
    EXPECT_LT(max_r, c.max_deg) << what;
    if (c.sigma == 0.0 && !c.balanced) {
      EXPECT_GT(max_t, 0.001) << "the plain grid's drift is known: has it gone?";
    }
  }
}

TEST(EurocTracking, StillCameraTrackedOnEveryFrameWithDefaults) {
  EurocRig rig;
  ASSERT_TRUE(rig.ok);
  const AslStereoSequence& seq = rig.seq;
  const RectifiedPair& pair = rig.pair;
  const PinholeCamera& cam = rig.cam;
  const FusionConfig& config = rig.config;
  StereoPipeline stereo;
  KinfuLargeScale kinfu(config, cam);
  const cv::Mat& left_rect = rig.left_rect;
  const cv::Mat& depth = rig.depth;
  // The track against the left image's own motion: the shift of each rectified left image against the
  // first (phase correlation, to hundredths of a pixel on these images), and the shift the track predicts
  // for the first frame's measured points in the central 60 % of the image (their median). The images need
  // no depth and no ground truth, and the camera does move: 1.0 px at frame 15, 1.8 px by frame 94.
  cv::Mat first_left, first_depth, window;
  cv::createHanningWindow(window, cv::Size(cam.width, cam.height), CV_32F);
  Eigen::Isometry3d first_pose = Eigen::Isometry3d::Identity();
  double image_error_sq = 0.0, worst_image_error = 0.0, last_image_shift = 0.0;
  int tracked = 0, capped = 0;
  std::string first_failure;
  double max_t = 0.0, max_r = 0.0;
  for (size_t k = 0; k < seq.stamps_ns.size(); ++k) {
    const cv::Mat left = cv::imread(seq.left_files[k], cv::IMREAD_GRAYSCALE);
    const cv::Mat right = cv::imread(seq.right_files[k], cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(left.empty() || right.empty()) << seq.left_files[k];
    const FusionFrameResult r = rig.step(left, right, seq.stamps_ns[k], &stereo, &kinfu);
    tracked += r.tracked;
    for (int level = 0; level < kPyramidLevels; ++level)
      capped += r.icp.level_iterations[level] >= config.icp_iterations[level];
    if (!r.tracked && first_failure.empty()) first_failure = "frame " + std::to_string(k) + ": " + r.failure;
    max_t = std::max(max_t, kinfu.pose().translation().norm());
    cv::Mat left_f;
    left_rect.convertTo(left_f, CV_32F);
    if (k == 0) {
      first_left = left_f;
      first_depth = depth.clone();
      first_pose = kinfu.pose();
    } else {
      const cv::Point2d seen = cv::phaseCorrelate(first_left, left_f, window);
      const Eigen::Isometry3d T_k_first = kinfu.pose().inverse() * first_pose;
      std::vector<double> du, dv;
      for (int v = cam.height / 5; v < cam.height * 4 / 5; v += 8)
        for (int u = cam.width / 5; u < cam.width * 4 / 5; u += 8) {
          const float z = first_depth.at<float>(v, u);
          if (!(z > 0.0f)) continue;  // NaN and missing
          double uk, vk;
          if (!cam.project(T_k_first * (cam.ray(u, v) * z), &uk, &vk)) continue;
          du.push_back(uk - u);
          dv.push_back(vk - v);
        }
      ASSERT_GT(du.size(), 1000u) << "frame 0 has too little depth in the image's centre";
      std::nth_element(du.begin(), du.begin() + du.size() / 2, du.end());
      std::nth_element(dv.begin(), dv.begin() + dv.size() / 2, dv.end());
      const double e = std::hypot(du[du.size() / 2] - seen.x, dv[dv.size() / 2] - seen.y);
      image_error_sq += e * e;
      worst_image_error = std::max(worst_image_error, e);
      last_image_shift = std::hypot(seen.x, seen.y);
    }
    max_r = std::max(max_r, Eigen::AngleAxisd(kinfu.pose().linear()).angle() * 180.0 / M_PI);
  }
  // Levelled by the accelerometer's first 2 s, as the mapping nodelet re-levels a map standing still
  // (relevel_window; the IMU gives no orientation): the floor of the fused model must come out flat, its
  // heights' spread within 1 cm. (From the first 0.5 s instead: tilt 0.97 deg, height std 11.3 mm.)
  std::vector<Eigen::Vector3d> still;
  for (const AslImu& s : seq.imu)
    if (s.t_ns < seq.stamps_ns.front() + 2000000000LL) still.push_back(s.linear_acceleration);
  const GravityEstimate g = estimateGravity(still);
  ASSERT_TRUE(g.ok) << g.samples << " samples, norm " << g.norm_m_s2 << ", spread " << g.spread_m_s2;
  const Eigen::Matrix3d R_level_cam =
      levelRotation(g) * seq.T_body_imu.linear().transpose() * pair.T_body_rectleft.linear();
  const SurfaceLevel& model = kinfu.model().levels[0];
  std::vector<double> floor_z;
  std::vector<Eigen::Vector3d> floor_p;
  for (int v = 0; v < model.vertices.rows; ++v)
    for (int u = 0; u < model.vertices.cols; ++u) {
      const cv::Vec3f p = model.vertices.at<cv::Vec3f>(v, u), n = model.normals.at<cv::Vec3f>(v, u);
      if (!std::isfinite(n[0])) continue;
      const Eigen::Vector3d nl = R_level_cam * Eigen::Vector3d(n[0], n[1], n[2]);
      if (std::fabs(nl.z()) > std::cos(10.0 * M_PI / 180.0)) {
        floor_p.push_back(R_level_cam * Eigen::Vector3d(p[0], p[1], p[2]));
        floor_z.push_back(floor_p.back().z());
      }
    }
  ASSERT_GT(floor_z.size(), 5000u) << "too little horizontal surface in the model";
  std::sort(floor_z.begin(), floor_z.end());
  const double floor_level = floor_z[floor_z.size() / 10];  // the floor is the lowest horizontal surface
  double sum = 0.0, sq = 0.0;
  int n_floor = 0;
  for (double z : floor_z)
    if (std::fabs(z - floor_level) < 0.05) sum += z, sq += z * z, ++n_floor;
  const double floor_std = std::sqrt(std::max(0.0, sq / n_floor - (sum / n_floor) * (sum / n_floor)));
  // The floor's own tilt in the levelled frame (a plane fit): what the levelling is off by.
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> on_floor;
  for (const Eigen::Vector3d& p : floor_p)
    if (std::fabs(p.z() - floor_level) < 0.05) on_floor.push_back(p), c += p;
  c /= static_cast<double>(on_floor.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : on_floor) C += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  const double tilt_deg = std::acos(std::min(1.0, std::fabs(eig.eigenvectors().col(0).z()))) * 180.0 / M_PI;
  const double plane_std = std::sqrt(eig.eigenvalues()[0] / on_floor.size());
  std::printf("floor plane: tilt %.2f deg against the accelerometer's up, residual std %.1f mm\n", tilt_deg, 1000 * plane_std);
  std::printf("EuRoC V1_01, %zu frames: %d tracked, the still camera moved at most %.2f mm and %.3f deg; gravity from "
              "%zu samples (spread %.3f m/s^2); floor: %d model points, height std %.1f mm\n",
              seq.stamps_ns.size(), tracked, 1000 * max_t, max_r, g.samples, g.spread_m_s2, n_floor, 1000 * floor_std);
  // The accelerometer's bias limits the levelling (0.1 m/s^2 is 0.6 deg): measured 0.74 deg here, which
  // over the floor's extent is most of its 9.5 mm spread; the plane's own residual is the stereo noise
  // (5.9 mm).
  EXPECT_LT(tilt_deg, 1.0);
  EXPECT_LT(plane_std, 0.008);
  EXPECT_LT(floor_std, 0.0105);
  EXPECT_EQ(tracked, static_cast<int>(seq.stamps_ns.size())) << first_failure;
  // No ICP level runs out its iterations: on this stereo depth the middle level once hopped 0.4 mm to and
  // fro until its 10 ran out, a limit cycle LimitCycleWatch (icp_limit_cycle.h) now ends (2 frames of 95
  // before).
  EXPECT_EQ(capped, 0);
  // The goal is 3 mm and 0.2 deg for a still camera. Measured from the first pose: 5.8 mm and
  // 0.21 deg over the 95 frames (5.5 mm with FusionConfig::icp_balanced_samples; 5.4 mm and 0.15 deg with
  // ICP's points from the filtered depth; 8.9 mm and
  // 0.23 deg with one 3 cm truncation behind each measurement instead of integration_noise_sigmas;
  // unweighted ICP 10.3 mm; before the model-overlap test 4 of 95 frames tracked).
  // But the camera is not still. Frame 15's peak (4 mm along the optical axis, back by frame 20) came with a
  // disparity shift of the pair of up to 0.06 px (its depth change grew as z^2), correlated -0.89 with the
  // acceleration along the baseline, and with the left image itself shifting by 1.0 px: the rig vibrates and
  // the camera moves with it. (A per-frame disparity offset solved in ICP as a 7th unknown removed the peak
  // but cost the moving synthetic replays, stairs ATE 0.8 -> 2.4 mm and 0.6 -> 12 mm without a gyro: not
  // done.) The last 40 frames' 3-3.6 mm upwards are the vehicle rising: the floor's depths grew by 6-11 mm,
  // the walls' by 1-3 mm. The dataset's ground truth agrees (not in shared/data; ORB-SLAM3's copy of V1_01's
  // truth in cam0's frame, from frame 21 on): over frames 21-94 the camera moves 3.3 mm (upwards 2.2 mm at
  // the end) and 0.25 deg, so no tracker that follows it stays within 3 mm here. Against it this run's track
  // is 2.0 mm RMSE with the first poses aligned at frame 21 (1.7 mm with icp_balanced_samples), 1.1 mm with
  // the mean offset removed; through the nodelets 2.0 mm (README, "Try it on EuRoC").
  // The images say the camera moved: the track must follow them, and a track that stayed put would be off
  // by the 1.8 px of the last frame. Measured: 0.18 px rms, 0.41 px at most with ICP's points from the raw
  // depth (FusionConfig::icp_vertices_from_raw_depth, the default); 0.41 and 0.67 px from the filtered depth,
  // an offset of about 0.3 px in x and y that its first 7 frames put in and that stayed. With
  // icp_balanced_samples both give 0.20 px rms (0.41 and 0.40 px at most): the filtered points' offset came
  // from the plain sample grid's rounding (SampleGrid, depth_pyramid.h).
  const double image_rms = std::sqrt(image_error_sq / (seq.stamps_ns.size() - 1));
  std::printf("the left image's own motion: %.2f px at the last frame; the track's prediction off by %.2f px rms, "
              "%.2f px at most\n", last_image_shift, image_rms, worst_image_error);
  EXPECT_GT(last_image_shift, 1.5) << "the sequence's camera moves: it is not still";
  EXPECT_LT(image_rms, 0.3);
  EXPECT_LT(worst_image_error, 0.6);
  // Bounds, not the goal: 5.8 mm and 0.21 deg measured (with the filtered points 5.4 mm and 0.15 deg),
  // while V1_01's truth turns the camera by 0.25 deg over frames 21-94.
  EXPECT_LT(max_t, 0.007);
  EXPECT_LT(max_r, 0.25);
}

}  // namespace
}  // namespace stm
