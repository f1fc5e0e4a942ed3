// Output files written whole or not at all. Every writer (design files,
// textures, PDF, SVG) goes through an OutputFile: the bytes go to a
// temporary file beside the target, which is renamed over it once complete.
// An interrupted or failed write leaves the previous file as it was, and two
// writers into one path leave one complete file (the last to finish).
#pragma once

#include <cstddef>
#include <string>

namespace popup {

// Throws popup::Error, with the operating system's reason, unless a file can
// be written at `path`: the name is not empty, its folder exists (no command
// creates missing folders), it is not a folder, and the folder takes new
// files. `what` names the file in the message ("design file", "PDF", ...).
// Commands call it for every output before any work.
void check_output_path(const std::string& path, const std::string& what);

class OutputFile {
 public:
  // Creates the temporary file; throws popup::Error (check_output_path's
  // messages) when it cannot.
  OutputFile(std::string path, std::string what);
  ~OutputFile();  // an uncommitted temporary file is removed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  void write(const void* data, std::size_t size);
  void write(const std::string& bytes) { write(bytes.data(), bytes.size()); }
  // Flushes to disk and renames the temporary file over the target.
  void commit();

  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void fail(const std::string& doing, int error) const;
  std::string path_, what_, temp_;
  int fd_ = -1;
  int slot_ = -1;  // in the registry of temporary files (remove_partial_outputs)
};

// The whole file at once.
void write_output_file(const std::string& path, const std::string& what, const std::string& bytes);

// Removes the temporary files of writes in progress. Async-signal-safe: the
// command line calls it from its SIGINT/SIGTERM handler before it exits, so
// that an interrupt leaves neither half a file nor a temporary one.
void remove_partial_outputs() noexcept;

}  // namespace popup
