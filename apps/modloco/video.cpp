// The video export drives Chromium over the DevTools protocol on a pipe (--remote-debugging-pipe: requests on
// fd 3, answers on fd 4, each message JSON ended by a NUL byte), so it needs no WebSocket client and no port.
// The page renders one frame per request (window.modlocoCapture in viewer/src/main.js) and Chromium returns a
// PNG screenshot of the whole page, the clock and the readouts included, which goes straight to ffmpeg's stdin.
#include "video.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <vector>

#include "modloco/files.hpp"

namespace modloco::cli {

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "";
  std::size_t at = 0;
  while (at <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', at), dirs.size());
    const std::string dir = dirs.substr(at, end - at);
    at = end + 1;
    if (dir.empty()) continue;
    const std::string file = dir + "/" + name;
    struct stat st {};
    if (::stat(file.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(file.c_str(), X_OK) == 0) return file;
  }
  return "";
}

std::string base64_decode(const std::string& in) {
  std::string out;
  out.reserve(in.size() / 4 * 3);
  unsigned v = 0;
  int bits = 0;
  for (char c : in) {
    int d;
    if (c >= 'A' && c <= 'Z') d = c - 'A';
    else if (c >= 'a' && c <= 'z') d = c - 'a' + 26;
    else if (c >= '0' && c <= '9') d = c - '0' + 52;
    else if (c == '+') d = 62;
    else if (c == '/') d = 63;
    else continue;  // padding
    v = (v << 6) | static_cast<unsigned>(d);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((v >> bits) & 0xff));
    }
  }
  return out;
}

std::string tail_of(const fs::path& log) {
  std::string text;
  try {
    text = read_file(log);
  } catch (const std::exception&) {
    return "";
  }
  if (text.size() > 600) text = "..." + text.substr(text.size() - 600);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.pop_back();
  return text.empty() ? "" : ": " + text;
}

// a child process; killed and reaped by its destructor if still running, so no error path leaves one behind
class Child {
 public:
  // `fds` maps the child's descriptors (first) to ours (second); the rest of its stdio goes to `log`
  Child(const std::vector<std::string>& argv, const std::vector<std::pair<int, int>>& fds, const fs::path& log) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    constexpr std::size_t kMaxFds = 4;
    if (fds.size() > kMaxFds) throw std::logic_error("Child: too many descriptors");
    int targets[kMaxFds], sources[kMaxFds];
    const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int null_fd = ::open("/dev/null", O_RDWR | O_CLOEXEC);
    if (log_fd < 0 || null_fd < 0) throw std::runtime_error("cannot open " + log.string());
    pid_ = ::fork();
    if (pid_ == 0) {
      // only async-signal-safe calls from here on (no allocation). Our ends first move out of the way of the
      // numbers they go to, then into place; dup2 clears close-on-exec on the copies the program gets.
      const std::size_t n = fds.size();
      for (std::size_t i = 0; i < n; ++i) {
        targets[i] = fds[i].first;
        sources[i] = ::fcntl(fds[i].second, F_DUPFD_CLOEXEC, 20);
      }
      ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
      for (std::size_t i = 0; i < n; ++i) ::dup2(sources[i], targets[i]);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    ::close(log_fd);
    ::close(null_fd);
    if (pid_ < 0) throw std::runtime_error("cannot start " + argv[0]);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0 && !wait_for(std::chrono::milliseconds(0))) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  // true when the child has ended within `timeout` (its status in status())
  bool wait_for(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return true;
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_ || r < 0) {
        status_ = r == pid_ ? st : -1;
        pid_ = 0;
        return true;
      }
      if (std::chrono::steady_clock::now() >= until) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  bool succeeded() const { return pid_ == 0 && status_ >= 0 && WIFEXITED(status_) && WEXITSTATUS(status_) == 0; }

 private:
  pid_t pid_ = -1;
  int status_ = -1;
};

struct Pipe {
  int read = -1, write = -1;
  Pipe() {
    int p[2];
    if (::pipe2(p, O_CLOEXEC) != 0) throw std::runtime_error("cannot create a pipe");
    read = p[0];
    write = p[1];
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  ~Pipe() {
    close_read();
    close_write();
  }
  void close_read() {
    if (read >= 0) ::close(read);
    read = -1;
  }
  void close_write() {
    if (write >= 0) ::close(write);
    write = -1;
  }
};

void write_all(int fd, const char* data, std::size_t size, const std::string& what) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error(what + ": the pipe closed");
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

// requests and answers of the DevTools protocol; events (messages without our id) are skipped
class DevTools {
 public:
  DevTools(int to_browser, int from_browser) : out_(to_browser), in_(from_browser) {}

  json call(const std::string& method, const json& params = json::object(), const std::string& session = "",
            std::chrono::seconds timeout = std::chrono::seconds(60)) {
    json msg = {{"id", ++id_}, {"method", method}, {"params", params}};
    if (!session.empty()) msg["sessionId"] = session;
    const std::string text = msg.dump() + '\0';
    write_all(out_, text.data(), text.size(), "chromium (" + method + ")");
    const auto until = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      for (std::size_t nul; (nul = buf_.find('\0')) != std::string::npos;) {
        const json answer = json::parse(buf_.substr(0, nul), nullptr, false);
        buf_.erase(0, nul + 1);
        if (!answer.is_object() || !answer.contains("id") || answer["id"] != id_) continue;
        if (answer.contains("error"))
          throw std::runtime_error("chromium: " + method + ": " + answer["error"].value("message", "error"));
        return answer.value("result", json::object());
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - std::chrono::steady_clock::now());
      if (left.count() <= 0) throw std::runtime_error("chromium: no answer to " + method + " in time");
      pollfd p{in_, POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(left.count()));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) continue;
      char chunk[1 << 16];
      const ssize_t n = ::read(in_, chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) throw std::runtime_error("chromium: ended while answering " + method);
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  // the value of a JavaScript expression in the page
  json evaluate(const std::string& session, const std::string& expression) {
    const json r = call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}}, session);
    if (r.contains("exceptionDetails"))
      throw std::runtime_error("the page: " + r["exceptionDetails"].value("text", std::string("exception")) + " in " +
                               expression);
    return r["result"].value("value", json());
  }

 private:
  int out_, in_;
  long id_ = 0;
  std::string buf_;
};

std::vector<std::string> encoder_args(const std::string& format) {
  if (format == "mp4")
    return {"-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "20", "-movflags", "+faststart", "-f", "mp4"};
  if (format == "webm") return {"-c:v", "libvpx-vp9", "-pix_fmt", "yuv420p", "-crf", "32", "-b:v", "0", "-f", "webm"};
  // one palette for the whole GIF, made from every frame
  return {"-filter_complex", "split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer:bayer_scale=4",
          "-loop", "0", "-f", "gif"};
}

// a temporary folder removed with everything in it when done
struct TempDir {
  fs::path path;
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "modloco-video-XXXXXX").string();
    if (!::mkdtemp(pattern.data())) throw std::runtime_error("cannot create a temporary folder");
    path = pattern;
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

}  // namespace

std::string video_format(const fs::path& out) {
  std::string ext = out.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".mp4" || ext == ".webm" || ext == ".gif") return ext.substr(1);
  return "";
}

VideoTools find_video_tools() {
  VideoTools t;
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"})
    if (t.chromium.empty()) t.chromium = find_on_path(name);
  t.ffmpeg = find_on_path("ffmpeg");
  if (t.chromium.empty()) t.missing = "chromium";
  if (t.ffmpeg.empty()) t.missing += std::string(t.missing.empty() ? "" : " and ") + "ffmpeg";
  return t;
}

long video_frames(const VideoSettings& s) {
  return static_cast<long>(std::floor((s.to - s.from) / s.speed * s.fps + 1e-9)) + 1;
}

void export_video(const std::string& page, const VideoSettings& s, const VideoTools& tools,
                  const std::function<void(long, long)>& progress) {
  TempDir tmp;
  const fs::path page_file = tmp.path / "replay.html";
  write_file_atomic(page_file, page);
  const fs::path partial = s.out.string() + ".partial";

  // a closed pipe must be an error we report, not a signal that ends the program
  struct sigaction ignore {}, old {};
  ignore.sa_handler = SIG_IGN;
  ::sigaction(SIGPIPE, &ignore, &old);
  struct Restore {
    struct sigaction* old;
    ~Restore() { ::sigaction(SIGPIPE, old, nullptr); }
  } restore{&old};

  Pipe to_browser, from_browser;
  Child browser({tools.chromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--enable-unsafe-swiftshader", "--use-angle=swiftshader", "--hide-scrollbars", "--mute-audio",
                 "--user-data-dir=" + (tmp.path / "profile").string(), "--remote-debugging-pipe", "about:blank"},
                {{3, to_browser.read}, {4, from_browser.write}}, tmp.path / "chromium.log");
  to_browser.close_read();
  from_browser.close_write();
  DevTools dt(to_browser.write, from_browser.read);
  try {
    const std::string target = dt.call("Target.createTarget", {{"url", "about:blank"}})["targetId"];
    const std::string session =
        dt.call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}})["sessionId"];
    dt.call("Emulation.setDeviceMetricsOverride",
            {{"width", s.width}, {"height", s.height}, {"deviceScaleFactor", 1}, {"mobile", false}}, session);
    dt.call("Page.navigate", {{"url", "file://" + page_file.string() + "#capture&speed=" + num(s.speed)}}, session);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    for (;;) {
      const json state = dt.evaluate(session,
                                     "(function(){var e=document.getElementById('status');"
                                     "return e&&typeof window.modlocoCapture==='object'?'ready':"
                                     "(e&&e.dataset.state==='failed'?'failed':'loading');})()");
      if (state == "ready") break;
      if (state == "failed")
        throw std::runtime_error("the page failed: " +
                                 dt.evaluate(session, "document.getElementById('error').textContent").dump());
      if (std::chrono::steady_clock::now() > until) throw std::runtime_error("the page did not load in 120 s");
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }

    Pipe to_encoder;
    std::vector<std::string> args = {tools.ffmpeg, "-hide_banner", "-loglevel", "error", "-y", "-f", "image2pipe",
                                     "-c:v", "png", "-framerate", num(s.fps), "-i", "pipe:0"};
    for (auto& a : encoder_args(video_format(s.out))) args.push_back(a);
    args.push_back(partial.string());
    Child encoder(args, {{0, to_encoder.read}}, tmp.path / "ffmpeg.log");
    to_encoder.close_read();
    const long frames = video_frames(s);
    for (long i = 0; i < frames; ++i) {
      const double t = s.from + static_cast<double>(i) * s.speed / s.fps;
      const json errors = dt.evaluate(session, "modlocoCapture.show(" + num(t) + "," + num(1 / s.fps) + ")");
      if (errors != 0)
        throw std::runtime_error("the page failed at t = " + num(t) + " s: " +
                                 dt.evaluate(session, "document.getElementById('error').textContent").dump());
      const json shot = dt.call("Page.captureScreenshot", {{"format", "png"}}, session);
      const std::string png = base64_decode(shot.value("data", std::string()));
      try {
        write_all(to_encoder.write, png.data(), png.size(), "ffmpeg");
      } catch (const std::runtime_error&) {
        throw std::runtime_error("ffmpeg stopped" + tail_of(tmp.path / "ffmpeg.log"));
      }
      progress(i + 1, frames);
    }
    to_encoder.close_write();
    if (!encoder.wait_for(std::chrono::minutes(10)) || !encoder.succeeded())
      throw std::runtime_error("ffmpeg failed" + tail_of(tmp.path / "ffmpeg.log"));
    if (!fs::exists(partial) || fs::file_size(partial) == 0) throw std::runtime_error("ffmpeg wrote nothing");
    fs::rename(partial, s.out);
  } catch (...) {
    std::error_code ec;
    fs::remove(partial, ec);
    throw;
  }
  try {
    dt.call("Browser.close", json::object(), "", std::chrono::seconds(10));
  } catch (const std::runtime_error&) {
    // it may end before it answers; the Child destructor reaps or kills it either way
  }
  browser.wait_for(std::chrono::seconds(5));
}

}  // namespace modloco::cli
