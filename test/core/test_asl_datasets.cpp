// The EuRoC / ASL and Kalibr dataset readers that stm_dataset_to_bag uses: the calibration (pinhole with
// radial-tangential or equidistant lenses), the pair's rectification, the frames' pairing, the IMU and the
// ground truth, and malformed files refused with the file and key or line named.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "stereo_terrain_mapping/core/common/trajectory_io.h"
#include "stereo_terrain_mapping/core/stereo/euroc_dataset.h"
#include "stereo_terrain_mapping/core/stereo/kalibr_dataset.h"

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

TEST(AslDataset, ReadsAnEquidistantLensAsTumViDoes) {
  // TUM-VI's folders are EuRoC's layout with fisheye lenses: sensor.yaml says distortion_model
  // equidistant with k1..k4. V1_01's cameras written so (their coefficients taken as k1..k4) must come
  // out as equidistant lenses, rectified as such; five coefficients are refused by name.
  const std::string mav0 = g_data_dir + "/euroc_V1_01_micro/mav0";
  TempDir dir;
  auto writeCams = [&](const std::string& coefficients) {
    for (const char* cam : {"cam0", "cam1"}) {
      const std::string out = dir.path + "/" + cam;
      ASSERT_EQ(system(("mkdir -p '" + out + "'").c_str()), 0);
      std::ifstream in(mav0 + "/" + cam + "/sensor.yaml");
      std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      yaml.replace(yaml.find("radial-tangential"), 17, "equidistant");
      const size_t c = yaml.find("distortion_coefficients:");
      yaml.replace(c, yaml.find('\n', c) - c, "distortion_coefficients: " + coefficients);
      std::ofstream(out + "/sensor.yaml") << yaml;
      unlink((out + "/data").c_str());
      unlink((out + "/data.csv").c_str());
      ASSERT_EQ(symlink((mav0 + "/" + cam + "/data").c_str(), (out + "/data").c_str()), 0);
      ASSERT_EQ(symlink((mav0 + "/" + cam + "/data.csv").c_str(), (out + "/data.csv").c_str()), 0);
    }
  };
  writeCams("[0.0035, 0.0007, -0.002, 0.0002]");
  const AslStereoSequence seq = loadAslStereo(dir.path);
  EXPECT_EQ(seq.stamps_ns.size(), 95u);
  EXPECT_EQ(seq.left.model, LensModel::kEquidistant);
  EXPECT_EQ(seq.right.model, LensModel::kEquidistant);
  ASSERT_EQ(seq.left.distortion.size(), 4u);
  EXPECT_DOUBLE_EQ(seq.left.distortion[0], 0.0035);
  const RectifiedPair pair = rectifyAslPair(seq.left, seq.right);
  EXPECT_EQ(pair.left.model, LensModel::kEquidistant);
  EXPECT_EQ(pair.left.model_name, "equidistant");
  EXPECT_NEAR(pair.baseline_m, 0.1101, 0.0005);
  AslCamera mixed = seq.right;
  mixed.model = LensModel::kRadialTangential;
  EXPECT_THROW(rectifyAslPair(seq.left, mixed), std::invalid_argument);
  writeCams("[0.0035, 0.0007, -0.002, 0.0002, 0.0]");
  try {
    loadAslStereo(dir.path);
    ADD_FAILURE() << "five equidistant coefficients read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cam0/sensor.yaml: 'distortion_coefficients'"), std::string::npos) << e.what();
  }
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

}  // namespace
}  // namespace stm
