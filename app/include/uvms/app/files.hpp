#pragma once
/// @file Whole-file output, written completely or not at all (temp + rename). No
/// dependency but the standard library: the science tools and the DDS runtime both use it.
#include <string>

namespace uvms::io {

/// Writes text to "<path>.tmp" and renames it to path. Throws std::runtime_error.
void writeFileAtomic(const std::string& path, const std::string& text);

}  // namespace uvms::io
