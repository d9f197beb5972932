// Thin RAII wrappers over POSIX UDP/TCP sockets for the AR.Drone link and emulator (no ROS).
// Every call that can fail throws std::runtime_error with the operation, address and errno text.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace pf_tracker {
namespace ardrone {

/// IPv4 address + port. `address` in network byte order, `port` in host order.
struct Endpoint {
  std::uint32_t address = 0;
  std::uint16_t port = 0;
  /// Throws std::invalid_argument("<what>: '<ip>' is not an IPv4 address") for a bad address.
  static Endpoint parse(const std::string& ip, std::uint16_t port, const char* what = "address");
  std::string toString() const;
  bool operator==(const Endpoint& o) const { return address == o.address && port == o.port; }
  bool operator!=(const Endpoint& o) const { return !(*this == o); }
  bool valid() const { return port != 0; }
};

/// Owns a file descriptor; move-only.
class FileDescriptor {
 public:
  FileDescriptor() = default;
  explicit FileDescriptor(int fd) : fd_(fd) {}
  FileDescriptor(FileDescriptor&& o) noexcept : fd_(o.release()) {}
  FileDescriptor& operator=(FileDescriptor&& o) noexcept;
  FileDescriptor(const FileDescriptor&) = delete;
  FileDescriptor& operator=(const FileDescriptor&) = delete;
  ~FileDescriptor() { reset(); }
  int get() const { return fd_; }
  int release() { const int f = fd_; fd_ = -1; return f; }
  void reset(int fd = -1);
  bool valid() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// Non-blocking UDP socket.
class UdpSocket {
 public:
  UdpSocket();
  /// Binds to ip:port (port 0 = ephemeral). Throws std::runtime_error naming ip:port.
  void bind(const Endpoint& local);
  /// Returns false if the kernel would block (datagram dropped); throws on other errors.
  bool sendTo(const Endpoint& to, const void* data, std::size_t size);
  /// Returns the datagram size, or -1 when nothing is pending. `from` may be null.
  long receive(void* buffer, std::size_t capacity, Endpoint* from);
  Endpoint localEndpoint() const;
  int fd() const { return fd_.get(); }

 private:
  FileDescriptor fd_;
};

/// An eventfd another thread can signal to wake a poll() loop.
class WakeEvent {
 public:
  WakeEvent();
  void notify();
  void drain();
  int fd() const { return fd_.get(); }

 private:
  FileDescriptor fd_;
};

/// Non-blocking listening TCP socket (emulator configuration port 5559).
class TcpListener {
 public:
  explicit TcpListener(const Endpoint& local);
  /// Accepted non-blocking connection, or an invalid descriptor when none is pending.
  FileDescriptor accept();
  int fd() const { return fd_.get(); }

 private:
  FileDescriptor fd_;
};

/// Non-blocking TCP client (the driver's read of the configuration dump on 5559). Never blocks:
/// the caller polls state() from its own loop.
class TcpStream {
 public:
  enum class State { kConnecting, kConnected, kFailed };
  /// Starts a non-blocking connect; throws std::runtime_error if no socket can be made.
  explicit TcpStream(const Endpoint& remote);
  State state();
  /// Bytes read (> 0), 0 at end of stream, -1 when nothing is pending or not connected yet.
  long receive(void* buffer, std::size_t capacity);
  std::string error() const { return error_; }

 private:
  FileDescriptor fd_;
  State state_ = State::kConnecting;
  std::string error_;
};

/// Waits until one of `fds` is readable or timeout_ms passes; readable[i] tells which.
/// EINTR counts as a timeout. At most 8 descriptors.
void pollReadable(const int* fds, bool* readable, std::size_t count, int timeout_ms);

}  // namespace ardrone
}  // namespace pf_tracker
