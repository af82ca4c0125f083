#include "presight/image/image_io.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "presight/image/quality.h"
#include "presight/testing/testing.h"

namespace presight {
namespace {

// A smooth colour image with some texture, deterministic; JPEG handles it well.
Image MakeColourImage(int width, int height) {
  Image image(width, height, PixelFormat::kRgb8);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double u = static_cast<double>(x) / width;
      const double v = static_cast<double>(y) / height;
      image.At<cv::Vec3b>(x, y) = cv::Vec3b(cv::saturate_cast<uint8_t>(255 * u),
                                            cv::saturate_cast<uint8_t>(128 + 100 * std::sin(8 * u + 5 * v)),
                                            cv::saturate_cast<uint8_t>(255 * v));
    }
  }
  return image;
}

// A random 8-bit image: PNG must keep every value.
Image MakeNoiseImage(int width, int height, PixelFormat format) {
  Image image(width, height, format);
  cv::randu(image.mat(), cv::Scalar::all(0), cv::Scalar::all(256));
  return image;
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(ImageIo, ReadsMiddleburyAloeAsRgb) {
  const std::string path = testing::DataPath("middlebury_aloe/aloeL.jpg");
  const auto image = ReadImage(path);
  ASSERT_TRUE(image.ok()) << image.error().message();
  EXPECT_EQ(image->width(), 1282);
  EXPECT_EQ(image->height(), 1110);
  EXPECT_EQ(image->channels(), 3);
  EXPECT_EQ(image->format(), PixelFormat::kRgb8);
  // OpenCV's own reader gives B, G, R: the same pixels with red and blue swapped.
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(bgr.empty());
  for (const cv::Point p : {cv::Point(0, 0), cv::Point(640, 555), cv::Point(1281, 1109), cv::Point(100, 900)}) {
    const cv::Vec3b rgb = image->At<cv::Vec3b>(p.x, p.y);
    const cv::Vec3b expected = bgr.at<cv::Vec3b>(p.y, p.x);
    EXPECT_EQ(rgb, cv::Vec3b(expected[2], expected[1], expected[0])) << "at " << p;
  }
}

TEST(ImageIo, PngRoundTripIsExact) {
  const std::string dir = testing::TempDir();
  for (const PixelFormat format : {PixelFormat::kGrey8, PixelFormat::kRgb8}) {
    const Image image = MakeNoiseImage(37, 23, format);
    const std::string path = dir + "/noise.png";
    const Status written = WriteImage(path, image);
    ASSERT_TRUE(written.ok()) << written.error().message();
    EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
    const auto read = ReadImage(path);
    ASSERT_TRUE(read.ok()) << read.error().message();
    EXPECT_EQ(read->format(), format);
    EXPECT_EQ(cv::norm(read->mat(), image.mat(), cv::NORM_INF), 0.0) << PixelFormatName(format);
  }
}

TEST(ImageIo, PngFileStoresRedFirst) {
  // A pure red image read back by OpenCV (B, G, R) has its 255 in the last channel: the file holds
  // colours, not OpenCV's memory order.
  Image red(2, 2, PixelFormat::kRgb8);
  red.mat().setTo(cv::Scalar(255, 0, 0));
  const std::string path = testing::TempDir() + "/red.png";
  ASSERT_TRUE(WriteImage(path, red).ok());
  const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_EQ(bgr.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
}

TEST(ImageIo, CroppedImagesWriteTheirOwnPixels) {
  const Image image = MakeNoiseImage(20, 20, PixelFormat::kRgb8);
  const Image crop = *image.Crop(3, 4, 7, 5);
  const std::string path = testing::TempDir() + "/crop.png";
  ASSERT_TRUE(WriteImage(path, crop).ok());
  const auto read = ReadImage(path);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->width(), 7);
  EXPECT_EQ(read->height(), 5);
  EXPECT_EQ(cv::norm(read->mat(), crop.mat(), cv::NORM_INF), 0.0);
}

TEST(ImageIo, JpegRoundTripAtQuality90IsAbove30Db) {
  const Image image = MakeColourImage(160, 120);
  const std::string path = testing::TempDir() + "/colour.JPG";  // the extension is case-insensitive
  ImageWriteOptions options;
  options.jpeg_quality = 90;
  const Status written = WriteImage(path, image, options);
  ASSERT_TRUE(written.ok()) << written.error().message();
  const auto read = ReadImage(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->format(), PixelFormat::kRgb8);
  const auto psnr = Psnr(*read, image);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GT(*psnr, 30.0);
  EXPECT_TRUE(std::isfinite(*psnr));  // lossy
}

TEST(ImageIo, JpegQualityChangesTheFile) {
  const Image image = MakeColourImage(160, 120);
  const auto small = EncodeJpeg(image, 20);
  const auto large = EncodeJpeg(image, 98);
  ASSERT_TRUE(small.ok());
  ASSERT_TRUE(large.ok());
  EXPECT_LT(small->size(), large->size());
  EXPECT_GT(*Psnr(*DecodeJpeg(*large), image), *Psnr(*DecodeJpeg(*small), image));
}

// Full-resolution colour keeps a colour edge: red and blue columns one pixel wide on the same luma
// come back far closer than with the chroma at half resolution, in a larger file.
TEST(ImageIo, FullChromaJpegKeepsColourEdges) {
  Image stripes(64, 48, PixelFormat::kRgb8);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      stripes.At<cv::Vec3b>(x, y) = x % 2 == 0 ? cv::Vec3b(200, 40, 60) : cv::Vec3b(40, 60, 230);
  const auto subsampled = EncodeJpeg(stripes, 95);
  const auto full = EncodeJpeg(stripes, 95, JpegChroma::kFull);
  ASSERT_TRUE(subsampled.ok() && full.ok());
  EXPECT_GT(full->size(), subsampled->size());
  const auto decoded = DecodeJpeg(*full);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  EXPECT_EQ(decoded->format(), PixelFormat::kRgb8);
  const double full_db = *Psnr(*decoded, stripes);
  const double subsampled_db = *Psnr(*DecodeJpeg(*subsampled), stripes);
  EXPECT_GT(full_db, 35.0);
  EXPECT_GT(full_db, subsampled_db + 10.0) << subsampled_db;
  // A grey image has no colour to keep: the same as the usual encoding.
  const Image grey = *stripes.ToGrey();
  EXPECT_EQ(*EncodeJpeg(grey, 95, JpegChroma::kFull), *EncodeJpeg(grey, 95));
  // Bad input is refused as before.
  EXPECT_FALSE(EncodeJpeg(stripes, 0, JpegChroma::kFull).ok());
  EXPECT_FALSE(EncodeJpeg(Image(), 95, JpegChroma::kFull).ok());
}

TEST(ImageIo, GreyJpegStaysGrey) {
  const Image grey = *MakeColourImage(64, 48).ToGrey();
  const std::string path = testing::TempDir() + "/grey.jpeg";
  ASSERT_TRUE(WriteImage(path, grey).ok());
  const auto read = ReadImage(path);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->format(), PixelFormat::kGrey8);
  EXPECT_GT(*Psnr(*read, grey), 30.0);
}

TEST(ImageIo, InMemoryJpegRoundTrip) {
  const Image image = MakeColourImage(96, 64);
  const auto bytes = EncodeJpeg(image, 90);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message();
  ASSERT_GE(bytes->size(), 4u);
  EXPECT_EQ((*bytes)[0], 0xFF);
  EXPECT_EQ((*bytes)[1], 0xD8);
  const auto decoded = DecodeJpeg(*bytes);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  EXPECT_EQ(decoded->width(), 96);
  EXPECT_EQ(decoded->height(), 64);
  EXPECT_EQ(decoded->format(), PixelFormat::kRgb8);
  EXPECT_GT(*Psnr(*decoded, image), 30.0);
}

TEST(ImageIo, InMemoryPngRoundTripIsExact) {
  const Image image = MakeNoiseImage(33, 17, PixelFormat::kRgb8);
  const auto bytes = EncodePng(image, 9);
  ASSERT_TRUE(bytes.ok());
  const auto decoded = DecodePng(*bytes);
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  EXPECT_EQ(cv::norm(decoded->mat(), image.mat(), cv::NORM_INF), 0.0);
  EXPECT_EQ(DecodeJpeg(*bytes).error().message(), "cannot decode JPEG data (" + std::to_string(bytes->size()) +
                                                      " bytes): a PNG image, expected a JPEG image");
}

TEST(ImageIo, DecodeJpegRejectsGarbageAndTruncation) {
  const std::vector<uint8_t> garbage = {'<', 'h', 't', 'm', 'l', '>'};
  const auto not_jpeg = DecodeJpeg(garbage);
  ASSERT_FALSE(not_jpeg.ok());
  EXPECT_EQ(not_jpeg.error().code(), ErrorCode::kParse);
  EXPECT_EQ(not_jpeg.error().message(),
            "cannot decode JPEG data (6 bytes): not a JPEG image (first bytes: 3c 68 74 6d)");
  EXPECT_EQ(DecodeJpeg({}).error().message(), "cannot decode JPEG data (0 bytes): empty (0 bytes)");

  const auto bytes = EncodeJpeg(MakeColourImage(64, 64), 90);
  ASSERT_TRUE(bytes.ok());
  const std::vector<uint8_t> truncated(bytes->begin(), bytes->begin() + static_cast<long>(bytes->size() * 9 / 10));
  const auto cut = DecodeJpeg(truncated);
  ASSERT_FALSE(cut.ok());
  EXPECT_EQ(cut.error().message(), "cannot decode JPEG data (" + std::to_string(truncated.size()) +
                                       " bytes): truncated JPEG data (no end-of-image marker)");
  // A stream whose header is broken but which ends properly is still refused.
  std::vector<uint8_t> broken = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x02, 0x12, 0x34, 0xFF, 0xD9};
  const auto header = DecodeJpeg(broken);
  ASSERT_FALSE(header.ok());
  EXPECT_EQ(header.error().code(), ErrorCode::kParse);
  EXPECT_EQ(header.error().message(), "cannot decode JPEG data (10 bytes): corrupt or truncated JPEG data");
}

TEST(ImageIo, MissingFileIsNotFoundAndNamed) {
  const std::string path = testing::TempDir() + "/missing.png";
  const auto image = ReadImage(path);
  ASSERT_FALSE(image.ok());
  EXPECT_EQ(image.error().code(), ErrorCode::kNotFound);
  EXPECT_EQ(image.error().message(), "cannot read image '" + path + "': no such file");
  const std::string dir = testing::TempDir();
  EXPECT_EQ(ReadImage(dir).error().message(), "cannot read image '" + dir + "': not a regular file");
  EXPECT_EQ(ReadDepthMillimetres(path).error().message(), "cannot read depth image '" + path + "': no such file");
}

TEST(ImageIo, UndecodableFilesSayWhy) {
  const std::string dir = testing::TempDir();
  const std::string text = dir + "/notes.png";
  WriteBytes(text, "hello, world");
  const auto not_image = ReadImage(text);
  ASSERT_FALSE(not_image.ok());
  EXPECT_EQ(not_image.error().code(), ErrorCode::kParse);
  EXPECT_EQ(not_image.error().message(),
            "cannot read image '" + text + "': not a PNG or JPEG image (first bytes: 68 65 6c 6c)");

  const std::string empty = dir + "/empty.jpg";
  WriteBytes(empty, "");
  EXPECT_EQ(ReadImage(empty).error().message(), "cannot read image '" + empty + "': empty (0 bytes)");

  // A PNG cut in half: the signature is right, the data is not.
  const std::string good = dir + "/good.png";
  ASSERT_TRUE(WriteImage(good, MakeNoiseImage(64, 64, PixelFormat::kRgb8)).ok());
  const std::string bytes = ReadBytes(good);
  const std::string half = dir + "/half.png";
  WriteBytes(half, bytes.substr(0, bytes.size() / 2));
  const auto truncated = ReadImage(half);
  ASSERT_FALSE(truncated.ok());
  EXPECT_EQ(truncated.error().code(), ErrorCode::kParse);
  EXPECT_EQ(truncated.error().message(), "cannot read image '" + half + "': corrupt or truncated PNG data");
}

TEST(ImageIo, UnknownExtensionIsNamed) {
  const std::string dir = testing::TempDir();
  const Image image(4, 4, PixelFormat::kRgb8);
  const Status bmp = WriteImage(dir + "/out.bmp", image);
  ASSERT_FALSE(bmp.ok());
  EXPECT_EQ(bmp.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(bmp.error().message(),
            "cannot write image '" + dir + "/out.bmp': unknown extension '.bmp' (known: .png, .jpg, .jpeg)");
  EXPECT_EQ(WriteImage(dir + "/out", image).error().message(),
            "cannot write image '" + dir + "/out': no extension to choose the file type (known: .png, .jpg, .jpeg)");
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.bmp"));
}

TEST(ImageIo, WriteRefusesWhatTheFileTypeCannotHold) {
  const std::string dir = testing::TempDir();
  const Status depth_jpeg = WriteImage(dir + "/d.jpg", Image(4, 4, PixelFormat::kDepthMm16));
  ASSERT_FALSE(depth_jpeg.ok());
  EXPECT_EQ(depth_jpeg.error().message(),
            "cannot write image '" + dir + "/d.jpg': JPEG cannot hold a depth_mm16 image (it holds grey8, rgb8)");
  EXPECT_EQ(
      WriteImage(dir + "/f.png", Image(4, 4, PixelFormat::kFloat32)).error().message(),
      "cannot write image '" + dir + "/f.png': PNG cannot hold a float32 image (it holds grey8, rgb8, depth_mm16)");
  EXPECT_EQ(WriteImage(dir + "/e.png", Image()).error().message(),
            "cannot write image '" + dir + "/e.png': the image is empty");
  ImageWriteOptions options;
  options.jpeg_quality = 0;
  EXPECT_EQ(WriteImage(dir + "/q.jpg", Image(4, 4, PixelFormat::kGrey8), options).error().message(),
            "cannot write image '" + dir + "/q.jpg': ImageWriteOptions.jpeg_quality is 0; it must be in 1..100");
  EXPECT_EQ(EncodeJpeg(Image(4, 4, PixelFormat::kGrey8), 101).error().message(),
            "cannot encode JPEG: quality is 101; it must be in 1..100");
  EXPECT_EQ(EncodePng(Image(4, 4, PixelFormat::kGrey8), -1).error().message(),
            "cannot encode PNG: compression is -1; it must be in 0..9");
}

TEST(ImageIo, WriteIntoMissingFolderIsIoErrorAndLeavesNothing) {
  const std::string dir = testing::TempDir();
  const std::string path = dir + "/no/such/folder/out.png";
  const Status status = WriteImage(path, Image(4, 4, PixelFormat::kGrey8));
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kIo);
  EXPECT_EQ(status.error().message(), "cannot write image '" + path + "': cannot open '" + path +
                                          ".partial' for writing: No such file or directory");
}

TEST(ImageIo, FailedWriteKeepsTheOldFile) {
  const std::string path = testing::TempDir() + "/keep.png";
  const Image original = MakeNoiseImage(8, 8, PixelFormat::kGrey8);
  ASSERT_TRUE(WriteImage(path, original).ok());
  ASSERT_FALSE(WriteImage(path, Image(8, 8, PixelFormat::kFloat32)).ok());
  const auto read = ReadImage(path);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(cv::norm(read->mat(), original.mat(), cv::NORM_INF), 0.0);
}

TEST(ImageIo, DepthPngRoundTripIsExact) {
  Image depth(31, 19, PixelFormat::kDepthMm16);
  cv::randu(depth.mat(), cv::Scalar(0), cv::Scalar(65536));
  depth.At<uint16_t>(0, 0) = 0;
  depth.At<uint16_t>(1, 0) = 65535;
  const std::string path = testing::TempDir() + "/depth.png";
  const Status written = WriteDepthMillimetres(path, depth);
  ASSERT_TRUE(written.ok()) << written.error().message();
  const auto read = ReadDepthMillimetres(path);
  ASSERT_TRUE(read.ok()) << read.error().message();
  EXPECT_EQ(read->format(), PixelFormat::kDepthMm16);
  EXPECT_EQ(cv::norm(read->mat(), depth.mat(), cv::NORM_INF), 0.0);
  // WriteImage writes depth the same way; ReadImage reads a 16-bit PNG as 8 bits (the high byte).
  const std::string other = testing::TempDir() + "/depth_via_write_image.png";
  ASSERT_TRUE(WriteImage(other, depth).ok());
  EXPECT_EQ(cv::norm(ReadDepthMillimetres(other)->mat(), depth.mat(), cv::NORM_INF), 0.0);
  const auto eight_bit = ReadImage(other);
  ASSERT_TRUE(eight_bit.ok());
  EXPECT_EQ(eight_bit->format(), PixelFormat::kGrey8);
  EXPECT_EQ(eight_bit->At<uint8_t>(1, 0), 255);
  // In memory too.
  const auto bytes = EncodePng(depth);
  ASSERT_TRUE(bytes.ok());
  EXPECT_EQ(cv::norm(DecodeDepthPng(*bytes)->mat(), depth.mat(), cv::NORM_INF), 0.0);
}

TEST(ImageIo, DepthReaderNamesWhatTheFileIs) {
  const std::string gt = testing::DataPath("middlebury_aloe/aloeGT.png");
  const auto eight_bit = ReadDepthMillimetres(gt);
  ASSERT_FALSE(eight_bit.ok());
  EXPECT_EQ(eight_bit.error().code(), ErrorCode::kParse);
  EXPECT_EQ(eight_bit.error().message(),
            "cannot read depth image '" + gt + "': an 8-bit grey PNG, expected a 16-bit grey PNG of millimetres");
  const std::string jpeg = testing::DataPath("middlebury_aloe/aloeL.jpg");
  EXPECT_EQ(ReadDepthMillimetres(jpeg).error().message(),
            "cannot read depth image '" + jpeg + "': a JPEG image, expected a 16-bit grey PNG of millimetres");
  const std::string colour = testing::TempDir() + "/colour16.png";
  ASSERT_TRUE(cv::imwrite(colour, cv::Mat(2, 2, CV_16UC3, cv::Scalar(1, 2, 3))));
  EXPECT_EQ(ReadDepthMillimetres(colour).error().message(),
            "cannot read depth image '" + colour + "': a 16-bit colour PNG, expected a 16-bit grey PNG of millimetres");
}

TEST(ImageIo, DepthWriterChecksExtensionAndFormat) {
  const std::string dir = testing::TempDir();
  const Image depth(4, 4, PixelFormat::kDepthMm16);
  EXPECT_EQ(WriteDepthMillimetres(dir + "/d.jpg", depth).error().message(),
            "cannot write depth image '" + dir +
                "/d.jpg': depth is written as 16-bit PNG, so the extension must be '.png', not '.jpg'");
  EXPECT_EQ(WriteDepthMillimetres(dir + "/d", depth).error().message(),
            "cannot write depth image '" + dir +
                "/d': depth is written as 16-bit PNG, so the extension must be '.png', not none");
  EXPECT_EQ(WriteDepthMillimetres(dir + "/d.png", Image(4, 4, PixelFormat::kFloat32)).error().message(),
            "cannot write depth image '" + dir +
                "/d.png': a float32 image is not depth in millimetres (expected "
                "depth_mm16)");
}

TEST(ImageIo, DepthMetresToMillimetresRoundsSaturatesAndMarksUnknown) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float metres[] = {1.2345f, 0.0f, -1.0f, nan, inf, 70.0f, 65.535f, 0.0004f, 0.0016f, 2.0f};
  const cv::Mat values(1, std::size(metres), CV_32FC1, const_cast<float*>(metres));
  const auto depth_mm = DepthMetresToMillimetres(Image(values));
  ASSERT_TRUE(depth_mm.ok()) << depth_mm.error().message();
  EXPECT_EQ(depth_mm->format(), PixelFormat::kDepthMm16);
  const uint16_t expected[] = {1235, 0, 0, 0, 0, 65535, 65535, 1, 2, 2000};
  for (int x = 0; x < static_cast<int>(std::size(expected)); ++x) {
    EXPECT_EQ(depth_mm->At<uint16_t>(x, 0), expected[x]) << "at x = " << x << ", " << metres[x] << " m";
  }
  const auto error = DepthMetresToMillimetres(Image(2, 2, PixelFormat::kDepthMm16));
  ASSERT_FALSE(error.ok());
  EXPECT_EQ(error.error().message(), "DepthMetresToMillimetres: expected a float32 image of metres, got depth_mm16");
}

TEST(ImageIo, DepthMillimetresToMetresMarksUnknownAsNan) {
  Image depth_mm(3, 1, PixelFormat::kDepthMm16);
  depth_mm.At<uint16_t>(0, 0) = 0;
  depth_mm.At<uint16_t>(1, 0) = 1500;
  depth_mm.At<uint16_t>(2, 0) = 65535;
  const auto depth_m = DepthMillimetresToMetres(depth_mm);
  ASSERT_TRUE(depth_m.ok());
  EXPECT_EQ(depth_m->format(), PixelFormat::kFloat32);
  EXPECT_TRUE(std::isnan(depth_m->At<float>(0, 0)));
  EXPECT_FLOAT_EQ(depth_m->At<float>(1, 0), 1.5f);
  EXPECT_FLOAT_EQ(depth_m->At<float>(2, 0), 65.535f);
  // And back, exactly.
  const auto back = DepthMetresToMillimetres(*depth_m);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(cv::norm(back->mat(), depth_mm.mat(), cv::NORM_INF), 0.0);
  EXPECT_EQ(DepthMillimetresToMetres(Image(1, 1, PixelFormat::kGrey8)).error().message(),
            "DepthMillimetresToMetres: expected a depth_mm16 image, got grey8");
}

TEST(ImageIo, MillimetreRoundTripOfEveryValueIsExact) {
  Image all(65536, 1, PixelFormat::kDepthMm16);
  for (int x = 0; x < 65536; ++x) all.At<uint16_t>(x, 0) = static_cast<uint16_t>(x);
  const auto back = DepthMetresToMillimetres(*DepthMillimetresToMetres(all));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(cv::norm(back->mat(), all.mat(), cv::NORM_INF), 0.0);
}

TEST(ImageWriteOptions, ValidateNamesTheField) {
  ImageWriteOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.png_compression = 10;
  EXPECT_EQ(options.Validate().error().message(), "ImageWriteOptions.png_compression is 10; it must be in 0..9");
  options = {};
  options.jpeg_quality = 101;
  EXPECT_EQ(options.Validate().error().message(), "ImageWriteOptions.jpeg_quality is 101; it must be in 1..100");
}

}  // namespace
}  // namespace presight
