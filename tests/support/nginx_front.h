// nginx in front of rtfgo-server shards for one test: the shipped
// deploy/nginx/rtfgo.conf with its upstream servers and listen line replaced
// (the lines between "shards begin" and "shards end", and the "listen" of
// the front door), in a private prefix directory; nginx runs in the
// foreground as a child of the test (SIGKILLed if the test dies) and is
// stopped when the object is destroyed. Missing nginx ($RTFGO_NGINX, else
// /usr/sbin/nginx) makes available() false with the reason.
// Header-only; include as "tests/support/nginx_front.h".
#pragma once

#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

// clang-format off
#include <httplib.h>
// clang-format on

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace rtfgo::test {

// A loopback TCP port free now (bound and released).
inline int freeLoopbackPort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(fd);
  return port;
}

class NginxFront {
 public:
  // conf: the shipped deploy/nginx/rtfgo.conf; shards: the shards' loopback ports.
  NginxFront(const std::string& conf, const std::vector<int>& shards) {
    const char* env = std::getenv("RTFGO_NGINX");
    bin_ = env != nullptr && env[0] != '\0' ? env : "/usr/sbin/nginx";
    if (::access(bin_.c_str(), X_OK) != 0) {
      missing_ = true;
      error_ = "nginx not found (" + bin_ + "; set RTFGO_NGINX or install the Debian package nginx)";
      return;
    }
    std::ifstream in(conf);
    if (!in) {
      error_ = "cannot read " + conf;
      return;
    }
    char tmpl[] = "/tmp/rtfgo_nginx_XXXXXX";
    if (::mkdtemp(tmpl) == nullptr) {
      error_ = "mkdtemp failed";
      return;
    }
    dir_ = tmpl;
    port_ = freeLoopbackPort();
    std::ostringstream site;
    std::string line;
    bool in_shards = false;
    while (std::getline(in, line)) {
      if (line.find("# shards end") != std::string::npos) in_shards = false;
      if (in_shards) continue;
      if (line.find("listen ") != std::string::npos && line.find("front door") != std::string::npos) {
        site << "    listen 127.0.0.1:" << port_ << ";\n";
        continue;
      }
      site << line << "\n";
      if (line.find("# shards begin") != std::string::npos) {
        in_shards = true;
        for (int p : shards) site << "    server 127.0.0.1:" << p << " max_fails=1 fail_timeout=5s;\n";
      }
    }
    std::ofstream(dir_ + "/rtfgo.conf") << site.str();
    std::ofstream main(dir_ + "/nginx.conf");
    // As root (CI) the workers would switch to nobody, who cannot enter the
    // private prefix; they stay root instead.
    if (::geteuid() == 0) main << "user root;\n";
    main << "daemon off;\nworker_processes 1;\npid " << dir_ << "/nginx.pid;\nerror_log " << dir_
         << "/error.log warn;\nevents { worker_connections 4096; }\nhttp {\n  access_log off;\n"
         << "  client_body_temp_path " << dir_ << "/body;\n  proxy_temp_path " << dir_ << "/proxy;\n"
         << "  fastcgi_temp_path " << dir_ << "/fastcgi;\n  uwsgi_temp_path " << dir_ << "/uwsgi;\n"
         << "  scgi_temp_path " << dir_ << "/scgi;\n  include " << dir_ << "/rtfgo.conf;\n}\n";
    main.close();
    const std::string conf_path = dir_ + "/nginx.conf", err_path = dir_ + "/error.log";
    std::vector<std::string> argv = {bin_, "-p", dir_, "-c", conf_path, "-e", err_path};
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent) ::_exit(125);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    // Bounded: nginx answers on the front door within a few seconds or never.
    httplib::Client probe("127.0.0.1", port_);
    probe.set_connection_timeout(0, 200000);
    for (int i = 0; i < 100; ++i) {
      if (httplib::Result r = probe.Get("/healthz"); r) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    std::ifstream log(err_path);
    error_ = "nginx did not answer on 127.0.0.1:" + std::to_string(port_) + ": " +
             std::string(std::istreambuf_iterator<char>(log), {});
    port_ = 0;
  }
  ~NginxFront() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);  // fast shutdown: the master stops its worker and exits
      int status = 0;
      bool gone = false;
      for (int i = 0; i < 500 && !gone; ++i) {
        gone = ::waitpid(pid_, &status, WNOHANG) == pid_;
        if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (!gone) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
      }
    }
    if (!dir_.empty()) (void)std::system(("rm -rf '" + dir_ + "'").c_str());
  }
  NginxFront(const NginxFront&) = delete;
  NginxFront& operator=(const NginxFront&) = delete;

  bool missing() const { return missing_; }
  bool ok() const { return port_ > 0; }
  const std::string& error() const { return error_; }
  int port() const { return port_; }

 private:
  std::string bin_, dir_, error_;
  bool missing_ = false;
  int port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace rtfgo::test
