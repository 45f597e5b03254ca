#pragma once
// Inputs are read with a bound; outputs are written whole or not at all, never over an
// input, and only as regular files.
//
// An output is staged in a temporary file beside its target, created with an unpredictable
// name `.NAME.pkmcal-tmp-XXXXXXXXXXXX` (O_CREAT | O_EXCL | O_NOFOLLOW), written and fsynced,
// then renamed over the target (and the folder fsynced). Several outputs of one command are
// staged first and renamed only when every one has been staged. A symbolic link as target is
// followed: the file it names is replaced and the link kept. Temporary files are removed on
// failure and on SIGINT, SIGTERM and SIGHUP; after SIGKILL or a power cut a leftover keeps
// the recognisable name above and may be deleted.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pkmcal {

/// The largest input file pkmcal reads (1 GiB).
inline constexpr std::uint64_t kMaxInputBytes = std::uint64_t{1} << 30;

/// Reads a whole file; throws InputError "FILE: cannot read: REASON". Regular files and
/// pipes only (not folders or devices), at most kMaxInputBytes.
std::string ReadTextFile(const std::string& path);

/// The same file in pieces that end at a line end ('\n'; the last piece: whatever follows
/// the last one), read into one buffer of `piece_bytes` that grows only for a longer line:
/// a reader that parses line by line then holds a piece of the file, not all of it. Opening
/// throws as ReadTextFile does; so do Next's reads.
class TextFilePieces {
 public:
  explicit TextFilePieces(const std::string& path, size_t piece_bytes = size_t{1} << 20);
  ~TextFilePieces();
  TextFilePieces(const TextFilePieces&) = delete;
  TextFilePieces& operator=(const TextFilePieces&) = delete;

  /// The file's size for a regular file, 0 for a pipe.
  std::uint64_t size() const { return size_; }
  /// The next piece (valid until the next call), or false at the end.
  bool Next(std::string_view* piece);

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0, total_ = 0;
  std::string buffer_;
  size_t held_ = 0, handed_ = 0;
  bool at_end_ = false;
};

/// Checks, before any work, that `outputs` can be written: throws UsageError if two of them
/// are the same file (the same path after resolving symbolic links, or the same inode), and
/// Error if one is one of `inputs` (the same inode), exists but is not a regular file
/// (following symbolic links), is read-only, is a dangling symbolic link, or its folder is
/// missing. Empty paths are skipped.
void CheckOutputs(const std::vector<std::string>& outputs,
                  const std::vector<std::string>& inputs = {});

struct OutputFile {
  std::string path;
  std::string content;
};

/// A set of outputs written all or none. Stage() runs CheckOutputs and writes every temporary
/// file; Commit() stages if needed, then renames each over its target. On any failure, and
/// in the destructor if not committed, the temporary files are removed.
class OutputTransaction {
 public:
  explicit OutputTransaction(std::vector<std::string> inputs = {});
  ~OutputTransaction();
  OutputTransaction(const OutputTransaction&) = delete;
  OutputTransaction& operator=(const OutputTransaction&) = delete;

  void Add(std::string path, std::string content);
  void Stage();
  void Commit();
  /// The staged temporary files (for tests).
  std::vector<std::string> TemporaryPaths() const;

 private:
  struct Staged;
  void RemoveTemporaries() noexcept;
  std::vector<std::string> inputs_;
  std::vector<OutputFile> outputs_;
  std::vector<Staged> staged_;
  bool committed_ = false;
};

/// Writes every output (empty paths skipped) as one OutputTransaction.
void WriteOutputs(const std::vector<OutputFile>& outputs,
                  const std::vector<std::string>& inputs = {});

/// Writes `content` to `path` as a transaction of one output.
void WriteFileAtomically(const std::string& path, const std::string& content,
                         const std::vector<std::string>& inputs = {});

}  // namespace pkmcal
