// Images in messages: presight's Image (image.h, R, G, B in memory) to and from sensor_msgs/Image and
// sensor_msgs/CompressedImage with JPEG or PNG bytes (image_io.h does the coding).
#pragma once

#include "presight/image/image.h"
#include "presight/image/image_io.h"
#include "presight/transport/messages.h"
#include "presight/util/status.h"

namespace presight::transport {

// A kGrey8 or kRgb8 image as a CompressedImage of format "jpeg" at `quality` 1..100, its colour at half
// resolution (4:2:0) or full (4:4:4; any JPEG decoder reads both). Errors as EncodeJpeg
// (kInvalidArgument for another format, an empty image or a quality out of range).
Result<CompressedImageMessage> ToJpegMessage(const Image& image, const Header& header, int quality = 90,
                                             JpegChroma chroma = JpegChroma::kSubsampled);
// A kGrey8, kRgb8 or kDepthMm16 image as a lossless CompressedImage of format "png".
Result<CompressedImageMessage> ToPngMessage(const Image& image, const Header& header);
// Decodes a CompressedImage whose format names JPEG ("jpeg", "jpg", or ROS's "rgb8; jpeg compressed
// bgr8") or PNG. Errors: kInvalidArgument for another format (naming it); kParse for corrupt bytes.
Result<Image> DecodeCompressedImage(const CompressedImageMessage& message);

// An image as a raw sensor_msgs/Image: kGrey8 -> "mono8", kRgb8 -> "rgb8", kDepthMm16 -> "16UC1",
// kFloat32 -> "32FC1", rows packed (step = width x bytes per pixel), little-endian. Error
// kInvalidArgument for other formats or an empty image.
Result<ImageMessage> ToImageMessage(const Image& image, const Header& header);
// A raw sensor_msgs/Image as an Image: "mono8", "rgb8", "bgr8" (reordered to R, G, B), "16UC1" or
// "mono16", "32FC1"; big-endian multi-byte data is byte-swapped. Errors: the message's Validate error,
// kInvalidArgument for the encodings "rgba8" and "bgra8" (no such Image format).
Result<Image> FromImageMessage(const ImageMessage& message);

}  // namespace presight::transport
