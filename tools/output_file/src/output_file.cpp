// Output files written under a temporary name and renamed when complete (output_file.hpp).
#include "flexarm/sim/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <streambuf>

namespace flexarm::sim {

/// std::streambuf over the stdio FILE (which does the buffering).
struct OutputFile::Buf final : std::streambuf {
  explicit Buf(std::FILE* f) : f_(f) {}
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    if (std::fputc(c, f_) != EOF) return c;
    note();
    return traits_type::eof();
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const std::size_t done = std::fwrite(s, 1, static_cast<std::size_t>(n), f_);
    if (done != static_cast<std::size_t>(n)) note();
    return static_cast<std::streamsize>(done);
  }
  int sync() override {
    if (std::fflush(f_) == 0) return 0;
    note();
    return -1;
  }
  void note() {
    if (first_errno == 0) first_errno = errno;
  }
  std::FILE* f_;
  int first_errno = 0;  ///< errno of the first failed write (ENOSPC, EFBIG, ...)
};

namespace {
std::string errno_text(const std::string& what, const std::string& path) {
  return "cannot write '" + path + "': " + what + (errno != 0 ? std::string(": ") + std::strerror(errno) : "");
}
}  // namespace

OutputFile::OutputFile() = default;
OutputFile::~OutputFile() { discard(); }

std::string OutputFile::open(const std::string& path, Kind kind) {
  discard();
  path_ = path;
  struct stat st {};
  errno = 0;
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode)) {
      errno = 0;
      return errno_text("it is a symbolic link (outputs are not written through links)", path);
    }
    in_place_ = S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode);
    if (!in_place_ && !S_ISREG(st.st_mode)) {
      errno = 0;
      return errno_text("not a regular file", path);
    }
  }
  int fd = -1;
  if (in_place_) {
    temp_ = path;
    fd = ::open(path.c_str(), O_WRONLY | O_NOFOLLOW | O_CLOEXEC);
  } else if (kind == Kind::kLog) {
    in_place_ = true;
    temp_ = path;
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
  } else {
    temp_ = path + ".incomplete";
    if (::unlink(temp_.c_str()) != 0 && errno != ENOENT) return errno_text("cannot remove " + temp_, path);
    fd = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  }
  if (fd < 0) return errno_text("open " + temp_, path);
  file_ = ::fdopen(fd, "w");
  if (file_ == nullptr) {
    ::close(fd);
    return errno_text("fdopen", path);
  }
  buf_ = std::make_unique<Buf>(file_);
  os_ = std::make_unique<std::ostream>(buf_.get());
  return {};
}

std::ostream& OutputFile::stream() { return *os_; }

bool OutputFile::flush() {
  if (file_ == nullptr) return false;
  return std::fflush(file_) == 0 && std::ferror(file_) == 0 && os_->good();
}

std::string OutputFile::commit() {
  if (file_ == nullptr) return "cannot write '" + path_ + "': not open";
  errno = 0;
  const bool wrote = std::fflush(file_) == 0 && std::ferror(file_) == 0 && os_->good();
  const int saved = buf_->first_errno != 0 ? buf_->first_errno : errno;
  const bool closed = std::fclose(file_) == 0;
  file_ = nullptr;
  os_.reset();
  buf_.reset();
  if (!wrote || !closed) {
    errno = wrote ? errno : saved;
    std::string e = errno_text("write error", path_);
    discard();
    return e;
  }
  if (!in_place_ && ::rename(temp_.c_str(), path_.c_str()) != 0) {
    std::string e = errno_text("rename from " + temp_, path_);
    discard();
    return e;
  }
  temp_.clear();
  return {};
}

void OutputFile::discard() {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
  }
  os_.reset();
  buf_.reset();
  if (!in_place_ && !temp_.empty()) ::unlink(temp_.c_str());
  temp_.clear();
  in_place_ = false;
}

std::string write_file(const std::string& path, const std::string& text) {
  OutputFile f;
  if (std::string e = f.open(path); !e.empty()) return e;
  f.stream() << text;
  return f.commit();
}

}  // namespace flexarm::sim
