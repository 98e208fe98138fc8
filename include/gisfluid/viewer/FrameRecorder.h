#pragma once
/// @file FrameRecorder.h
/// Recording the viewer's frames: numbered PNGs in a folder (--record DIR, key v) and/or an MP4
/// through ffmpeg (--video FILE.mp4). The caller decides which frames are recorded (every N-th);
/// every frame given is written.
///
/// - PNGs: DIR/frame_000001.png, frame_000002.png, ... (the recorded frames in order, so that a
///   video tool reads them as one sequence), each written whole (PngWriter: .partial, rename).
/// - Video: ffmpeg is started in a process group of its own (a Ctrl-C at the terminal reaches
///   gisfluid only, which ends the run after the frame and closes the video properly), reads raw
///   RGB frames on a pipe and writes FILE.mp4.partial (H.264 with libx264, MPEG-4 part 2 where
///   this ffmpeg lacks libx264), renamed to FILE.mp4 by finish(). Until then the partial is
///   registered for a second Ctrl-C to remove (FileGuard.h). A recorder destroyed unfinished (an
///   error) removes it: never a half-written output.
#include <string>
#include <sys/types.h>
#include <vector>

namespace gisfluid::viewer {

/// The full path of @p exe found on $PATH ("" when it is not there, or not executable).
std::string findOnPath(const std::string& exe);

/// Throws InputError naming @p option when ffmpeg is not on $PATH (checked before a run).
void requireFfmpeg(const std::string& option);

class FrameRecorder {
public:
    /// @param dir folder of numbered PNGs ("" none; created when missing)
    /// @param video FILE.mp4 ("" none); @param fps its frame rate
    /// Throws InputError when the folder cannot be made or ffmpeg cannot be started.
    FrameRecorder(const std::string& dir, const std::string& video, int width, int height, double fps);
    ~FrameRecorder();
    FrameRecorder(const FrameRecorder&) = delete;
    FrameRecorder& operator=(const FrameRecorder&) = delete;

    /// One frame, RGBA8, row 0 at the bottom (OpenGL order), of the size given at construction
    /// (another size is skipped, with one note on stderr). Throws InputError when a PNG cannot be
    /// written or ffmpeg has gone.
    void addFrame(const unsigned char* rgba, int width, int height);
    /// Ends the video (ffmpeg finishes, FILE.mp4.partial becomes FILE.mp4). Throws InputError
    /// when ffmpeg failed (the partial is removed). Idempotent.
    void finish();

    long frames() const { return m_frames; }
    const std::string& dir() const { return m_dir; }  ///< as absolute path
    const std::string& video() const { return m_video; }
    const std::string& codec() const { return m_codec; }

private:
    void abortVideo();
    std::string m_dir, m_video, m_partial, m_codec;
    int m_width, m_height;
    long m_frames = 0;
    int m_pipe = -1;
    pid_t m_pid = -1;
    bool m_sizeNoted = false;
    std::vector<unsigned char> m_rgb;
    struct Registration;
    Registration* m_registration = nullptr;
};

}  // namespace gisfluid::viewer
