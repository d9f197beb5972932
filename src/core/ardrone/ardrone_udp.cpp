#include "pf_tracker/core/ardrone/ardrone_udp.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace pf_tracker {
namespace ardrone {

namespace {
[[noreturn]] void throwErrno(const std::string& what) {
  throw std::runtime_error(what + ": " + std::strerror(errno));
}
sockaddr_in toSockaddr(const Endpoint& e) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = e.address;
  a.sin_port = htons(e.port);
  return a;
}
}  // namespace

Endpoint Endpoint::parse(const std::string& ip, std::uint16_t port, const char* what) {
  in_addr a{};
  if (inet_pton(AF_INET, ip.c_str(), &a) != 1) {
    throw std::invalid_argument(std::string(what) + ": '" + ip + "' is not an IPv4 address");
  }
  Endpoint e;
  e.address = a.s_addr;
  e.port = port;
  return e;
}

std::string Endpoint::toString() const {
  char buf[INET_ADDRSTRLEN] = {0};
  in_addr a{};
  a.s_addr = address;
  inet_ntop(AF_INET, &a, buf, sizeof buf);
  return std::string(buf) + ":" + std::to_string(port);
}

FileDescriptor& FileDescriptor::operator=(FileDescriptor&& o) noexcept {
  if (this != &o) reset(o.release());
  return *this;
}

void FileDescriptor::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

UdpSocket::UdpSocket() : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0)) {
  if (!fd_.valid()) throwErrno("socket(UDP)");
}

void UdpSocket::bind(const Endpoint& local) {
  // No SO_REUSEADDR: on Linux it would let a second emulator bind the same UDP address silently and
  // steal datagrams; UDP has no TIME_WAIT, so a clear "Address already in use" is what we want.
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd_.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throwErrno("bind UDP " + local.toString());
  }
}

bool UdpSocket::sendTo(const Endpoint& to, const void* data, std::size_t size) {
  const sockaddr_in a = toSockaddr(to);
  const ssize_t n = ::sendto(fd_.get(), data, size, MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&a), sizeof a);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == ECONNREFUSED || errno == ENOBUFS) return false;
    throwErrno("sendto " + to.toString());
  }
  return static_cast<std::size_t>(n) == size;
}

long UdpSocket::receive(void* buffer, std::size_t capacity, Endpoint* from) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  const ssize_t n = ::recvfrom(fd_.get(), buffer, capacity, MSG_TRUNC, reinterpret_cast<sockaddr*>(&a), &len);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR || errno == ECONNREFUSED) return -1;
    throwErrno("recvfrom");
  }
  if (from != nullptr) {
    from->address = a.sin_addr.s_addr;
    from->port = ntohs(a.sin_port);
  }
  return static_cast<long>(n);
}

Endpoint UdpSocket::localEndpoint() const {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (::getsockname(fd_.get(), reinterpret_cast<sockaddr*>(&a), &len) != 0) throwErrno("getsockname");
  Endpoint e;
  e.address = a.sin_addr.s_addr;
  e.port = ntohs(a.sin_port);
  return e;
}

WakeEvent::WakeEvent() : fd_(::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC)) {
  if (!fd_.valid()) throwErrno("eventfd");
}

void WakeEvent::notify() {
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(fd_.get(), &one, sizeof one);
}

void WakeEvent::drain() {
  std::uint64_t v;
  [[maybe_unused]] const ssize_t n = ::read(fd_.get(), &v, sizeof v);
}

TcpListener::TcpListener(const Endpoint& local)
    : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0)) {
  if (!fd_.valid()) throwErrno("socket(TCP)");
  const int one = 1;
  ::setsockopt(fd_.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const sockaddr_in a = toSockaddr(local);
  if (::bind(fd_.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    throwErrno("bind TCP " + local.toString());
  }
  if (::listen(fd_.get(), 4) != 0) throwErrno("listen TCP " + local.toString());
}

FileDescriptor TcpListener::accept() {
  const int c = ::accept4(fd_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (c < 0) return FileDescriptor();
  return FileDescriptor(c);
}

TcpStream::TcpStream(const Endpoint& remote)
    : fd_(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0)) {
  if (!fd_.valid()) throwErrno("socket(TCP)");
  const sockaddr_in a = toSockaddr(remote);
  if (::connect(fd_.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0) {
    state_ = State::kConnected;
  } else if (errno != EINPROGRESS) {
    state_ = State::kFailed;
    error_ = "connect TCP " + remote.toString() + ": " + std::strerror(errno);
  }
}

TcpStream::State TcpStream::state() {
  if (state_ != State::kConnecting) return state_;
  pollfd p{fd_.get(), POLLOUT, 0};
  if (::poll(&p, 1, 0) <= 0) return state_;
  int err = 0;
  socklen_t len = sizeof err;
  ::getsockopt(fd_.get(), SOL_SOCKET, SO_ERROR, &err, &len);
  if (err == 0) {
    state_ = State::kConnected;
  } else {
    state_ = State::kFailed;
    error_ = std::string("connect TCP: ") + std::strerror(err);
  }
  return state_;
}

long TcpStream::receive(void* buffer, std::size_t capacity) {
  if (state() != State::kConnected) return -1;
  const ssize_t n = ::recv(fd_.get(), buffer, capacity, MSG_DONTWAIT);
  if (n >= 0) return static_cast<long>(n);
  if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return -1;
  state_ = State::kFailed;
  error_ = std::string("recv TCP: ") + std::strerror(errno);
  return -1;
}

void pollReadable(const int* fds, bool* readable, std::size_t count, int timeout_ms) {
  pollfd p[8];
  if (count > 8) throw std::invalid_argument("pollReadable: at most 8 descriptors");
  for (std::size_t i = 0; i < count; ++i) {
    p[i].fd = fds[i];
    p[i].events = POLLIN;
    p[i].revents = 0;
  }
  const int r = ::poll(p, count, timeout_ms < 0 ? 0 : timeout_ms);
  for (std::size_t i = 0; i < count; ++i) readable[i] = r > 0 && (p[i].revents & (POLLIN | POLLERR | POLLHUP));
  if (r < 0 && errno != EINTR) throwErrno("poll");
}

}  // namespace ardrone
}  // namespace pf_tracker
