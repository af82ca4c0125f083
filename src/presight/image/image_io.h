// Image files and in-memory image coding: PNG and JPEG, colour in R, G, B order, depth in millimetres.
//
// Files are where images enter presight from outside, so nothing here aborts on a bad file: every failure
// is an Error that names the file (or the byte buffer) and says what was wrong with it:
//
//   kNotFound  the file does not exist (or is not a regular file)
//   kIo        the operating system refused to read or write it
//   kParse     the bytes are not a PNG or JPEG image, or the image in them is corrupt or truncated
//   kInvalidArgument  the request is wrong: an unknown extension, a format the file type cannot hold,
//                     an option out of range
//
// Colour: files store R, G, B; OpenCV's codecs work in B, G, R; the functions here convert, so an Image
// in memory is always R, G, B (image.h). Grey files read as kGrey8, colour files as kRgb8; an alpha
// channel is dropped and 16-bit colour or grey files are reduced to 8 bits (the high byte), except by
// ReadDepthMillimetres, which reads 16-bit grey PNG exactly.
//
// Depth follows ROS REP 118: a 16-bit PNG of depths in millimetres, 0 = no measurement; in memory also
// kFloat32 depth in metres, NaN = no measurement. DepthMetresToMillimetres and DepthMillimetresToMetres
// convert between the two.
//
// Writing is atomic: the image is encoded in memory, written to "<path>.partial" and renamed over
// `path`, so a failed write never leaves a half-written file in place of a good one.
//
// EXIF orientation tags are ignored: pixels are returned as stored, as the camera delivered them, so
// that they stay consistent with its calibration.
//
// Coding uses OpenCV's imgcodecs (libpng, libjpeg-turbo).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "presight/image/image.h"
#include "presight/util/status.h"

namespace presight {

// Options for WriteImage and the encoders.
struct ImageWriteOptions {
  // JPEG quality, 1 (smallest file) to 100 (best image).
  int jpeg_quality = 95;
  // PNG zlib compression level, 0 (none, fastest) to 9 (smallest file). Lossless at every level.
  int png_compression = 3;

  // OK, or kInvalidArgument naming the field, its value and the allowed range, e.g.
  // "ImageWriteOptions.jpeg_quality is 0; it must be in 1..100".
  Status Validate() const;
};

// Reads a PNG or JPEG file (recognized by its content, not its extension). Returns kGrey8 for a grey
// file and kRgb8 for a colour one (see above for alpha and 16-bit files). Every message starts with
// "cannot read image '<path>': " and goes on with what was wrong:
//   kNotFound  "no such file", "not a regular file"
//   kIo        "cannot open it: <reason>", "reading failed: <reason>"
//   kParse     "empty (0 bytes)", "not a PNG or JPEG image (first bytes: 3c 68 74 6d)",
//              "corrupt or truncated PNG data", "corrupt or truncated JPEG data",
//              "truncated JPEG data (no end-of-image marker)"
Result<Image> ReadImage(const std::string& path);

// Writes `image` to `path`; the file type comes from the extension, case-insensitive: ".png" (kGrey8,
// kRgb8, or kDepthMm16 as a 16-bit grey PNG) or ".jpg"/".jpeg" (kGrey8, kRgb8; lossy, at
// options.jpeg_quality). Errors: kInvalidArgument for an unknown or missing extension (naming it and
// the known ones), an empty image, a format the file type cannot hold (naming both) or invalid options;
// kIo when the file cannot be written (naming it).
Status WriteImage(const std::string& path, const Image& image, const ImageWriteOptions& options = {});

// Reads a 16-bit single-channel PNG of depths in millimetres (0 = no measurement) into a kDepthMm16
// image, bit-exact. Errors as ReadImage (starting "cannot read depth image '<path>': "), plus kParse
// when the file is a PNG of another kind or a JPEG, naming what it is: "an 8-bit grey PNG, expected a
// 16-bit grey PNG of millimetres".
Result<Image> ReadDepthMillimetres(const std::string& path);
// Writes a kDepthMm16 image as a 16-bit grey PNG. Errors: kInvalidArgument when `path` does not end in
// ".png" or `depth_mm` is not kDepthMm16; kIo as WriteImage.
Status WriteDepthMillimetres(const std::string& path, const Image& depth_mm, const ImageWriteOptions& options = {});

// kFloat32 depth in metres -> kDepthMm16 depth in millimetres, per pixel: NaN, infinite, zero and
// negative depths become 0 (no measurement); other depths are rounded to the nearest millimetre, at
// least 1 (a measured depth never becomes "no measurement") and saturated at 65535 (65.535 m).
// Error kInvalidArgument when `depth_m` is not kFloat32.
Result<Image> DepthMetresToMillimetres(const Image& depth_m);
// kDepthMm16 depth in millimetres -> kFloat32 depth in metres: d / 1000, and 0 becomes NaN.
// Error kInvalidArgument when `depth_mm` is not kDepthMm16.
Result<Image> DepthMillimetresToMetres(const Image& depth_mm);

// How a JPEG image holds colour: the chroma at half resolution each way (4:2:0, the codec's usual
// default and the smaller file) or at full resolution (4:4:4: colour edges as sharp as the luma's,
// about a third more bytes at quality 95).
enum class JpegChroma { kSubsampled, kFull };

// Encodes a kGrey8 or kRgb8 image as JPEG bytes, `quality` 1..100. Errors: kInvalidArgument for
// another format, an empty image or a quality out of range.
Result<std::vector<uint8_t>> EncodeJpeg(const Image& image, int quality = 90,
                                        JpegChroma chroma = JpegChroma::kSubsampled);
// Decodes JPEG bytes into kGrey8 or kRgb8. Errors: kParse when the bytes are not a JPEG image or are
// corrupt or truncated (the message gives the byte count; callers add where the bytes came from with
// Error::WithContext).
Result<Image> DecodeJpeg(std::span<const uint8_t> bytes);

// Encodes a kGrey8, kRgb8 or kDepthMm16 (as a 16-bit grey PNG) image as PNG bytes, lossless;
// `compression` 0..9. Errors as EncodeJpeg.
Result<std::vector<uint8_t>> EncodePng(const Image& image, int compression = 3);
// Decodes PNG bytes as ReadImage decodes a PNG file: kGrey8 or kRgb8. Errors: kParse as DecodeJpeg.
Result<Image> DecodePng(std::span<const uint8_t> bytes);
// Decodes the bytes of a 16-bit grey PNG of millimetres into kDepthMm16, bit-exact. Errors: kParse as
// DecodePng, and when the PNG is of another kind (naming it).
Result<Image> DecodeDepthPng(std::span<const uint8_t> bytes);

}  // namespace presight
