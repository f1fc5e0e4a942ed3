#include "popup/output_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "popup/error.h"

namespace popup {
namespace {

namespace fs = std::filesystem;

std::string in_quotes(const std::string& path) { return "'" + path + "'"; }

std::string folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

// Temporary files in progress, for remove_partial_outputs: fixed storage, so
// that a signal handler can read it without allocating.
constexpr int kSlots = 64;
constexpr std::size_t kPathBytes = 4096;
struct Slot {
  std::atomic<bool> used{false};
  std::atomic<bool> live{false};
  char path[kPathBytes] = {};
};
std::array<Slot, kSlots> registry;

int register_temporary(const std::string& path) {
  if (path.size() >= kPathBytes) return -1;
  for (int i = 0; i < kSlots; ++i) {
    bool expected = false;
    if (registry[i].used.compare_exchange_strong(expected, true)) {
      std::memcpy(registry[i].path, path.c_str(), path.size() + 1);
      registry[i].live.store(true);
      return i;
    }
  }
  return -1;  // more than kSlots writes at once: this one is not cleaned up on a signal
}

void unregister_temporary(int slot) {
  if (slot < 0) return;
  registry[slot].live.store(false);
  registry[slot].used.store(false);
}

// A name no other writer picks: hidden, beside the target, marked as partial.
std::string temporary_name(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  thread_local std::mt19937_64 random{std::random_device{}()};
  const fs::path target(path);
  char suffix[64];
  std::snprintf(suffix, sizeof suffix, ".%d-%u-%08llx.partial", static_cast<int>(getpid()), counter++,
                static_cast<unsigned long long>(random() & 0xffffffffu));
  return (target.parent_path() / ("." + target.filename().string() + suffix)).string();
}

}  // namespace

void check_output_path(const std::string& path, const std::string& what) {
  if (path.empty()) throw Error("the " + what + " needs a file name, not an empty one");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(in_quotes(path) + " is a folder; give the " + what + " a file name in it");
  const std::string folder = folder_of(path);
  const fs::file_status status = fs::status(folder, ec);
  if (!fs::exists(status))
    throw Error("cannot write the " + what + " " + in_quotes(path) + ": the folder " + in_quotes(folder) +
                " does not exist (create it first)");
  if (!fs::is_directory(status))
    throw Error("cannot write the " + what + " " + in_quotes(path) + ": " + in_quotes(folder) + " is not a folder");
  OutputFile probe(path, what);  // creating the temporary file tells what the OS says; never committed
}

OutputFile::OutputFile(std::string path, std::string what) : path_(std::move(path)), what_(std::move(what)) {
  if (path_.empty()) throw Error("the " + what_ + " needs a file name, not an empty one");
  for (int attempt = 0; attempt < 100 && fd_ < 0; ++attempt) {
    temp_ = temporary_name(path_);
    // 0666 less the umask, as any new file; O_EXCL: never someone else's file.
    fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd_ < 0 && errno != EEXIST) {
      const int error = errno;
      std::error_code ec;
      if (error == ENOENT && !fs::is_directory(folder_of(path_), ec))
        throw Error("cannot write the " + what_ + " " + in_quotes(path_) + ": the folder " + in_quotes(folder_of(path_)) +
                    " does not exist (create it first)");
      fail("create a file in " + in_quotes(folder_of(path_)), error);
    }
  }
  if (fd_ < 0) fail("create a temporary file beside it", EEXIST);
  slot_ = register_temporary(temp_);
}

OutputFile::~OutputFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!temp_.empty()) ::unlink(temp_.c_str());
  unregister_temporary(slot_);
}

void OutputFile::fail(const std::string& doing, int error) const {
  throw Error("cannot write the " + what_ + " " + in_quotes(path_) + ": cannot " + doing + ": " + std::strerror(error));
}

void OutputFile::write(const void* data, std::size_t size) {
  const char* bytes = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t written = ::write(fd_, bytes, size);
    if (written < 0) {
      if (errno == EINTR) continue;
      fail("write it", errno);
    }
    bytes += written;
    size -= static_cast<std::size_t>(written);
  }
}

void OutputFile::commit() {
  // On disk before the rename, so that a crash cannot leave an empty file
  // under the target's name.
  if (::fsync(fd_) != 0 && errno != EINVAL) fail("write it to disk", errno);
  const int closed = ::close(fd_);
  fd_ = -1;
  if (closed != 0) fail("write it to disk", errno);
  if (::rename(temp_.c_str(), path_.c_str()) != 0) fail("put it in place", errno);
  temp_.clear();
}

void write_output_file(const std::string& path, const std::string& what, const std::string& bytes) {
  OutputFile file(path, what);
  file.write(bytes);
  file.commit();
}

void remove_partial_outputs() noexcept {
  for (Slot& slot : registry)
    if (slot.live.load()) ::unlink(slot.path);
}

}  // namespace popup
