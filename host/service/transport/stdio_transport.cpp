#include "service/transport/stdio_transport.h"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <iostream>
#include <mutex>
#include <thread>

namespace vkpick::service {

namespace {

// Answers waiting to be written, in request order. Bounded, so a client that writes far
// ahead of reading its answers is slowed down rather than filling memory.
class AnswerQueue {
 public:
  explicit AnswerQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(Pending p) {
    std::unique_lock lk(mu_);
    space_.wait(lk, [&] { return items_.size() < capacity_; });
    items_.push_back(std::move(p));
    ready_.notify_one();
  }
  void close() {
    std::lock_guard lk(mu_);
    closed_ = true;
    ready_.notify_all();
  }
  // False once closed and empty.
  bool pop(Pending& out) {
    std::unique_lock lk(mu_);
    ready_.wait(lk, [&] { return !items_.empty() || closed_; });
    if (items_.empty()) return false;
    out = std::move(items_.front());
    items_.pop_front();
    space_.notify_one();
    return true;
  }

 private:
  const std::size_t capacity_;
  std::mutex mu_;
  std::condition_variable ready_, space_;
  std::deque<Pending> items_;
  bool closed_ = false;
};

bool write_all(int fd, const std::string& s) {
  const char* p = s.data();
  std::size_t left = s.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  return true;
}

bool blank(std::string_view s) {
  return s.find_first_not_of(" \t\r\n") == std::string_view::npos;
}

}  // namespace

void run_stdio(Service& service, Shutdown& shutdown, int in_fd, int out_fd) {
  const Limits& limits = service.limits();
  AnswerQueue answers(std::max<std::size_t>(64, std::min<std::size_t>(limits.max_pending, 4096)));
  std::thread writer([&] {
    bool out_ok = true;
    Pending p;
    while (answers.pop(p)) {
      const Response r = p.wait();
      if (out_ok && !write_all(out_fd, dump(r.body) + "\n")) {
        out_ok = false;  // stdout closed: keep answering (to drain), write nothing
        std::cerr << "vkpick serve: stdout is closed: " << std::strerror(errno) << "\n";
        shutdown.request("stdout closed");
      }
    }
  });

  auto answer_line = [&](std::string_view line) -> bool {  // false: stop reading
    Parsed parsed = parse_line(line, limits);
    const bool stop = parsed.request && parsed.request->op() == Op::shutdown;
    answers.push(service.submit(std::move(parsed)));
    return !stop;
  };
  auto answer_too_long = [&](std::size_t bytes) {
    Parsed parsed;
    parsed.error = ServiceError(
        ErrorCode::too_large,
        "request line of more than " + std::to_string(bytes) + " bytes; the limit is " +
            std::to_string(limits.max_request_bytes) + " (--max-request-bytes)");
    answers.push(service.submit(std::move(parsed)));
  };

  std::string line;         // the line being read
  bool discarding = false;  // past the limit: reading to the end of the line
  std::size_t discarded = 0;
  std::vector<char> buf(1 << 16);
  bool reading = true;
  while (reading && !shutdown.requested()) {
    pollfd fds[2] = {{in_fd, POLLIN, 0}, {shutdown.fd(), POLLIN, 0}};
    if (::poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      std::cerr << "vkpick serve: poll: " << std::strerror(errno) << "\n";
      break;
    }
    if (fds[1].revents & POLLIN) break;
    if (!(fds[0].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    const ssize_t n = ::read(in_fd, buf.data(), buf.size());
    if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
    if (n <= 0) {  // end of input: the last line may lack its newline
      if (discarding) {
        answer_too_long(discarded);
      } else if (!blank(line)) {
        answer_line(line);
      }
      break;
    }
    std::string_view chunk(buf.data(), static_cast<std::size_t>(n));
    while (reading && !chunk.empty()) {
      const std::size_t nl = chunk.find('\n');
      const std::string_view part = chunk.substr(0, nl);
      if (discarding) {
        discarded += part.size();
      } else if (line.size() + part.size() > limits.max_request_bytes) {
        discarding = true;
        discarded = line.size() + part.size();
        line.clear();
        line.shrink_to_fit();
      } else {
        line.append(part);
      }
      if (nl == std::string_view::npos) break;
      chunk.remove_prefix(nl + 1);
      if (discarding) {
        answer_too_long(discarded);
        discarding = false;
      } else if (!blank(line)) {
        reading = answer_line(line);
      }
      line.clear();
    }
  }
  answers.close();
  writer.join();
}

}  // namespace vkpick::service
