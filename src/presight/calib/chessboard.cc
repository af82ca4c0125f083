#include "presight/calib/chessboard.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "presight/geometry/rotation.h"
#include "presight/image/image_io.h"
#include "presight/util/text.h"

namespace presight::calib {
namespace {

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::vector<cv::Point3f> ObjectPoints(const BoardSpec& board) {
  std::vector<cv::Point3f> points;
  for (const Eigen::Vector3d& p : board.CornersInBoard()) {
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  return points;
}

std::vector<cv::Point2f> ImagePoints(const BoardView& view) {
  std::vector<cv::Point2f> points;
  points.reserve(view.corners_px.size());
  for (const Eigen::Vector2d& c : view.corners_px)
    points.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
  return points;
}

Status CheckViews(const std::vector<BoardView>& views, const BoardSpec& board) {
  for (const BoardView& v : views) {
    if (static_cast<int>(v.corners_px.size()) != board.CornerCount()) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("view '%s' has %zu corners, the board %dx%d has %d", v.name.c_str(),
                                v.corners_px.size(), board.columns, board.rows, board.CornerCount()));
    }
  }
  return OkStatus();
}

int CalibrationFlags(const CameraCalibrationOptions& o) {
  int flags = 0;
  if (o.rational_model) flags |= cv::CALIB_RATIONAL_MODEL;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (o.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (o.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  return flags;
}

Result<CameraModel> ModelFromCv(const cv::Mat& k, const cv::Mat& d, int width, int height) {
  Eigen::Matrix3d kk;
  cv::cv2eigen(k, kk);
  std::vector<double> coefficients(d.begin<double>(), d.end<double>());
  if (coefficients.size() > 8) coefficients.resize(8);
  if (coefficients.size() != 4 && coefficients.size() != 5 && coefficients.size() != 8) coefficients.resize(8, 0.0);
  PRESIGHT_ASSIGN_OR_RETURN(const Distortion distortion, Distortion::FromCoefficients(coefficients));
  kk(0, 1) = 0.0;
  return CameraModel::FromIntrinsicMatrix(kk, distortion, width, height);
}

cv::Mat CvIntrinsics(const CameraModel& camera) {
  cv::Mat k;
  cv::eigen2cv(camera.IntrinsicMatrix(), k);
  return k;
}

cv::Mat CvDistortion(const CameraModel& camera) {
  const Distortion::Vector v = camera.distortion.ToVector();
  cv::Mat d(1, 8, CV_64F);
  for (int i = 0; i < 8; ++i) d.at<double>(0, i) = v(i);
  return d;
}

Rigid3 PoseFromCv(const cv::Mat& rvec, const cv::Mat& tvec) {
  const Eigen::Vector3d w(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return Rigid3(RotationExp(w), t);
}

// sqrt(mean squared corner error) of one view.
double ViewRms(const BoardView& view, const std::vector<cv::Point3f>& object, const cv::Mat& rvec, const cv::Mat& tvec,
               const cv::Mat& k, const cv::Mat& d) {
  std::vector<cv::Point2f> projected;
  cv::projectPoints(object, rvec, tvec, k, d, projected);
  double sum = 0.0;
  for (std::size_t i = 0; i < projected.size(); ++i) {
    const double du = projected[i].x - view.corners_px[i].x();
    const double dv = projected[i].y - view.corners_px[i].y();
    sum += du * du + dv * dv;
  }
  return std::sqrt(sum / static_cast<double>(projected.size()));
}

Result<CameraCalibration> CalibrateOnce(const std::vector<BoardView>& views, const BoardSpec& board, int width,
                                        int height, const CameraCalibrationOptions& options) {
  const std::vector<cv::Point3f> object = ObjectPoints(board);
  std::vector<std::vector<cv::Point3f>> object_points(views.size(), object);
  std::vector<std::vector<cv::Point2f>> image_points;
  for (const BoardView& v : views) image_points.push_back(ImagePoints(v));
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat d;
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  double rms = 0.0;
  try {
    rms = cv::calibrateCamera(object_points, image_points, cv::Size(width, height), k, d, rvecs, tvecs,
                              CalibrationFlags(options));
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kNoSolution, std::string("cv::calibrateCamera failed: ") + e.what());
  }
  if (!std::isfinite(rms)) return Error(ErrorCode::kNoSolution, "cv::calibrateCamera did not converge");
  CameraCalibration result;
  PRESIGHT_ASSIGN_OR_RETURN(result.camera, ModelFromCv(k, d, width, height));
  result.rms_px = rms;
  for (std::size_t i = 0; i < views.size(); ++i) {
    result.view_names.push_back(views[i].name);
    result.per_view_rms_px.push_back(ViewRms(views[i], object, rvecs[i], tvecs[i], k, d));
    result.camera_from_board.push_back(PoseFromCv(rvecs[i], tvecs[i]));
  }
  const double median = Median(result.per_view_rms_px);
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (result.per_view_rms_px[i] > options.outlier_factor * median) result.outlier_views.push_back(views[i].name);
  }
  result.coverage = ComputeCoverage(views, result.camera_from_board, width, height);
  return result;
}

const char* const kCellNames[9] = {"top-left", "top",         "top-right", "left",        "middle",
                                   "right",    "bottom-left", "bottom",    "bottom-right"};

}  // namespace

Status BoardSpec::Validate() const {
  if (columns < 2) return Error(ErrorCode::kInvalidArgument, StringPrintf("columns = %d must be at least 2", columns));
  if (rows < 2) return Error(ErrorCode::kInvalidArgument, StringPrintf("rows = %d must be at least 2", rows));
  if (!(square_m > 0.0) || !std::isfinite(square_m)) {
    return Error(ErrorCode::kInvalidArgument, "square_m = " + FormatShortest(square_m) + " must be positive");
  }
  return OkStatus();
}

std::vector<Eigen::Vector3d> BoardSpec::CornersInBoard() const {
  std::vector<Eigen::Vector3d> corners;
  corners.reserve(static_cast<std::size_t>(CornerCount()));
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < columns; ++i) corners.emplace_back(i * square_m, j * square_m, 0.0);
  }
  return corners;
}

Result<BoardSpec> ParseBoardSpec(std::string_view size, double square_m) {
  const std::size_t x = size.find_first_of("xX");
  auto bad = [&] {
    return Error(ErrorCode::kInvalidArgument, "board size '" + std::string(size) + "' is not WxH (e.g. 9x6)");
  };
  if (x == std::string_view::npos) return bad();
  const std::optional<double> w = ParseFiniteDouble(size.substr(0, x));
  const std::optional<double> h = ParseFiniteDouble(size.substr(x + 1));
  if (!w || !h || *w != std::floor(*w) || *h != std::floor(*h) || *w > 1000 || *h > 1000) return bad();
  BoardSpec board{static_cast<int>(*w), static_cast<int>(*h), square_m};
  if (const Status s = board.Validate(); !s.ok()) {
    return Error(ErrorCode::kInvalidArgument, "board '" + std::string(size) + "': " + s.error().message());
  }
  return board;
}

std::optional<std::vector<Eigen::Vector2d>> DetectChessboard(const Image& image, const BoardSpec& board) {
  cv::Mat grey;
  if (image.format() == PixelFormat::kGrey8) {
    grey = image.mat();
  } else if (image.format() == PixelFormat::kRgb8) {
    cv::cvtColor(image.mat(), grey, cv::COLOR_RGB2GRAY);
  } else {
    return std::nullopt;
  }
  const cv::Size pattern(board.columns, board.rows);
  std::vector<cv::Point2f> corners;
  const bool found = cv::findChessboardCorners(
      grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found || static_cast<int>(corners.size()) != board.CornerCount()) return std::nullopt;
  cv::cornerSubPix(grey, corners, cv::Size(11, 11), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
  std::vector<Eigen::Vector2d> out;
  out.reserve(corners.size());
  for (const cv::Point2f& c : corners) out.emplace_back(c.x, c.y);
  return out;
}

Result<BoardDetections> DetectChessboardInImages(const std::vector<std::string>& paths, const BoardSpec& board) {
  PRESIGHT_TRY(board.Validate());
  if (paths.empty()) return Error(ErrorCode::kInvalidArgument, "no images given");
  BoardDetections detections;
  std::string first;
  for (const std::string& path : paths) {
    PRESIGHT_ASSIGN_OR_RETURN(const Image image, ReadImage(path));
    if (first.empty()) {
      first = path;
      detections.width = image.width();
      detections.height = image.height();
    } else if (image.width() != detections.width || image.height() != detections.height) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("'%s' is %dx%d, '%s' %dx%d: all images must have one size", path.c_str(), image.width(),
                                image.height(), first.c_str(), detections.width, detections.height));
    }
    std::optional<std::vector<Eigen::Vector2d>> corners = DetectChessboard(image, board);
    detections.found_mask.push_back(corners.has_value());
    if (corners) {
      detections.found.push_back({path, std::move(*corners)});
    } else {
      detections.not_found.push_back(path);
    }
  }
  return detections;
}

Status CameraCalibrationOptions::Validate() const {
  if (!(outlier_factor > 1.0)) {
    return Error(ErrorCode::kInvalidArgument, "outlier_factor = " + FormatShortest(outlier_factor) + " must be > 1");
  }
  if (min_views < 2) return Error(ErrorCode::kInvalidArgument, StringPrintf("min_views = %d must be >= 2", min_views));
  return OkStatus();
}

CalibrationCoverage ComputeCoverage(const std::vector<BoardView>& views, const std::vector<Rigid3>& camera_from_board,
                                    int width, int height) {
  CalibrationCoverage coverage;
  for (const BoardView& v : views) {
    for (const Eigen::Vector2d& c : v.corners_px) {
      const int col = std::clamp(static_cast<int>(3.0 * (c.x() + 0.5) / width), 0, 2);
      const int row = std::clamp(static_cast<int>(3.0 * (c.y() + 0.5) / height), 0, 2);
      ++coverage.corners_per_cell[static_cast<std::size_t>(row * 3 + col)];
    }
  }
  int total = 0;
  for (int count : coverage.corners_per_cell) total += count;
  for (int i = 0; i < 9; ++i) {
    const int count = coverage.corners_per_cell[static_cast<std::size_t>(i)];
    if (count == 0) {
      coverage.empty_cells.emplace_back(kCellNames[i]);
    } else if (count < 0.1 * total / 9.0) {
      coverage.sparse_cells.emplace_back(kCellNames[i]);
    }
  }
  double min_tilt = 180.0;
  double max_tilt = 0.0;
  for (const Rigid3& pose : camera_from_board) {
    const Eigen::Vector3d normal = pose.RotationMatrix().col(2);
    const double tilt = RadToDeg(std::acos(std::min(1.0, std::abs(normal.z()))));
    min_tilt = std::min(min_tilt, tilt);
    max_tilt = std::max(max_tilt, tilt);
  }
  if (!camera_from_board.empty()) {
    coverage.min_tilt_deg = min_tilt;
    coverage.max_tilt_deg = max_tilt;
  }
  if (!coverage.empty_cells.empty()) {
    std::string cells;
    for (const std::string& c : coverage.empty_cells) cells += (cells.empty() ? "" : ", ") + c;
    coverage.advice.push_back("add views with board corners in the " + cells + " part" +
                              (coverage.empty_cells.size() > 1 ? "s" : "") + " of the image");
  }
  if (!coverage.sparse_cells.empty()) {
    std::string cells;
    for (const std::string& c : coverage.sparse_cells) cells += (cells.empty() ? "" : ", ") + c;
    coverage.advice.push_back("few corners fell in the " + cells + " part" +
                              (coverage.sparse_cells.size() > 1 ? "s" : "") +
                              " of the image; add views with the board there");
  }
  if (max_tilt < 20.0) {
    coverage.advice.push_back(StringPrintf(
        "the board was tilted at most %.0f deg from facing the camera; add views tilted by 20 to 45 deg", max_tilt));
  }
  if (min_tilt > 15.0) {
    coverage.advice.push_back("add a view with the board facing the camera (tilt below 15 deg)");
  }
  return coverage;
}

Result<CameraCalibration> CalibrateCamera(const std::vector<BoardView>& views, const BoardSpec& board, int width,
                                          int height, const CameraCalibrationOptions& options) {
  PRESIGHT_TRY(board.Validate());
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_TRY(CheckViews(views, board));
  if (width <= 0 || height <= 0) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("image size %dx%d must be positive", width, height));
  }
  if (static_cast<int>(views.size()) < options.min_views) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("%d views are needed, got %zu", options.min_views, views.size()));
  }
  PRESIGHT_ASSIGN_OR_RETURN(CameraCalibration first, CalibrateOnce(views, board, width, height, options));
  if (!options.drop_outliers || first.outlier_views.empty()) return first;
  std::vector<BoardView> kept;
  for (const BoardView& v : views) {
    if (std::find(first.outlier_views.begin(), first.outlier_views.end(), v.name) == first.outlier_views.end()) {
      kept.push_back(v);
    }
  }
  if (static_cast<int>(kept.size()) < options.min_views) return first;
  PRESIGHT_ASSIGN_OR_RETURN(CameraCalibration second, CalibrateOnce(kept, board, width, height, options));
  second.outlier_views = first.outlier_views;
  second.dropped_views = first.outlier_views;
  return second;
}

Result<CameraCalibration> CalibrateCameraFromImages(const std::vector<std::string>& paths, const BoardSpec& board,
                                                    const CameraCalibrationOptions& options) {
  PRESIGHT_TRY(options.Validate());
  PRESIGHT_ASSIGN_OR_RETURN(const BoardDetections detections, DetectChessboardInImages(paths, board));
  if (static_cast<int>(detections.found.size()) < options.min_views) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("the board %dx%d was found in %zu of %zu images (needs %d); not found in: %s",
                              board.columns, board.rows, detections.found.size(), paths.size(), options.min_views,
                              Join(detections.not_found).c_str()));
  }
  PRESIGHT_ASSIGN_OR_RETURN(CameraCalibration calibration,
                            CalibrateCamera(detections.found, board, detections.width, detections.height, options));
  calibration.not_found = detections.not_found;
  return calibration;
}

Result<Rigid3> EstimateBoardPose(const std::vector<Eigen::Vector2d>& corners_px, const BoardSpec& board,
                                 const CameraModel& camera) {
  PRESIGHT_TRY(board.Validate());
  PRESIGHT_TRY(camera.Validate());
  const BoardView view{"", corners_px};
  PRESIGHT_TRY(CheckViews({view}, board));
  cv::Mat rvec;
  cv::Mat tvec;
  bool ok = false;
  try {
    ok = cv::solvePnP(ObjectPoints(board), ImagePoints(view), CvIntrinsics(camera), CvDistortion(camera), rvec, tvec,
                      false, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kNoSolution, std::string("cv::solvePnP failed: ") + e.what());
  }
  if (!ok) return Error(ErrorCode::kNoSolution, "cv::solvePnP found no board pose");
  rvec.convertTo(rvec, CV_64F);
  tvec.convertTo(tvec, CV_64F);
  return PoseFromCv(rvec, tvec);
}

StereoRectification RectifyStereo(const CameraModel& left, const CameraModel& right, const Rigid3& right_from_left) {
  cv::Mat r;
  cv::Mat t;
  cv::eigen2cv(right_from_left.RotationMatrix(), r);
  cv::eigen2cv(right_from_left.translation(), t);
  cv::Mat r1;
  cv::Mat r2;
  cv::Mat p1;
  cv::Mat p2;
  cv::Mat q;
  cv::stereoRectify(CvIntrinsics(left), CvDistortion(left), CvIntrinsics(right), CvDistortion(right),
                    cv::Size(left.width, left.height), r, t, r1, r2, p1, p2, q, cv::CALIB_ZERO_DISPARITY, -1);
  StereoRectification out;
  cv::cv2eigen(r1, out.left_rectified_from_left);
  cv::cv2eigen(r2, out.right_rectified_from_right);
  cv::cv2eigen(p1, out.left_projection);
  cv::cv2eigen(p2, out.right_projection);
  cv::cv2eigen(q, out.disparity_to_depth);
  return out;
}

double RectifiedRowError(const std::vector<BoardView>& left, const std::vector<BoardView>& right,
                         const CameraModel& left_camera, const CameraModel& right_camera,
                         const StereoRectification& rectification) {
  PRESIGHT_CHECK(left.size() == right.size());
  cv::Mat r1;
  cv::Mat r2;
  cv::Mat p1;
  cv::Mat p2;
  cv::eigen2cv(rectification.left_rectified_from_left, r1);
  cv::eigen2cv(rectification.right_rectified_from_right, r2);
  cv::eigen2cv(rectification.left_projection, p1);
  cv::eigen2cv(rectification.right_projection, p2);
  double sum = 0.0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < left.size(); ++i) {
    PRESIGHT_CHECK(left[i].corners_px.size() == right[i].corners_px.size());
    if (left[i].corners_px.empty()) continue;
    std::vector<cv::Point2f> rect_left;
    std::vector<cv::Point2f> rect_right;
    cv::undistortPoints(ImagePoints(left[i]), rect_left, CvIntrinsics(left_camera), CvDistortion(left_camera), r1, p1);
    cv::undistortPoints(ImagePoints(right[i]), rect_right, CvIntrinsics(right_camera), CvDistortion(right_camera), r2,
                        p2);
    for (std::size_t k = 0; k < rect_left.size(); ++k) sum += std::abs(rect_left[k].y - rect_right[k].y);
    count += rect_left.size();
  }
  return count == 0 ? 0.0 : sum / static_cast<double>(count);
}

Result<StereoCalibration> CalibrateStereo(const std::vector<BoardView>& left, const std::vector<BoardView>& right,
                                          const BoardSpec& board, int width, int height,
                                          const StereoCalibrationOptions& options) {
  if (left.size() != right.size()) {
    return Error(
        ErrorCode::kInvalidArgument,
        StringPrintf("%zu left views and %zu right views: views must come in pairs", left.size(), right.size()));
  }
  CameraCalibrationOptions single = options.camera;
  single.drop_outliers = false;
  PRESIGHT_ASSIGN_OR_RETURN(const CameraCalibration left_calibration,
                            CalibrateCamera(left, board, width, height, single));
  PRESIGHT_ASSIGN_OR_RETURN(const CameraCalibration right_calibration,
                            CalibrateCamera(right, board, width, height, single));
  const std::vector<cv::Point3f> object = ObjectPoints(board);
  std::vector<std::vector<cv::Point3f>> object_points(left.size(), object);
  std::vector<std::vector<cv::Point2f>> left_points;
  std::vector<std::vector<cv::Point2f>> right_points;
  for (std::size_t i = 0; i < left.size(); ++i) {
    left_points.push_back(ImagePoints(left[i]));
    right_points.push_back(ImagePoints(right[i]));
  }
  cv::Mat k1 = CvIntrinsics(left_calibration.camera);
  cv::Mat d1 = CvDistortion(left_calibration.camera);
  cv::Mat k2 = CvIntrinsics(right_calibration.camera);
  cv::Mat d2 = CvDistortion(right_calibration.camera);
  int flags = CalibrationFlags(options.camera);
  flags |= options.fix_intrinsics ? cv::CALIB_FIX_INTRINSIC : cv::CALIB_USE_INTRINSIC_GUESS;
  if (!options.camera.rational_model) flags |= cv::CALIB_FIX_K4 | cv::CALIB_FIX_K5 | cv::CALIB_FIX_K6;
  cv::Mat r;
  cv::Mat t;
  cv::Mat e;
  cv::Mat f;
  double rms = 0.0;
  try {
    rms =
        cv::stereoCalibrate(object_points, left_points, right_points, k1, d1, k2, d2, cv::Size(width, height), r, t, e,
                            f, flags, cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-6));
  } catch (const cv::Exception& ex) {
    return Error(ErrorCode::kNoSolution, std::string("cv::stereoCalibrate failed: ") + ex.what());
  }
  if (!std::isfinite(rms)) return Error(ErrorCode::kNoSolution, "cv::stereoCalibrate did not converge");
  StereoCalibration result;
  PRESIGHT_ASSIGN_OR_RETURN(result.left, ModelFromCv(k1, d1, width, height));
  PRESIGHT_ASSIGN_OR_RETURN(result.right, ModelFromCv(k2, d2, width, height));
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(r, rotation);
  cv::cv2eigen(t, translation);
  result.right_from_left = Rigid3(Eigen::Quaterniond(rotation), translation);
  result.baseline_m = translation.norm();
  result.rms_px = rms;
  result.left_rms_px = left_calibration.rms_px;
  result.right_rms_px = right_calibration.rms_px;
  for (const BoardView& v : left) result.pair_names.push_back(v.name);
  const StereoRectification rectification = RectifyStereo(result.left, result.right, result.right_from_left);
  result.rectified_row_error_px = RectifiedRowError(left, right, result.left, result.right, rectification);
  return result;
}

Result<StereoCalibration> CalibrateStereoFromImages(const std::vector<std::string>& left_paths,
                                                    const std::vector<std::string>& right_paths, const BoardSpec& board,
                                                    const StereoCalibrationOptions& options) {
  PRESIGHT_TRY(options.camera.Validate());
  if (left_paths.size() != right_paths.size()) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("%zu left images and %zu right images: they must pair up",
                                                           left_paths.size(), right_paths.size()));
  }
  PRESIGHT_ASSIGN_OR_RETURN(const BoardDetections left, DetectChessboardInImages(left_paths, board));
  PRESIGHT_ASSIGN_OR_RETURN(const BoardDetections right, DetectChessboardInImages(right_paths, board));
  if (left.width != right.width || left.height != right.height) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("left images are %dx%d, right images %dx%d", left.width,
                                                           left.height, right.width, right.height));
  }
  std::vector<BoardView> left_views;
  std::vector<BoardView> right_views;
  std::vector<std::string> not_found;
  std::size_t li = 0;
  std::size_t ri = 0;
  for (std::size_t i = 0; i < left_paths.size(); ++i) {
    const bool lf = left.found_mask[i];
    const bool rf = right.found_mask[i];
    if (lf && rf) {
      left_views.push_back(left.found[li]);
      right_views.push_back(right.found[ri]);
    }
    if (!lf) not_found.push_back(left_paths[i]);
    if (!rf) not_found.push_back(right_paths[i]);
    li += lf ? 1 : 0;
    ri += rf ? 1 : 0;
  }
  if (static_cast<int>(left_views.size()) < options.camera.min_views) {
    return Error(
        ErrorCode::kInvalidArgument,
        StringPrintf("the board %dx%d was found in both images of %zu of %zu pairs (needs %d); not found in: %s",
                     board.columns, board.rows, left_views.size(), left_paths.size(), options.camera.min_views,
                     Join(not_found).c_str()));
  }
  PRESIGHT_ASSIGN_OR_RETURN(StereoCalibration result,
                            CalibrateStereo(left_views, right_views, board, left.width, left.height, options));
  result.not_found = not_found;
  return result;
}

}  // namespace presight::calib
