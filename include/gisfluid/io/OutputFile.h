#pragma once
/// @file OutputFile.h
/// Output files are written whole or not at all: the bytes go to "<path>.partial" in the same
/// folder and are renamed over <path> only when every byte is on disk, so a crash, a full disk,
/// a bad path or Ctrl-C never leaves a half-written file. Nothing is ever renamed over a path that
/// is not a regular file (a device, a FIFO, a folder), and the partial is never written through a
/// link (FileGuard.h checks the paths against the inputs before the run).
#include <string>

namespace gisfluid::io {

/// Throws InputError naming the path when it cannot be written whole.
void writeFileAtomically(const std::string& path, const std::string& contents);

/// Renames the finished @p partial over @p path, unless @p path exists and is not a regular file
/// (or a link to one): then the partial is removed and InputError names the path.
void commitPartialFile(const std::string& partial, const std::string& path);

}  // namespace gisfluid::io
