#pragma once
/// @file FileGuard.h
/// Nothing lost: the files a run reads and writes, checked together before the first step.
///
/// - An input that exists but is not a regular file (a FIFO would block, a device reads
///   forever, a folder is no file) is refused by name before it is opened.
/// - Text inputs (scenes, hydrographs) are read whole with a size limit.
/// - Every output path is resolved (its folder's real path, and where the file exists its
///   device and inode) and compared with every input and every other output, the numbered
///   `--every` names included; an existing output that is not a regular file is refused, so
///   nothing is ever renamed over a device, a FIFO or a folder.
/// - The `.partial` files the atomic writers use are registered while they exist, so that a
///   second Ctrl-C can remove them from the signal handler (removePartialFilesNow()).
#include <cstddef>
#include <string>
#include <vector>

namespace gisfluid::io {

/// Throws InputError naming @p what and @p path when the path exists and is not a regular
/// file (after symbolic links). A path that does not exist is left to the reader, whose message
/// says so (GDAL also opens virtual paths such as /vsizip/... and subdatasets).
void checkInputFile(const std::string& what, const std::string& path);

/// Reads a whole text input of at most @p maxBytes. Throws InputError naming @p what and the
/// path for a missing file, a non-regular file, a file that is too large or a read error.
std::string readTextInput(const std::string& what, const std::string& path, std::size_t maxBytes);

/// Human-readable byte counts for messages ("16 MiB").
std::string formatBytes(std::size_t bytes);

/// The run's inputs and outputs, checked together (check()) before the first step.
class RunFiles {
public:
    /// An input file the run reads. @p what names it in messages, e.g. "terrain.dem".
    void addInput(const std::string& what, const std::string& path);

    /// An output file. @p option names it in messages ("--stats"); @p extensions are the
    /// accepted endings, lower case with the dot (".json"). With @p every > 0 the file is also
    /// (or only) written as numbered copies "stem_NNNNNN.ext" (numberedPath()), which must clash
    /// with nothing either.
    void addOutput(const std::string& option, const std::string& path, std::vector<std::string> extensions,
                   long every = 0);

    /// A folder of numbered frames "DIR/<stem>_NNNNNN<ext>" (--record). The folder may exist
    /// (then it must be a writable folder) or be creatable (its parent a writable folder); it must
    /// not hold an input, and none of its numbered names may be another output.
    void addOutputFolder(const std::string& option, const std::string& dir, const std::string& stem,
                         const std::string& ext);

    /// Throws InputError with one message naming the option(s) and the file for: an empty path,
    /// a wrong extension, a path that exists and is not a regular file, a folder that is missing,
    /// not a folder or not writable, an output that is an input (same path, alias, symbolic or
    /// hard link) or another output (the numbered names included). Creates nothing.
    void check() const;

private:
    struct Input {
        std::string what, path;
    };
    struct Output {
        std::string option, path;
        std::vector<std::string> extensions;
        long every;
    };
    std::vector<Input> m_inputs;
    std::vector<Output> m_outputs;
    struct Folder {
        std::string option, dir, stem, ext;
    };
    std::vector<Folder> m_folders;
};

/// While it lives, @p path (a ".partial" file being written) is removed by removePartialFilesNow().
class PartialFileRegistration {
public:
    explicit PartialFileRegistration(const std::string& path);
    ~PartialFileRegistration();
    PartialFileRegistration(const PartialFileRegistration&) = delete;
    PartialFileRegistration& operator=(const PartialFileRegistration&) = delete;

private:
    int m_slot = -1;
};

/// Unlinks every registered ".partial" file. Async-signal-safe: a signal handler may call it.
void removePartialFilesNow();

/// Prepares "<path>.partial" for a writer that opens it by name (GDAL): a stale regular file or
/// link of that name is removed; anything else there (a folder, a FIFO, a device) throws
/// InputError naming @p path. Returns the partial's name.
std::string preparePartialPath(const std::string& path);

}  // namespace gisfluid::io
