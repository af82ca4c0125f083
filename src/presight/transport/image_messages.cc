#include "presight/transport/image_messages.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <string>

#include "presight/image/image_io.h"

namespace presight::transport {
namespace {

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

}  // namespace

Result<CompressedImageMessage> ToJpegMessage(const Image& image, const Header& header, int quality, JpegChroma chroma) {
  PRESIGHT_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, EncodeJpeg(image, quality, chroma));
  return CompressedImageMessage{header, "jpeg", std::move(bytes)};
}

Result<CompressedImageMessage> ToPngMessage(const Image& image, const Header& header) {
  PRESIGHT_ASSIGN_OR_RETURN(std::vector<uint8_t> bytes, EncodePng(image));
  return CompressedImageMessage{header, "png", std::move(bytes)};
}

Result<Image> DecodeCompressedImage(const CompressedImageMessage& message) {
  const std::string format = Lower(message.format);
  Result<Image> image = Error(ErrorCode::kInvalidArgument, "");
  if (format.find("jpeg") != std::string::npos || format.find("jpg") != std::string::npos) {
    image = DecodeJpeg(message.data);
  } else if (format.find("png") != std::string::npos) {
    image = format.find("16uc1") != std::string::npos || format.find("mono16") != std::string::npos
                ? DecodeDepthPng(message.data)
                : DecodePng(message.data);
  } else {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("CompressedImage format '{}' is neither JPEG nor PNG", message.format));
  }
  if (!image) return image.error().WithContext(fmt::format("CompressedImage of format '{}'", message.format));
  return image;
}

Result<ImageMessage> ToImageMessage(const Image& image, const Header& header) {
  if (image.empty()) return Error(ErrorCode::kInvalidArgument, "cannot make an Image message of an empty image");
  ImageMessage message;
  message.header = header;
  switch (image.format()) {
    case PixelFormat::kGrey8: message.encoding = "mono8"; break;
    case PixelFormat::kRgb8: message.encoding = "rgb8"; break;
    case PixelFormat::kDepthMm16: message.encoding = "16UC1"; break;
    case PixelFormat::kFloat32: message.encoding = "32FC1"; break;
    default:
      return Error(ErrorCode::kInvalidArgument,
                   fmt::format("an Image message cannot hold pixel format {}", PixelFormatName(image.format())));
  }
  const int bytes_per_pixel = BytesPerPixel(message.encoding);
  message.width = static_cast<uint32_t>(image.width());
  message.height = static_cast<uint32_t>(image.height());
  message.step = message.width * static_cast<uint32_t>(bytes_per_pixel);
  message.is_bigendian = false;
  message.data.resize(static_cast<std::size_t>(message.step) * message.height);
  const cv::Mat mat = image.mat();
  for (int y = 0; y < image.height(); ++y) {
    std::memcpy(message.data.data() + static_cast<std::size_t>(y) * message.step, mat.ptr(y), message.step);
  }
  return message;
}

Result<Image> FromImageMessage(const ImageMessage& message) {
  PRESIGHT_TRY(Validate(message));
  PixelFormat format = PixelFormat::kGrey8;
  bool swap_red_blue = false;
  if (message.encoding == "mono8") {
    format = PixelFormat::kGrey8;
  } else if (message.encoding == "rgb8" || message.encoding == "bgr8") {
    format = PixelFormat::kRgb8;
    swap_red_blue = message.encoding == "bgr8";
  } else if (message.encoding == "16UC1" || message.encoding == "mono16") {
    format = PixelFormat::kDepthMm16;
  } else if (message.encoding == "32FC1") {
    format = PixelFormat::kFloat32;
  } else {
    return Error(ErrorCode::kInvalidArgument,
                 fmt::format("Image message encoding '{}' has no presight pixel format", message.encoding));
  }
  const int width = static_cast<int>(message.width);
  const int height = static_cast<int>(message.height);
  Image image(width, height, format);
  cv::Mat mat = image.mat();
  const std::size_t row_bytes = static_cast<std::size_t>(width) * BytesPerPixel(message.encoding);
  for (int y = 0; y < height; ++y) {
    uint8_t* row = mat.ptr(y);
    std::memcpy(row, message.data.data() + static_cast<std::size_t>(y) * message.step, row_bytes);
    if (message.is_bigendian && format == PixelFormat::kDepthMm16) {
      for (std::size_t i = 0; i + 1 < row_bytes; i += 2) std::swap(row[i], row[i + 1]);
    } else if (message.is_bigendian && format == PixelFormat::kFloat32) {
      for (std::size_t i = 0; i + 3 < row_bytes; i += 4) {
        std::swap(row[i], row[i + 3]);
        std::swap(row[i + 1], row[i + 2]);
      }
    }
    if (swap_red_blue) {
      for (std::size_t i = 0; i + 2 < row_bytes; i += 3) std::swap(row[i], row[i + 2]);
    }
  }
  return image;
}

}  // namespace presight::transport
