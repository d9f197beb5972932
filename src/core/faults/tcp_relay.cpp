#include "pf_tracker/core/faults/tcp_relay.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <vector>

namespace pf_tracker {
namespace faults {

namespace {

/// A blocking connect with a deadline; an invalid descriptor when the upstream does not answer.
ardrone::FileDescriptor connectWithin(const ardrone::Endpoint& to, int timeout_ms) {
  ardrone::FileDescriptor fd(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return fd;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = to.address;
  a.sin_port = htons(to.port);
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    if (errno != EINPROGRESS) return ardrone::FileDescriptor();
    pollfd p{fd.get(), POLLOUT, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return ardrone::FileDescriptor();
    int error = 0;
    socklen_t len = sizeof error;
    if (::getsockopt(fd.get(), SOL_SOCKET, SO_ERROR, &error, &len) != 0 || error != 0) return ardrone::FileDescriptor();
  }
  return fd;
}

/// Writes all of data to a non-blocking socket, waiting for room (a configuration dump is a few kB).
bool sendAll(int fd, const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n > 0) {
      data += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, 1000) != 1) return false;
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    return false;
  }
  return true;
}

struct Pair {
  ardrone::FileDescriptor client, upstream;
};

}  // namespace

TcpRelay::TcpRelay(const ardrone::Endpoint& listen, const ardrone::Endpoint& upstream)
    : upstream_(upstream), listener_(listen) {}

TcpRelay::~TcpRelay() { stop(); }

void TcpRelay::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void TcpRelay::stop() {
  if (!running_.exchange(false)) return;
  wake_.notify();
  if (thread_.joinable()) thread_.join();
}

TcpRelayCounters TcpRelay::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

void TcpRelay::run() {
  std::vector<Pair> pairs;
  std::vector<char> buffer(16384);
  while (running_) {
    std::vector<pollfd> fds{{wake_.fd(), POLLIN, 0}, {listener_.fd(), POLLIN, 0}};
    for (const Pair& p : pairs) {
      fds.push_back({p.client.get(), POLLIN, 0});
      fds.push_back({p.upstream.get(), POLLIN, 0});
    }
    if (::poll(fds.data(), fds.size(), 200) <= 0) continue;
    if (fds[0].revents) wake_.drain();
    if (fds[1].revents & POLLIN) {
      for (ardrone::FileDescriptor c = listener_.accept(); c.valid(); c = listener_.accept()) {
        ardrone::FileDescriptor up = connectWithin(upstream_, 1000);
        std::lock_guard<std::mutex> lock(mutex_);
        ++counters_.connections;
        if (!up.valid()) {
          ++counters_.upstream_failures;  // the client sees its connection closed, as with no drone
          continue;
        }
        pairs.push_back({std::move(c), std::move(up)});
      }
    }
    std::vector<bool> closed(pairs.size(), false);
    const std::size_t polled = (fds.size() - 2) / 2;  // pairs accepted in this round were not polled
    for (std::size_t i = 0; i < polled; ++i) {
      for (int side = 0; side < 2 && !closed[i]; ++side) {
        const pollfd& f = fds[2 + 2 * i + side];
        if (!(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
        const int from = side == 0 ? pairs[i].client.get() : pairs[i].upstream.get();
        const int to = side == 0 ? pairs[i].upstream.get() : pairs[i].client.get();
        const ssize_t n = ::recv(from, buffer.data(), buffer.size(), 0);
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) continue;
        if (n <= 0 || !sendAll(to, buffer.data(), static_cast<std::size_t>(n))) {
          closed[i] = true;  // either side closed or failed: close both, like the drone would
          continue;
        }
        std::lock_guard<std::mutex> lock(mutex_);
        (side == 0 ? counters_.bytes_to_upstream : counters_.bytes_to_client) += static_cast<std::uint64_t>(n);
      }
    }
    for (std::size_t i = pairs.size(); i-- > 0;) {
      if (closed[i]) pairs.erase(pairs.begin() + static_cast<long>(i));
    }
  }
}

}  // namespace faults
}  // namespace pf_tracker
