// The sRGB transfer function (IEC 61966-2-1): 8-bit images hold sRGB-encoded values, reflectance and
// radiance are linear.
#pragma once

namespace presight {

// Decodes one sRGB value to linear; the argument is clamped to [0, 1].
float SrgbToLinear(float encoded);
// Encodes one linear value to sRGB; the argument is clamped to [0, 1].
float LinearToSrgb(float linear);

}  // namespace presight
