#include "service/transport/deadline_server.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace vkpick::service {

namespace {

using Clock = std::chrono::steady_clock;

// How often a connection waiting for its next request looks whether the server stopped.
constexpr auto kStopCheck = std::chrono::milliseconds(100);

int poll_ms(Clock::duration d) {
  const auto ms = std::chrono::ceil<std::chrono::milliseconds>(d).count();
  return static_cast<int>(std::clamp<std::int64_t>(ms, 0, 1 << 30));
}

// One connection's socket as an httplib::Stream: reads buffered (httplib reads headers a
// byte at a time) and bounded by both the per-read timeout and, while armed, the current
// request's deadline; writes bounded by the per-write timeout.
class DeadlineStream final : public httplib::Stream {
 public:
  DeadlineStream(socket_t sock, Clock::duration read_timeout, Clock::duration write_timeout)
      : sock_(sock), read_timeout_(read_timeout), write_timeout_(write_timeout) {}

  void arm(Clock::time_point deadline) {
    deadline_ = deadline;
    expired_ = read_failed_ = false;
    written_ = 0;
  }
  void disarm() { deadline_ = Clock::time_point::max(); }
  bool expired() const { return expired_; }
  // A read of this request timed out, failed or met the end of the stream: whatever httplib
  // answered, the request's end is unknown, so the connection cannot carry another.
  bool read_failed() const { return read_failed_; }
  std::size_t written() const { return written_; }

  // Waits up to `keep_alive` for the next request's first byte; false when none came, the
  // peer hung up before sending one, or the server stopped.
  bool wait_for_request(Clock::duration keep_alive, const std::atomic<socket_t>& listening) {
    if (off_ < len_) return true;
    const auto until = Clock::now() + keep_alive;
    while (listening != INVALID_SOCKET) {
      const auto left = until - Clock::now();
      if (left <= Clock::duration::zero()) return false;
      const int r = wait(POLLIN, std::min<Clock::duration>(left, kStopCheck));
      if (r != 0) return r > 0;
    }
    return false;
  }

  bool is_readable() const override {
    if (off_ < len_) return true;
    Clock::duration timeout = read_timeout_;
    if (deadline_ != Clock::time_point::max()) {
      const auto left = deadline_ - Clock::now();
      if (left <= Clock::duration::zero()) {
        expired_ = true;
        return false;
      }
      if (left < timeout) {
        // The deadline comes first: wait for it, and a byte that arrives too late counts
        // as none.
        const int r = wait(POLLIN, left);
        if (r == 0) expired_ = true;
        return r > 0;
      }
    }
    return wait(POLLIN, timeout) > 0;
  }

  bool is_writable() const override { return wait(POLLOUT, write_timeout_) > 0; }

  ssize_t read(char* ptr, size_t size) override {
    if (size == 0) return 0;
    if (off_ == len_) {
      off_ = len_ = 0;
      const bool direct = size >= buf_.size();  // a large read skips the buffer
      const ssize_t n =
          is_readable() ? recv_some(direct ? ptr : buf_.data(), direct ? size : buf_.size()) : -1;
      if (n <= 0) {
        read_failed_ = true;
        return n;
      }
      if (direct) return n;
      len_ = static_cast<std::size_t>(n);
    }
    const std::size_t n = std::min(size, len_ - off_);
    std::memcpy(ptr, buf_.data() + off_, n);
    off_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t n;
    do {
      n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (n < 0 && errno == EINTR);
    if (n > 0) written_ += static_cast<std::size_t>(n);
    return n;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    address(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    address(::getsockname, ip, port);
  }
  socket_t socket() const override { return sock_; }

 private:
  // poll(2) for one event: > 0 ready (or hung up: the next read says how), 0 timed out,
  // < 0 failed.
  int wait(short events, Clock::duration timeout) const {
    pollfd p{sock_, events, 0};
    int r;
    do {
      r = ::poll(&p, 1, poll_ms(timeout));
    } while (r < 0 && errno == EINTR);
    return r;
  }

  ssize_t recv_some(char* ptr, std::size_t size) {
    ssize_t n;
    do {
      n = ::recv(sock_, ptr, size, 0);
    } while (n < 0 && errno == EINTR);
    return n;
  }

  template <class Name>
  void address(Name name, std::string& ip, int& port) const {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    ip.clear();
    port = 0;
    if (name(sock_, reinterpret_cast<sockaddr*>(&addr), &len) != 0) return;
    std::array<char, NI_MAXHOST> host{};
    std::array<char, NI_MAXSERV> serv{};
    if (::getnameinfo(reinterpret_cast<sockaddr*>(&addr), len, host.data(), host.size(),
                      serv.data(), serv.size(), NI_NUMERICHOST | NI_NUMERICSERV) != 0)
      return;
    ip = host.data();
    port = std::atoi(serv.data());
  }

  const socket_t sock_;
  const Clock::duration read_timeout_, write_timeout_;
  Clock::time_point deadline_ = Clock::time_point::max();
  mutable bool expired_ = false;
  bool read_failed_ = false;
  std::size_t written_ = 0;
  std::array<char, 4096> buf_{};
  std::size_t off_ = 0, len_ = 0;
};

thread_local const DeadlineStream* current_stream = nullptr;
thread_local bool close_requested = false;

std::string late_response(const std::string& body) {
  return "HTTP/1.1 408 Request Timeout\r\nContent-Type: application/json\r\nConnection: close\r\n"
         "Content-Length: " +
         std::to_string(body.size()) + "\r\n\r\n" + body;
}

}  // namespace

DeadlineServer::DeadlineServer(std::chrono::milliseconds read_deadline,
                               std::function<std::string()> late_body)
    : read_deadline_(read_deadline), late_body_(std::move(late_body)) {}

bool DeadlineServer::request_read_expired() {
  return current_stream != nullptr && current_stream->expired();
}

void DeadlineServer::close_after_response() {
  close_requested = true;
}

bool DeadlineServer::process_and_close_socket(socket_t sock) {
  using std::chrono::microseconds;
  using std::chrono::seconds;
  DeadlineStream strm(sock, seconds(read_timeout_sec_) + microseconds(read_timeout_usec_),
                      seconds(write_timeout_sec_) + microseconds(write_timeout_usec_));
  current_stream = &strm;
  bool ret = false;
  for (std::size_t count = keep_alive_max_count_; count > 0; --count) {
    if (!strm.wait_for_request(seconds(keep_alive_timeout_sec_), svr_sock_)) break;
    strm.arm(Clock::now() + read_deadline_);
    close_requested = false;
    bool connection_closed = false;
    ret = process_request(strm, count == 1, connection_closed, nullptr);
    strm.disarm();
    if (strm.expired()) {
      // httplib answers a request it could not read whole only once it has its request
      // line; before that it closes without a word.
      if (strm.written() == 0) {
        const std::string r = late_response(late_body_());
        for (std::size_t off = 0; off < r.size();) {
          const ssize_t n = strm.write(r.data() + off, r.size() - off);
          if (n <= 0) break;
          off += static_cast<std::size_t>(n);
        }
      }
      ret = false;
      break;
    }
    if (!ret || connection_closed || close_requested || strm.read_failed()) break;
  }
  current_stream = nullptr;
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  return ret;
}

}  // namespace vkpick::service
