#include "pf_tracker/core/ardrone/ardrone_ftp.hpp"

#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <memory>

namespace pf_tracker {
namespace ardrone {

namespace {
constexpr std::size_t kMaxLine = 512;  // a longer command line closes the session

bool sendAll(int fd, const std::string& data) {
  const ssize_t n = ::send(fd, data.data(), data.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
  return n == static_cast<ssize_t>(data.size());
}

std::uint16_t boundPort(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

std::string fileName(std::string arg) {
  while (!arg.empty() && arg.front() == '/') arg.erase(arg.begin());
  return arg;
}
}  // namespace

MiniFtpServer::MiniFtpServer(const Endpoint& local, std::map<std::string, std::string> files)
    : local_(local), listener_(local), files_(std::move(files)) {}

void MiniFtpServer::reply(Session& s, const std::string& text) { sendAll(s.control.get(), text + "\r\n"); }

void MiniFtpServer::handle(Session& s, const std::string& line) {
  const std::size_t sp = line.find(' ');
  std::string verb = line.substr(0, sp);
  std::transform(verb.begin(), verb.end(), verb.begin(), [](unsigned char c) { return std::toupper(c); });
  const std::string arg = sp == std::string::npos ? "" : line.substr(sp + 1);
  if (verb == "USER") {
    // The drone's busybox ftpd logs anonymous in at once; ARDroneTool sends only USER anonymous and
    // requires 230 (it never sends PASS for anonymous).
    std::string user = arg;
    std::transform(user.begin(), user.end(), user.begin(), [](unsigned char c) { return std::tolower(c); });
    reply(s, user == "anonymous" ? "230 Operation successful" : "331 Specify the password");
  } else if (verb == "PASS") {
    reply(s, "230 Logged in");
  } else if (verb == "TYPE" || verb == "MODE" || verb == "STRU") {
    reply(s, "200 OK");
  } else if (verb == "SYST") {
    reply(s, "215 UNIX Type: L8");
  } else if (verb == "PWD") {
    reply(s, "257 \"/\"");
  } else if (verb == "CWD" || verb == "CDUP") {
    reply(s, "250 OK");
  } else if (verb == "NOOP") {
    reply(s, "200 OK");
  } else if (verb == "PASV") {
    Endpoint e = local_;
    e.port = 0;
    s.passive = std::make_unique<TcpListener>(e);
    const std::uint16_t port = boundPort(s.passive->fd());
    const auto* b = reinterpret_cast<const unsigned char*>(&local_.address);
    reply(s, "227 PASV ok (" + std::to_string(b[0]) + "," + std::to_string(b[1]) + "," +
                 std::to_string(b[2]) + "," + std::to_string(b[3]) + "," + std::to_string(port >> 8) + "," +
                 std::to_string(port & 0xFF) + ")");
  } else if (verb == "SIZE") {
    const auto it = files_.find(fileName(arg));
    if (it == files_.end()) reply(s, "550 No such file");
    else reply(s, "213 " + std::to_string(it->second.size()));
  } else if (verb == "RETR" || verb == "LIST" || verb == "NLST") {
    if (!s.passive) {
      reply(s, "425 Use PASV first");
      return;
    }
    if (verb == "RETR") {
      const auto it = files_.find(fileName(arg));
      if (it == files_.end()) {
        reply(s, "550 No such file");
        return;
      }
      s.pending = it->second;
    } else {
      s.pending.clear();
      for (const auto& f : files_) s.pending += f.first + "\r\n";
    }
    s.transfer = true;
    reply(s, "150 Opening BINARY mode data connection");
  } else if (verb == "QUIT") {
    reply(s, "221 Bye");
    s.control.reset();
  } else {
    reply(s, "502 Command not implemented");
  }
}

void MiniFtpServer::service() {
  for (FileDescriptor c = listener_.accept(); c.valid(); c = listener_.accept()) {
    auto s = std::make_unique<Session>();
    s->control = std::move(c);
    reply(*s, "220 AR.Drone emulator FTP");
    sessions_.push_back(std::move(s));
  }
  for (auto& sp : sessions_) {
    Session& s = *sp;
    if (!s.control.valid()) continue;
    char buf[256];
    const ssize_t n = ::recv(s.control.get(), buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
      s.control.reset();
      continue;
    }
    if (n > 0) s.input.append(buf, static_cast<std::size_t>(n));
    for (std::size_t eol = s.input.find('\n'); eol != std::string::npos && s.control.valid(); eol = s.input.find('\n')) {
      std::string line = s.input.substr(0, eol);
      s.input.erase(0, eol + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      handle(s, line);
    }
    if (s.input.size() > kMaxLine) s.control.reset();
    if (s.control.valid() && s.passive && !s.data.valid()) s.data = s.passive->accept();
    if (s.control.valid() && s.transfer && s.data.valid()) {
      sendAll(s.data.get(), s.pending);
      s.data.reset();
      s.passive.reset();
      s.transfer = false;
      ++transfers_;
      reply(s, "226 Transfer complete");
    }
  }
  sessions_.erase(std::remove_if(sessions_.begin(), sessions_.end(),
                                 [](const std::unique_ptr<Session>& s) { return !s->control.valid(); }),
                  sessions_.end());
}

}  // namespace ardrone
}  // namespace pf_tracker
