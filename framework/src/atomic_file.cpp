#include "pkmcal/framework/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>

#include "pkmcal/framework/error.h"

namespace pkmcal {
namespace fs = std::filesystem;

namespace {

std::string ErrnoText(int error) { return std::strerror(error); }

const char* FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file";
}

// --- Temporary files removed on SIGINT, SIGTERM, SIGHUP --------------------------------------
// The handler reads only these slots (lock-free atomics and fixed buffers), calls unlink() and
// re-raises the signal with its default action: async-signal-safe throughout.

constexpr int kSlots = 32;
struct Slot {
  std::atomic<bool> used{false};
  char path[PATH_MAX] = {};
};
Slot g_slots[kSlots];
constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

extern "C" void RemoveTemporariesAndReraise(int signal_number) {
  for (Slot& slot : g_slots) {
    if (slot.used.load(std::memory_order_acquire)) unlink(slot.path);
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);  // delivered, with the default action, when the handler returns
}

// Installs the handler for each signal whose action is the default (termination); a signal
// the embedding program ignores or handles itself is left alone.
void InstallSignalHandlers() {
  for (const int signal_number : kSignals) {
    struct sigaction current {};
    if (sigaction(signal_number, nullptr, &current) != 0) continue;
    if ((current.sa_flags & SA_SIGINFO) != 0 || current.sa_handler != SIG_DFL) continue;
    struct sigaction action {};
    action.sa_handler = RemoveTemporariesAndReraise;
    sigemptyset(&action.sa_mask);
    for (const int other : kSignals) sigaddset(&action.sa_mask, other);
    sigaction(signal_number, &action, nullptr);
  }
}

// Blocks the handled signals for its lifetime, so a file and its slot appear and disappear
// together.
class SignalBlock {
 public:
  SignalBlock() {
    sigset_t set;
    sigemptyset(&set);
    for (const int signal_number : kSignals) sigaddset(&set, signal_number);
    pthread_sigmask(SIG_BLOCK, &set, &previous_);
  }
  ~SignalBlock() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  SignalBlock(const SignalBlock&) = delete;
  SignalBlock& operator=(const SignalBlock&) = delete;

 private:
  sigset_t previous_;
};

std::mutex g_slots_mutex;

int RegisterTemporary(const std::string& path) {
  const std::lock_guard<std::mutex> lock(g_slots_mutex);
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    if (!g_slots[i].used.load(std::memory_order_relaxed)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].used.store(true, std::memory_order_release);
      return i;
    }
  }
  return -1;  // more than kSlots at once: still removed on failure, not on a signal
}

void UnregisterTemporary(int slot) {
  if (slot < 0) return;
  const std::lock_guard<std::mutex> lock(g_slots_mutex);
  g_slots[slot].used.store(false, std::memory_order_release);
}

// --- Targets ------------------------------------------------------------------------------

// An output's target after resolving symbolic links.
struct Target {
  std::string given;  // as on the command line
  fs::path path;      // the file to replace (the link's target for a symbolic link)
  std::optional<struct stat> existing;  // its status, if it exists
};

Target ResolveTarget(const std::string& given) {
  Target target;
  target.given = given;
  struct stat link_status {};
  if (lstat(given.c_str(), &link_status) != 0) {
    if (errno != ENOENT) {
      throw Error(fmt::format("{}: cannot write: {}", given, ErrnoText(errno)));
    }
    target.path = given;
  } else if (S_ISLNK(link_status.st_mode)) {
    char* resolved = realpath(given.c_str(), nullptr);
    if (resolved == nullptr) {
      throw Error(
          fmt::format("{}: refusing to write through a symbolic link that names no file ({})",
                      given, ErrnoText(errno)));
    }
    target.path = resolved;
    std::free(resolved);
  } else {
    target.path = given;
  }
  struct stat status {};
  if (stat(target.path.c_str(), &status) == 0) {
    if (!S_ISREG(status.st_mode)) {
      throw Error(fmt::format("{}: refusing to replace {} (outputs are regular files)", given,
                              FileKind(status.st_mode)));
    }
    if ((status.st_mode & 0222) == 0 || access(target.path.c_str(), W_OK) != 0) {
      throw Error(fmt::format("{}: refusing to replace a read-only file", given));
    }
    target.existing = status;
  }
  fs::path folder = target.path.parent_path();
  if (folder.empty()) folder = ".";
  struct stat folder_status {};
  if (stat(folder.c_str(), &folder_status) != 0 || !S_ISDIR(folder_status.st_mode)) {
    throw Error(fmt::format("{}: cannot write: folder {} does not exist", given, folder.string()));
  }
  if (access(folder.c_str(), W_OK | X_OK) != 0) {
    throw Error(fmt::format("{}: cannot write: folder {} is not writable", given, folder.string()));
  }
  return target;
}

// The target's identity by path: its folder resolved, then its name.
fs::path CanonicalName(const Target& target) {
  std::error_code ec;
  fs::path folder = target.path.parent_path();
  if (folder.empty()) folder = ".";
  const fs::path canonical = fs::canonical(folder, ec);
  return (ec ? folder : canonical) / target.path.filename();
}

std::vector<Target> CheckTargets(const std::vector<std::string>& outputs,
                                 const std::vector<std::string>& inputs) {
  std::vector<Target> targets;
  for (const std::string& output : outputs) {
    if (output.empty()) continue;
    Target target = ResolveTarget(output);
    for (const Target& other : targets) {
      const bool same_inode = target.existing && other.existing &&
                              target.existing->st_dev == other.existing->st_dev &&
                              target.existing->st_ino == other.existing->st_ino;
      if (same_inode || CanonicalName(target) == CanonicalName(other)) {
        throw UsageError(
            fmt::format("{}: named for two outputs ({} and {}); each output needs "
                        "its own file",
                        output, other.given, output));
      }
    }
    if (target.existing) {
      for (const std::string& input : inputs) {
        struct stat input_status {};
        if (!input.empty() && stat(input.c_str(), &input_status) == 0 &&
            input_status.st_dev == target.existing->st_dev &&
            input_status.st_ino == target.existing->st_ino) {
          throw Error(fmt::format("{}: refusing to write the output over an input file ({})",
                                  output, input));
        }
      }
    }
    targets.push_back(std::move(target));
  }
  return targets;
}

std::string RandomSuffix() {
  static constexpr char kAlphabet[] =
      "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  unsigned char bytes[12];
  size_t have = 0;
  while (have < sizeof bytes) {
    const ssize_t n = getrandom(bytes + have, sizeof bytes - have, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("cannot draw a temporary file name: {}", ErrnoText(errno)));
    }
    have += static_cast<size_t>(n);
  }
  std::string suffix;
  for (const unsigned char b : bytes) suffix += kAlphabet[b % (sizeof kAlphabet - 1)];
  return suffix;
}

bool WriteAll(int fd, const std::string& content) {
  const char* data = content.data();
  size_t left = content.size();
  while (left > 0) {
    const ssize_t n = write(fd, data, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    left -= static_cast<size_t>(n);
  }
  return true;
}

void SyncFolder(const fs::path& folder) {
  const int fd = open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  fsync(fd);  // best effort: the rename is done; some file systems cannot sync folders
  close(fd);
}

}  // namespace

namespace {

InputError TooLarge(const std::string& path) {
  return InputError(
      FormatLocation(path, 0, 0) +
      fmt::format("cannot read: larger than the input limit of {} bytes (1 GiB)", kMaxInputBytes));
}

// Opens an input as ReadTextFile describes: a regular file or a pipe, at most kMaxInputBytes
// (for a regular file, checked here from its size). Returns the descriptor; `size` gets the
// regular file's size, or 0 for a pipe.
int OpenInput(const std::string& path, std::uint64_t* size) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(FormatLocation(path, 0, 0) + "cannot read: " + ErrnoText(errno));
  }
  struct Closer {
    int fd;
    ~Closer() {
      if (fd >= 0) close(fd);
    }
  } closer{fd};
  struct stat status {};
  if (fstat(fd, &status) != 0) {
    throw InputError(FormatLocation(path, 0, 0) + "cannot read: " + ErrnoText(errno));
  }
  if (S_ISDIR(status.st_mode)) {
    throw InputError(FormatLocation(path, 0, 0) + "cannot read: is a directory");
  }
  if (!S_ISREG(status.st_mode) && !S_ISFIFO(status.st_mode)) {
    throw InputError(FormatLocation(path, 0, 0) +
                     fmt::format("cannot read: is {} (inputs are regular files or pipes)",
                                 FileKind(status.st_mode)));
  }
  *size = S_ISREG(status.st_mode) ? static_cast<std::uint64_t>(status.st_size) : 0;
  if (*size > kMaxInputBytes) throw TooLarge(path);
  closer.fd = -1;
  return fd;
}

// Reads what `fd` gives into `buffer` (at most `room` bytes); 0 at the end. Throws on errors.
size_t ReadSome(int fd, const std::string& path, char* buffer, size_t room) {
  while (true) {
    const ssize_t n = read(fd, buffer, room);
    if (n >= 0) return static_cast<size_t>(n);
    if (errno == EINTR) continue;
    throw InputError(FormatLocation(path, 0, 0) + "read error: " + ErrnoText(errno));
  }
}

}  // namespace

std::string ReadTextFile(const std::string& path) {
  std::uint64_t size = 0;
  const int fd = OpenInput(path, &size);
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  std::string text;
  text.reserve(static_cast<size_t>(size));
  char buffer[1 << 16];
  while (true) {
    const size_t n = ReadSome(fd, path, buffer, sizeof buffer);
    if (n == 0) break;
    if (text.size() + n > kMaxInputBytes) throw TooLarge(path);
    text.append(buffer, n);
  }
  return text;
}

TextFilePieces::TextFilePieces(const std::string& path, size_t piece_bytes)
    : path_(path), buffer_(std::max<size_t>(piece_bytes, 1), '\0') {
  fd_ = OpenInput(path, &size_);
}

TextFilePieces::~TextFilePieces() { close(fd_); }

bool TextFilePieces::Next(std::string_view* piece) {
  // The bytes after the last piece's line end move to the front of the buffer.
  if (handed_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + handed_, held_ - handed_);
    held_ -= handed_;
    handed_ = 0;
  }
  while (true) {
    // A line longer than the buffer grows it (a file's one line can be the whole file).
    if (held_ == buffer_.size()) buffer_.resize(2 * buffer_.size());
    const size_t searched = held_;
    const size_t n =
        at_end_ ? 0 : ReadSome(fd_, path_, buffer_.data() + held_, buffer_.size() - held_);
    if (n == 0) {
      at_end_ = true;
      if (held_ == 0) return false;
      *piece = std::string_view(buffer_.data(), held_);
      handed_ = held_;
      return true;
    }
    total_ += n;
    if (total_ > kMaxInputBytes) throw TooLarge(path_);
    held_ += n;
    const std::string_view fresh(buffer_.data() + searched, held_ - searched);
    const size_t newline = fresh.rfind('\n');
    if (newline != std::string_view::npos) {
      handed_ = searched + newline + 1;
      *piece = std::string_view(buffer_.data(), handed_);
      return true;
    }
  }
}

void CheckOutputs(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  CheckTargets(outputs, inputs);
}

struct OutputTransaction::Staged {
  std::string given;
  fs::path target;
  fs::path temporary;
  int slot = -1;
};

OutputTransaction::OutputTransaction(std::vector<std::string> inputs)
    : inputs_(std::move(inputs)) {}

OutputTransaction::~OutputTransaction() {
  if (!committed_) RemoveTemporaries();
}

void OutputTransaction::Add(std::string path, std::string content) {
  if (path.empty()) return;
  outputs_.push_back({std::move(path), std::move(content)});
}

std::vector<std::string> OutputTransaction::TemporaryPaths() const {
  std::vector<std::string> paths;
  for (const Staged& s : staged_) paths.push_back(s.temporary.string());
  return paths;
}

void OutputTransaction::RemoveTemporaries() noexcept {
  for (Staged& s : staged_) {
    const SignalBlock block;
    unlink(s.temporary.c_str());
    UnregisterTemporary(s.slot);
  }
  staged_.clear();
}

void OutputTransaction::Stage() {
  if (!staged_.empty()) return;
  std::vector<std::string> paths;
  for (const OutputFile& o : outputs_) paths.push_back(o.path);
  const std::vector<Target> targets = CheckTargets(paths, inputs_);
  InstallSignalHandlers();
  try {
    for (size_t k = 0; k < targets.size(); ++k) {
      const Target& target = targets[k];
      const std::string& given = target.given;
      std::string name = target.path.filename().string();
      if (name.size() > 200) name.resize(200);
      const fs::path folder = target.path.parent_path();
      int fd = -1;
      Staged staged;
      staged.given = given;
      staged.target = target.path;
      for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
        staged.temporary = folder / fmt::format(".{}.pkmcal-tmp-{}", name, RandomSuffix());
        const SignalBlock block;
        fd = open(staged.temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC,
                  0666);
        if (fd >= 0) {
          staged.slot = RegisterTemporary(staged.temporary.string());
          staged_.push_back(staged);
        } else if (errno != EEXIST) {
          throw Error(fmt::format("{}: cannot write: {}", given, ErrnoText(errno)));
        }
      }
      if (fd < 0) throw Error(fmt::format("{}: cannot write: no free temporary name", given));
      bool ok = WriteAll(fd, outputs_[k].content);
      int error = errno;
      if (ok && target.existing) {
        // Keep the replaced file's permissions (and, where allowed, its owner and group).
        ok = fchmod(fd, target.existing->st_mode & 0777) == 0;
        error = errno;
        if (ok && (target.existing->st_uid != geteuid() || target.existing->st_gid != getegid())) {
          if (fchown(fd, target.existing->st_uid, target.existing->st_gid) != 0) {
          }  // not permitted: the new file is the writer's, as any new file
        }
      }
      if (ok) {
        ok = fsync(fd) == 0;
        error = errno;
      }
      if (close(fd) != 0 && ok) {
        ok = false;
        error = errno;
      }
      if (!ok) throw Error(fmt::format("{}: write failed: {}", given, ErrnoText(error)));
    }
  } catch (...) {
    RemoveTemporaries();
    throw;
  }
}

void OutputTransaction::Commit() {
  Stage();
  // Every output is staged; re-check that no target turned into something else meanwhile.
  try {
    std::vector<std::string> paths;
    for (const OutputFile& o : outputs_) paths.push_back(o.path);
    CheckTargets(paths, inputs_);
  } catch (...) {
    RemoveTemporaries();
    throw;
  }
  std::string written;
  for (size_t k = 0; k < staged_.size(); ++k) {
    Staged& s = staged_[k];
    const SignalBlock block;
    if (rename(s.temporary.c_str(), s.target.c_str()) != 0) {
      const int error = errno;
      const std::string given = s.given;
      staged_.erase(staged_.begin(), staged_.begin() + static_cast<std::ptrdiff_t>(k));
      RemoveTemporaries();
      throw Error(fmt::format("{}: cannot write: {}{}", given, ErrnoText(error),
                              written.empty() ? "" : "; already written: " + written));
    }
    UnregisterTemporary(s.slot);
    s.slot = -1;
    SyncFolder(s.target.parent_path());
    written += (written.empty() ? "" : ", ") + s.given;
  }
  staged_.clear();
  committed_ = true;
}

void WriteOutputs(const std::vector<OutputFile>& outputs, const std::vector<std::string>& inputs) {
  OutputTransaction transaction(inputs);
  for (const OutputFile& o : outputs) transaction.Add(o.path, o.content);
  transaction.Commit();
}

void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::vector<std::string>& inputs) {
  WriteOutputs({{path, content}}, inputs);
}

}  // namespace pkmcal
