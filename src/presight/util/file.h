// Whole-file reading and atomic writing.
#pragma once

#include <string>
#include <string_view>

#include "presight/util/status.h"

namespace presight {

// Writes `text` to `path` atomically: a temporary file beside it, fsync, rename, and fsync of the
// folder. kIo with the path and the system's reason on failure; the file at `path` is then unchanged.
// A replaced file keeps its mode; a new one gets rw-r--r--.
Status WriteFileAtomically(const std::string& path, std::string_view text);

// The whole contents of `path`. kNotFound when it does not exist, kIo when it cannot be read (both
// name the path and the system's reason).
Result<std::string> ReadFileText(const std::string& path);

}  // namespace presight
