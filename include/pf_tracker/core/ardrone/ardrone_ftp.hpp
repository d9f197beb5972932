// Minimal passive-mode FTP server for the emulator's port 5551: ARDroneTool (and so
// ardrone_autonomy) logs in anonymously and fetches version.txt before anything else, retrying
// forever until it works (ARDRONE_PROTOCOL.md section 1). Read-only, in-memory files; USER, PASS,
// TYPE, PASV, SIZE, RETR, LIST/NLST, CWD, PWD, SYST, NOOP, QUIT. Non-blocking; the owner calls
// service() from its loop. No ROS.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pf_tracker/core/ardrone/ardrone_udp.hpp"

namespace pf_tracker {
namespace ardrone {

constexpr std::uint16_t kFtpPort = 5551;

class MiniFtpServer {
 public:
  /// Listens on local (throws std::runtime_error naming the address if it cannot bind).
  MiniFtpServer(const Endpoint& local, std::map<std::string, std::string> files);
  /// Accepts connections, answers commands, runs transfers; never blocks.
  void service();
  int fd() const { return listener_.fd(); }
  std::size_t transfersCompleted() const { return transfers_; }

 private:
  struct Session {
    FileDescriptor control;
    std::string input;
    std::unique_ptr<TcpListener> passive;
    FileDescriptor data;
    std::string pending;  ///< bytes to send on the data connection once it is open
    bool transfer = false;
  };
  void handle(Session& s, const std::string& line);
  void reply(Session& s, const std::string& text);

  Endpoint local_;
  TcpListener listener_;
  std::map<std::string, std::string> files_;
  std::vector<std::unique_ptr<Session>> sessions_;
  std::size_t transfers_ = 0;
};

}  // namespace ardrone
}  // namespace pf_tracker
