#include "presight/image/image_io.h"

// libjpeg needs <cstdio> before it.
#include <csetjmp>
#include <cstdio>
#include <cstdlib>

#include <jpeglib.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string_view>

namespace presight {
namespace {

// The kinds of encoded image presight reads and writes, recognized by their first bytes.
enum class Container { kPng, kJpeg };

std::string_view ContainerName(Container container) {
  return container == Container::kPng ? "PNG" : "JPEG";
}

std::optional<Container> Sniff(std::span<const uint8_t> bytes) {
  static constexpr uint8_t kPngSignature[] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (bytes.size() >= sizeof(kPngSignature) &&
      std::equal(std::begin(kPngSignature), std::end(kPngSignature), bytes.begin())) {
    return Container::kPng;
  }
  if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) return Container::kJpeg;
  return std::nullopt;
}

// "3c 68 74 6d", the first few bytes of unrecognized data, so that a person can tell what it was.
std::string FirstBytesText(std::span<const uint8_t> bytes) {
  std::string text;
  for (std::size_t i = 0; i < std::min<std::size_t>(bytes.size(), 4); ++i) {
    char hex[4];
    std::snprintf(hex, sizeof(hex), "%02x", bytes[i]);
    if (!text.empty()) text += ' ';
    text += hex;
  }
  return text;
}

// libjpeg decodes a truncated stream into a partly grey image with only a warning; a JPEG stream ends
// with the end-of-image marker FF D9, so its absence means the data was cut short.
bool HasJpegEndMarker(std::span<const uint8_t> bytes) {
  for (std::size_t i = bytes.size(); i >= 4; --i) {
    if (bytes[i - 2] == 0xFF && bytes[i - 1] == 0xD9) return true;
  }
  return false;
}

// "an 8-bit grey", "a 16-bit colour" ... for what a PNG actually holds.
std::string DescribeDecoded(const cv::Mat& mat) {
  const int bits = mat.depth() == CV_16U ? 16 : 8;
  const std::string bits_text = std::to_string(bits) + "-bit ";
  const char* article = bits == 8 ? "an " : "a ";
  switch (mat.channels()) {
    case 1: return article + bits_text + "grey";
    case 2: return article + bits_text + "grey-with-alpha";
    case 3: return article + bits_text + "colour";
    default: return article + bits_text + "colour-with-alpha";
  }
}

// What a decode may return.
enum class Decoded {
  kEightBit,  // kGrey8 or kRgb8, from PNG or JPEG (alpha dropped, 16 bits reduced to 8)
  kDepth,     // kDepthMm16 from a 16-bit grey PNG only
};

// Decodes `bytes`, which must be one of `allowed` (PNG, JPEG or both). `prefix` starts every message,
// e.g. "cannot read image 'a.png'"; `expected` says what was wanted, e.g. "a PNG or JPEG image".
Result<Image> Decode(std::span<const uint8_t> bytes, Decoded decoded, bool allow_png, bool allow_jpeg,
                     const std::string& prefix, std::string_view expected) {
  if (bytes.empty()) return Error(ErrorCode::kParse, prefix + ": empty (0 bytes)");
  const std::optional<Container> container = Sniff(bytes);
  if (!container) {
    return Error(ErrorCode::kParse,
                 prefix + ": not " + std::string(expected) + " (first bytes: " + FirstBytesText(bytes) + ")");
  }
  if ((*container == Container::kPng && !allow_png) || (*container == Container::kJpeg && !allow_jpeg)) {
    return Error(ErrorCode::kParse, prefix + ": a " + std::string(ContainerName(*container)) + " image, expected " +
                                        std::string(expected));
  }
  if (*container == Container::kJpeg && !HasJpegEndMarker(bytes)) {
    return Error(ErrorCode::kParse, prefix + ": truncated JPEG data (no end-of-image marker)");
  }
  const int flags =
      decoded == Decoded::kDepth ? cv::IMREAD_UNCHANGED : cv::IMREAD_ANYCOLOR | cv::IMREAD_IGNORE_ORIENTATION;
  cv::Mat mat;
  try {
    // imdecode does not write to its input; the cast only satisfies the cv::Mat constructor.
    const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<uint8_t*>(bytes.data()));
    mat = cv::imdecode(encoded, flags);
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kParse,
                 prefix + ": the " + std::string(ContainerName(*container)) + " decoder failed: " + e.what());
  }
  if (mat.empty()) {
    return Error(ErrorCode::kParse,
                 prefix + ": corrupt or truncated " + std::string(ContainerName(*container)) + " data");
  }
  if (decoded == Decoded::kDepth) {
    if (mat.type() != CV_16UC1) {
      return Error(ErrorCode::kParse, prefix + ": " + DescribeDecoded(mat) + " PNG, expected " + std::string(expected));
    }
    return Image(std::move(mat));
  }
  if (mat.type() != CV_8UC1 && mat.type() != CV_8UC3) {
    return Error(ErrorCode::kInternal,
                 prefix + ": the decoder returned an unexpected " + CvTypeName(mat.type()) + " matrix");
  }
  return Image::FromBgrMat(mat);
}

// Encodes `image` as `container`; `prefix` starts every message.
Result<std::vector<uint8_t>> Encode(const Image& image, Container container, const ImageWriteOptions& options,
                                    const std::string& prefix) {
  if (const Status valid = options.Validate(); !valid.ok()) return valid.error().WithContext(prefix);
  if (image.empty()) return Error(ErrorCode::kInvalidArgument, prefix + ": the image is empty");
  const PixelFormat format = image.format();
  const bool holds = format == PixelFormat::kGrey8 || format == PixelFormat::kRgb8 ||
                     (container == Container::kPng && format == PixelFormat::kDepthMm16);
  if (!holds) {
    const char* known = container == Container::kPng ? "grey8, rgb8, depth_mm16" : "grey8, rgb8";
    return Error(ErrorCode::kInvalidArgument, prefix + ": " + std::string(ContainerName(container)) +
                                                  " cannot hold a " + std::string(PixelFormatName(format)) +
                                                  " image (it holds " + known + ")");
  }
  std::vector<int> parameters;
  if (container == Container::kPng) {
    parameters = {cv::IMWRITE_PNG_COMPRESSION, options.png_compression};
  } else {
    parameters = {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality};
  }
  std::vector<uchar> bytes;
  try {
    const char* extension = container == Container::kPng ? ".png" : ".jpg";
    if (!cv::imencode(extension, image.ToBgrMat(), bytes, parameters)) {
      return Error(ErrorCode::kInternal, prefix + ": the " + std::string(ContainerName(container)) + " encoder failed");
    }
  } catch (const cv::Exception& e) {
    return Error(ErrorCode::kInternal,
                 prefix + ": the " + std::string(ContainerName(container)) + " encoder failed: " + e.what());
  }
  return std::vector<uint8_t>(bytes.begin(), bytes.end());
}

Result<std::vector<uint8_t>> ReadFileBytes(const std::string& path, const std::string& prefix) {
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) return Error(ErrorCode::kNotFound, prefix + ": no such file");
  if (!std::filesystem::is_regular_file(status)) return Error(ErrorCode::kNotFound, prefix + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error(ErrorCode::kIo, prefix + ": cannot open it: " + std::strerror(errno));
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return Error(ErrorCode::kIo, prefix + ": reading failed: " + std::strerror(errno));
  return bytes;
}

// Writes `bytes` to "<path>.partial", then renames it to `path`.
Status WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes, const std::string& prefix) {
  const std::string partial = path + ".partial";
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (!out) {
      return Error(ErrorCode::kIo, prefix + ": cannot open '" + partial + "' for writing: " + std::strerror(errno));
    }
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ignored;
      std::filesystem::remove(partial, ignored);
      return Error(ErrorCode::kIo, prefix + ": writing '" + partial + "' failed: " + std::strerror(errno));
    }
  }
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(partial, ignored);
    return Error(ErrorCode::kIo, prefix + ": cannot rename '" + partial + "' to it: " + ec.message());
  }
  return OkStatus();
}

// The extension of `path` in lower case, with its dot ("" when there is none).
std::string LowerExtension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string Quoted(const std::string& path) {
  return "'" + path + "'";
}

std::string BytesText(std::span<const uint8_t> bytes) {
  return "(" + std::to_string(bytes.size()) + " bytes)";
}

constexpr std::string_view kDepthPngText = "a 16-bit grey PNG of millimetres";

}  // namespace

Status ImageWriteOptions::Validate() const {
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    return Error(ErrorCode::kInvalidArgument,
                 "ImageWriteOptions.jpeg_quality is " + std::to_string(jpeg_quality) + "; it must be in 1..100");
  }
  if (png_compression < 0 || png_compression > 9) {
    return Error(ErrorCode::kInvalidArgument,
                 "ImageWriteOptions.png_compression is " + std::to_string(png_compression) + "; it must be in 0..9");
  }
  return OkStatus();
}

Result<Image> ReadImage(const std::string& path) {
  const std::string prefix = "cannot read image " + Quoted(path);
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes, ReadFileBytes(path, prefix));
  return Decode(bytes, Decoded::kEightBit, true, true, prefix, "a PNG or JPEG image");
}

Status WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options) {
  const std::string prefix = "cannot write image " + Quoted(path);
  const std::string extension = LowerExtension(path);
  Container container = Container::kPng;
  if (extension == ".png") {
    container = Container::kPng;
  } else if (extension == ".jpg" || extension == ".jpeg") {
    container = Container::kJpeg;
  } else if (extension.empty()) {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + ": no extension to choose the file type (known: .png, .jpg, .jpeg)");
  } else {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + ": unknown extension '" + extension + "' (known: .png, .jpg, .jpeg)");
  }
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes, Encode(image, container, options, prefix));
  return WriteFileBytes(path, bytes, prefix);
}

Result<Image> ReadDepthMillimetres(const std::string& path) {
  const std::string prefix = "cannot read depth image " + Quoted(path);
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes, ReadFileBytes(path, prefix));
  return Decode(bytes, Decoded::kDepth, true, false, prefix, kDepthPngText);
}

Status WriteDepthMillimetres(const std::string& path, const Image& depth_mm, const ImageWriteOptions& options) {
  const std::string prefix = "cannot write depth image " + Quoted(path);
  const std::string extension = LowerExtension(path);
  if (extension != ".png") {
    return Error(ErrorCode::kInvalidArgument,
                 prefix + ": depth is written as 16-bit PNG, so the extension must be '.png', not " +
                     (extension.empty() ? std::string("none") : "'" + extension + "'"));
  }
  if (depth_mm.format() != PixelFormat::kDepthMm16) {
    return Error(ErrorCode::kInvalidArgument, prefix + ": a " + std::string(PixelFormatName(depth_mm.format())) +
                                                  " image is not depth in millimetres (expected depth_mm16)");
  }
  PRESIGHT_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes, Encode(depth_mm, Container::kPng, options, prefix));
  return WriteFileBytes(path, bytes, prefix);
}

Result<Image> DepthMetresToMillimetres(const Image& depth_m) {
  if (depth_m.format() != PixelFormat::kFloat32) {
    return Error(ErrorCode::kInvalidArgument, "DepthMetresToMillimetres: expected a float32 image of metres, got " +
                                                  std::string(PixelFormatName(depth_m.format())));
  }
  Image depth_mm(depth_m.width(), depth_m.height(), PixelFormat::kDepthMm16);
  for (int y = 0; y < depth_m.height(); ++y) {
    const float* in = depth_m.Row<float>(y);
    uint16_t* out = depth_mm.Row<uint16_t>(y);
    for (int x = 0; x < depth_m.width(); ++x) {
      const double millimetres = static_cast<double>(in[x]) * 1000.0;
      if (!(millimetres > 0.0) || !std::isfinite(millimetres)) {
        out[x] = 0;
      } else if (millimetres >= 65534.5) {
        out[x] = 65535;
      } else {
        out[x] = static_cast<uint16_t>(std::max(1L, std::lround(millimetres)));
      }
    }
  }
  return depth_mm;
}

Result<Image> DepthMillimetresToMetres(const Image& depth_mm) {
  if (depth_mm.format() != PixelFormat::kDepthMm16) {
    return Error(ErrorCode::kInvalidArgument, "DepthMillimetresToMetres: expected a depth_mm16 image, got " +
                                                  std::string(PixelFormatName(depth_mm.format())));
  }
  Image depth_m(depth_mm.width(), depth_mm.height(), PixelFormat::kFloat32);
  for (int y = 0; y < depth_mm.height(); ++y) {
    const uint16_t* in = depth_mm.Row<uint16_t>(y);
    float* out = depth_m.Row<float>(y);
    for (int x = 0; x < depth_mm.width(); ++x) {
      out[x] = in[x] == 0 ? std::nanf("") : static_cast<float>(in[x]) / 1000.0f;
    }
  }
  return depth_m;
}

namespace {

// libjpeg reports a fatal error through error_exit, which must not return: back to the setjmp. All
// the encoder's state lives on the heap, so none of it is indeterminate after the longjmp.
struct JpegEncoder {
  jpeg_compress_struct info{};
  jpeg_error_mgr errors{};
  std::jmp_buf back;
  char message[JMSG_LENGTH_MAX] = {};
  unsigned char* buffer = nullptr;
  unsigned long size = 0;  // NOLINT(runtime/int): libjpeg's type

  ~JpegEncoder() {
    jpeg_destroy_compress(&info);
    std::free(buffer);
  }
};

void JpegErrorExit(j_common_ptr info) {
  auto* encoder = static_cast<JpegEncoder*>(info->client_data);
  (*info->err->format_message)(info, encoder->message);
  std::longjmp(encoder->back, 1);
}

// Colour at full resolution (4:4:4), which OpenCV's encoder cannot be asked for: libjpeg directly.
// Precondition: a non-empty kRgb8 image, quality 1..100.
Result<std::vector<uint8_t>> EncodeJpegFullChroma(const Image& image, int quality) {
  const auto encoder = std::make_unique<JpegEncoder>();
  jpeg_compress_struct& info = encoder->info;
  info.err = jpeg_std_error(&encoder->errors);
  encoder->errors.error_exit = JpegErrorExit;
  info.client_data = encoder.get();
  if (setjmp(encoder->back) != 0) {
    return Error(ErrorCode::kInternal, std::string("cannot encode JPEG: ") + encoder->message);
  }
  jpeg_create_compress(&info);  // keeps err and client_data
  jpeg_mem_dest(&info, &encoder->buffer, &encoder->size);
  info.image_width = static_cast<JDIMENSION>(image.width());
  info.image_height = static_cast<JDIMENSION>(image.height());
  info.input_components = 3;
  info.in_color_space = JCS_RGB;
  jpeg_set_defaults(&info);
  jpeg_set_quality(&info, quality, TRUE);
  for (int c = 0; c < info.num_components; ++c) {
    info.comp_info[c].h_samp_factor = 1;
    info.comp_info[c].v_samp_factor = 1;
  }
  jpeg_start_compress(&info, TRUE);
  while (info.next_scanline < info.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(image.Row<uint8_t>(static_cast<int>(info.next_scanline)));
    jpeg_write_scanlines(&info, &row, 1);
  }
  jpeg_finish_compress(&info);
  return std::vector<uint8_t>(encoder->buffer, encoder->buffer + encoder->size);
}

}  // namespace

Result<std::vector<uint8_t>> EncodeJpeg(const Image& image, int quality, JpegChroma chroma) {
  if (quality < 1 || quality > 100) {
    return Error(ErrorCode::kInvalidArgument,
                 "cannot encode JPEG: quality is " + std::to_string(quality) + "; it must be in 1..100");
  }
  if (chroma == JpegChroma::kFull && !image.empty() && image.format() == PixelFormat::kRgb8) {
    return EncodeJpegFullChroma(image, quality);
  }
  ImageWriteOptions options;
  options.jpeg_quality = quality;
  return Encode(image, Container::kJpeg, options, "cannot encode JPEG");
}

Result<Image> DecodeJpeg(std::span<const uint8_t> bytes) {
  return Decode(bytes, Decoded::kEightBit, false, true, "cannot decode JPEG data " + BytesText(bytes), "a JPEG image");
}

Result<std::vector<uint8_t>> EncodePng(const Image& image, int compression) {
  if (compression < 0 || compression > 9) {
    return Error(ErrorCode::kInvalidArgument,
                 "cannot encode PNG: compression is " + std::to_string(compression) + "; it must be in 0..9");
  }
  ImageWriteOptions options;
  options.png_compression = compression;
  return Encode(image, Container::kPng, options, "cannot encode PNG");
}

Result<Image> DecodePng(std::span<const uint8_t> bytes) {
  return Decode(bytes, Decoded::kEightBit, true, false, "cannot decode PNG data " + BytesText(bytes), "a PNG image");
}

Result<Image> DecodeDepthPng(std::span<const uint8_t> bytes) {
  return Decode(bytes, Decoded::kDepth, true, false, "cannot decode depth PNG data " + BytesText(bytes), kDepthPngText);
}

}  // namespace presight
