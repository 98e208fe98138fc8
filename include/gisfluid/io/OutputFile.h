#pragma once
/// @file OutputFile.h
/// Output files are written whole or not at all: the text goes to "<path>.partial" in the same
/// folder and is renamed over <path> only when every byte is on disk, so a crash, a full disk or
/// a bad path never leaves a half-written file.
#include <string>

namespace gisfluid::io {

/// Throws InputError naming the path when the folder does not exist or cannot be written.
void writeFileAtomically(const std::string& path, const std::string& contents);

/// Checks before a run that `path` can be written: its folder exists, is a folder and is
/// writable, and the path itself is not a folder. Throws InputError naming the path.
void checkOutputPath(const std::string& path);

}  // namespace gisfluid::io
