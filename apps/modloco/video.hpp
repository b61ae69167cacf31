#pragma once
// modloco view --video: the replay page played frame by frame in headless Chromium, encoded by ffmpeg.
#include <filesystem>
#include <functional>
#include <string>

namespace modloco::cli {

struct VideoSettings {
  std::filesystem::path out;  ///< the video file; its extension picks the format (video_format)
  double fps = 30;            ///< frames per second of video (1/s)
  double speed = 4;           ///< simulated seconds shown per second of video, as the page's speed control
  int width = 1280;           ///< frame size (px), even
  int height = 720;
  double from = 0;            ///< the part of the page's timeline to show (s)
  double to = 0;
};

/// "mp4", "webm" or "gif" for a file name ending in .mp4, .webm or .gif (any case); "" for anything else
std::string video_format(const std::filesystem::path& out);

/// the programs the export needs, found on PATH; `missing` names those not found (empty when both are there)
struct VideoTools {
  std::string chromium, ffmpeg, missing;
};
VideoTools find_video_tools();

/// number of frames a video of settings has: one every speed / fps simulated seconds from `from` to `to`
long video_frames(const VideoSettings& settings);

/// renders `page` (replay_html's output) in headless Chromium at every frame time and pipes the screenshots to
/// ffmpeg, which writes settings.out atomically (a partial file is removed). `progress(done, total)` is called
/// after each frame. Throws std::runtime_error saying which step failed.
void export_video(const std::string& page, const VideoSettings& settings, const VideoTools& tools,
                  const std::function<void(long, long)>& progress);

}  // namespace modloco::cli
